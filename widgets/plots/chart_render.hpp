#pragma once

#include <QByteArray>
#include <QSize>
#include <QString>
#include <QtCharts/QChart>
#include <vector>

/// Rendering charts to PNG or SVG without a window (works on the offscreen platform). Like
/// every use of a QChart, these need a QApplication and run on its (GUI) thread.
namespace cubeplan::widgets {

enum class ImageFormat { Png, Svg };

/// The format of `path` by its suffix (.png or .svg, any case). Throws
/// planner::InvalidInput(path, "unsupported image format ...") otherwise.
ImageFormat imageFormatOf(const QString& path);

/// Renders `charts` side by side (equal widths, left to right) on a white image of
/// `size` px and returns the encoded file. A chart that is in a scene (e.g. shown in a
/// QChartView) is moved out for the rendering and put back with its geometry. Throws
/// planner::InvalidInput("size", ...) for an empty size or no charts.
QByteArray renderChartsData(const std::vector<QChart*>& charts, QSize size, ImageFormat format);

/// renderChartsData() written to `path` atomically (scene::writeFileAtomically: a
/// temporary file in the same directory renamed over the target), the format chosen by
/// the suffix. On error nothing is left at `path` (an existing file is untouched) and
/// scene::FileWriteError (unwritable directory) or planner::InvalidInput (suffix, size)
/// is thrown, its message starting with the path.
void renderCharts(const std::vector<QChart*>& charts, const QString& path, QSize size);

/// One chart: renderCharts({chart}, path, size).
void renderChart(QChart* chart, const QString& path, QSize size);

}  // namespace cubeplan::widgets
