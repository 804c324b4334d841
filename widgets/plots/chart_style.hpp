#pragma once

#include <QColor>
#include <QString>
#include <QtCharts/QCategoryAxis>
#include <QtCharts/QChart>
#include <QtCharts/QLineSeries>
#include <QtCharts/QValueAxis>
#include <span>

/// The look shared by every CubePlan chart (print-friendly: white background, black text,
/// 2 px lines, a fixed ten-colour palette) and small helpers to build charts with it.
namespace cubeplan::widgets {

/// A readable default size for rendered charts, px.
inline constexpr int kDefaultChartWidth = 1200;
inline constexpr int kDefaultChartHeight = 700;

/// Colour i of the palette (Tableau 10), cycling.
QColor seriesColor(int index);

/// An empty chart with the CubePlan look and `title`.
QChart* styledChart(const QString& title);

/// A line series (x[i], y[i]) added to `chart`, skipping non-finite points. `width` in px.
QLineSeries* addLineSeries(QChart* chart, const QString& name, std::span<const double> x,
                           std::span<const double> y, const QColor& color, double width = 2.0,
                           Qt::PenStyle style = Qt::SolidLine);

/// A value axis titled `title` with the CubePlan fonts. It is a QCategoryAxis whose
/// categories are the tick values (labels on the values), so that tick labels are exact
/// round numbers ("0", not "-5.55112e-17" as QValueAxis's accumulated dynamic ticks give).
QCategoryAxis* styledValueAxis(const QString& title);

/// Sets the axis range to [lo, hi] with labelled ticks at the multiples of `step` within it.
void setAxisTicks(QCategoryAxis* axis, double lo, double hi, double step);

/// Attaches `axis` to the chart at `alignment` and every series of the chart to it.
void attachToAllSeries(QChart* chart, QAbstractAxis* axis, Qt::Alignment alignment);

/// Sets the range [lo, hi] widened by `pad` of its span on both sides (a flat range
/// becomes ±1 around 0, or ±|value|/10 around its value), with ticks at round values
/// (multiples of niceTickInterval(span, 6)).
void setPaddedRange(QCategoryAxis* axis, double lo, double hi, double pad = 0.05);

/// A round tick spacing (1, 2 or 5 × 10^k) giving about `ticks` intervals over `span`.
double niceTickInterval(double span, double ticks);

}  // namespace cubeplan::widgets
