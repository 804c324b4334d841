#include "widgets/plots/chart_render.hpp"

#include <QBuffer>
#include <QGraphicsLayout>
#include <QGraphicsScene>
#include <QImage>
#include <QPainter>
#include <QSvgGenerator>
#include <string>

#include "planner/errors.hpp"
#include "scene/atomic_file.hpp"

namespace cubeplan::widgets {

namespace {

// Takes the charts out of their scenes into one of our own, laid out side by side, and
// puts them back when done.
class RenderScene {
 public:
  RenderScene(const std::vector<QChart*>& charts, QSize size) {
    const int n = static_cast<int>(charts.size());
    for (int i = 0; i < n; ++i) {
      QChart* c = charts[i];
      placed_.push_back({c, c->scene(), c->geometry(), c->pos()});
      if (c->scene() != nullptr) {
        c->scene()->removeItem(c);
      }
      scene_.addItem(c);
      const int x0 = i * size.width() / n;
      const int x1 = (i + 1) * size.width() / n;
      c->setGeometry(QRectF(x0, 0, x1 - x0, size.height()));
    }
    scene_.setSceneRect(0, 0, size.width(), size.height());
    // Settle the layouts: the chart lays out its axes and plot area, which may change
    // ranges (equal-aspect charts), which may change label widths, and so on.
    for (int pass = 0; pass < 4; ++pass) {
      for (QChart* c : charts) {
        if (c->layout() != nullptr) {
          c->layout()->invalidate();
          c->layout()->activate();
        }
      }
    }
  }
  ~RenderScene() {
    for (const Placed& p : placed_) {
      scene_.removeItem(p.chart);
      if (p.scene != nullptr) {
        p.scene->addItem(p.chart);
        p.chart->setPos(p.pos);
        p.chart->setGeometry(p.geometry);
      }
    }
  }
  RenderScene(const RenderScene&) = delete;
  RenderScene& operator=(const RenderScene&) = delete;

  void render(QPainter& painter, QSize size) {
    painter.setRenderHint(QPainter::Antialiasing);
    painter.setRenderHint(QPainter::TextAntialiasing);
    painter.fillRect(QRect(QPoint(0, 0), size), Qt::white);
    scene_.render(&painter, QRectF(0, 0, size.width(), size.height()),
                  QRectF(0, 0, size.width(), size.height()));
  }

 private:
  struct Placed {
    QChart* chart;
    QGraphicsScene* scene;
    QRectF geometry;
    QPointF pos;
  };
  QGraphicsScene scene_;
  std::vector<Placed> placed_;
};

}  // namespace

ImageFormat imageFormatOf(const QString& path) {
  if (path.endsWith(QStringLiteral(".png"), Qt::CaseInsensitive)) {
    return ImageFormat::Png;
  }
  if (path.endsWith(QStringLiteral(".svg"), Qt::CaseInsensitive)) {
    return ImageFormat::Svg;
  }
  throw planner::InvalidInput(path.toStdString(),
                              "unsupported image format (the name must end in .png or .svg)");
}

QByteArray renderChartsData(const std::vector<QChart*>& charts, QSize size, ImageFormat format) {
  if (size.width() < 1 || size.height() < 1 || size.width() > 20000 || size.height() > 20000) {
    throw planner::InvalidInput("size", "must be between 1 and 20000 pixels in each direction");
  }
  if (charts.empty()) {
    throw planner::InvalidInput("charts", "nothing to render");
  }
  RenderScene scene(charts, size);
  QByteArray bytes;
  QBuffer buffer(&bytes);
  buffer.open(QIODevice::WriteOnly);
  if (format == ImageFormat::Svg) {
    QSvgGenerator svg;
    svg.setOutputDevice(&buffer);
    svg.setSize(size);
    svg.setViewBox(QRect(QPoint(0, 0), size));
    svg.setResolution(96);  // CSS pixels: viewers show it at `size` px
    svg.setTitle(charts.front()->title());
    svg.setDescription(QStringLiteral("CubePlan plot"));
    QPainter painter(&svg);
    scene.render(painter, size);
    painter.end();
  } else {
    QImage image(size, QImage::Format_ARGB32_Premultiplied);
    image.fill(Qt::white);
    QPainter painter(&image);
    scene.render(painter, size);
    painter.end();
    image.convertTo(QImage::Format_RGB32);
    image.save(&buffer, "PNG");
  }
  return bytes;
}

void renderCharts(const std::vector<QChart*>& charts, const QString& path, QSize size) {
  const ImageFormat format = imageFormatOf(path);
  const QByteArray bytes = renderChartsData(charts, size, format);
  if (bytes.isEmpty()) {
    throw scene::FileWriteError(path.toStdString(), "the image could not be encoded");
  }
  scene::writeFileAtomically(
      path.toStdString(),
      std::string_view(bytes.constData(), static_cast<std::size_t>(bytes.size())));
}

void renderChart(QChart* chart, const QString& path, QSize size) {
  renderCharts({chart}, path, size);
}

}  // namespace cubeplan::widgets
