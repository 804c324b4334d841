#include "widgets/plots/chart_style.hpp"

#include <QBrush>
#include <QFont>
#include <QPen>
#include <QtCharts/QLegend>
#include <algorithm>
#include <cmath>

namespace cubeplan::widgets {

QColor seriesColor(int index) {
  static const QColor palette[] = {QColor(0x1f, 0x77, 0xb4), QColor(0xff, 0x7f, 0x0e),
                                   QColor(0x2c, 0xa0, 0x2c), QColor(0xd6, 0x27, 0x28),
                                   QColor(0x94, 0x67, 0xbd), QColor(0x8c, 0x56, 0x4b),
                                   QColor(0xe3, 0x77, 0xc2), QColor(0x7f, 0x7f, 0x7f),
                                   QColor(0xbc, 0xbd, 0x22), QColor(0x17, 0xbe, 0xcf)};
  const int n = static_cast<int>(std::size(palette));
  return palette[((index % n) + n) % n];
}

QChart* styledChart(const QString& title) {
  auto* chart = new QChart;
  chart->setTheme(QChart::ChartThemeLight);
  chart->setBackgroundBrush(Qt::white);
  chart->setBackgroundRoundness(0);
  chart->setDropShadowEnabled(false);
  chart->setPlotAreaBackgroundVisible(false);
  chart->setAnimationOptions(QChart::NoAnimation);
  QFont titleFont = chart->titleFont();
  titleFont.setPointSizeF(14);
  titleFont.setBold(true);
  chart->setTitleFont(titleFont);
  chart->setTitleBrush(Qt::black);
  chart->setTitle(title);
  chart->setMargins(QMargins(8, 8, 16, 8));
  QLegend* legend = chart->legend();
  legend->setVisible(true);
  legend->setAlignment(Qt::AlignBottom);
  QFont legendFont = legend->font();
  legendFont.setPointSizeF(11);
  legend->setFont(legendFont);
  legend->setLabelColor(Qt::black);
  return chart;
}

QLineSeries* addLineSeries(QChart* chart, const QString& name, std::span<const double> x,
                           std::span<const double> y, const QColor& color, double width,
                           Qt::PenStyle style) {
  auto* series = new QLineSeries;
  series->setName(name);
  QList<QPointF> points;
  const std::size_t n = std::min(x.size(), y.size());
  points.reserve(static_cast<qsizetype>(n));
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isfinite(x[i]) && std::isfinite(y[i])) {
      points.append(QPointF(x[i], y[i]));
    }
  }
  series->replace(points);
  QPen pen(color);
  pen.setWidthF(width);
  pen.setStyle(style);
  pen.setCapStyle(Qt::RoundCap);
  pen.setJoinStyle(Qt::RoundJoin);
  series->setPen(pen);
  chart->addSeries(series);
  return series;
}

QCategoryAxis* styledValueAxis(const QString& title) {
  auto* axis = new QCategoryAxis;
  axis->setLabelsPosition(QCategoryAxis::AxisLabelsPositionOnValue);
  axis->setTitleText(title);
  QFont titleFont = axis->titleFont();
  titleFont.setPointSizeF(12);
  titleFont.setBold(false);
  axis->setTitleFont(titleFont);
  axis->setTitleBrush(Qt::black);
  QFont labelFont = axis->labelsFont();
  labelFont.setPointSizeF(10);
  axis->setLabelsFont(labelFont);
  axis->setLabelsColor(Qt::black);
  QPen grid(QColor(0xdd, 0xdd, 0xdd));
  grid.setWidthF(1.0);
  axis->setGridLinePen(grid);
  axis->setMinorGridLineVisible(false);
  QPen line(Qt::black);
  line.setWidthF(1.0);
  axis->setLinePen(line);
  return axis;
}

void attachToAllSeries(QChart* chart, QAbstractAxis* axis, Qt::Alignment alignment) {
  chart->addAxis(axis, alignment);
  for (QAbstractSeries* s : chart->series()) {
    s->attachAxis(axis);
  }
}

double niceTickInterval(double span, double ticks) {
  if (!(span > 0.0) || !std::isfinite(span) || !(ticks > 0.0)) {
    return 1.0;
  }
  const double raw = span / ticks;
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / decade;
  const double nice = f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0;
  return nice * decade;
}

void setAxisTicks(QCategoryAxis* axis, double lo, double hi, double step) {
  for (const QString& label : axis->categoriesLabels()) {
    axis->remove(label);
  }
  if (!(hi > lo) || !(step > 0.0) || !std::isfinite(lo) || !std::isfinite(hi)) {
    return;
  }
  const double eps = 1e-9 * (hi - lo);
  axis->setStartValue(lo - eps);
  axis->setRange(lo, hi);
  const double k0 = std::ceil((lo - eps) / step);
  const double k1 = std::floor((hi + eps) / step);
  for (double k = k0; k <= k1 && k - k0 < 1000; k += 1.0) {
    const double v = k * step;  // exact for k = 0: the label reads "0"
    axis->append(QString::number(v, 'g', 6), v);
  }
}

void setPaddedRange(QCategoryAxis* axis, double lo, double hi, double pad) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi) {
    lo = 0.0;
    hi = 1.0;
  }
  double span = hi - lo;
  if (span <= 1e-12 * std::max(1.0, std::max(std::abs(lo), std::abs(hi)))) {
    const double mid = 0.5 * (lo + hi);
    const double half = mid == 0.0 ? 1.0 : 0.1 * std::abs(mid);
    lo = mid - half;
    hi = mid + half;
    span = hi - lo;
    pad = 0.0;
  }
  // The ends are not rounded (the padding keeps lines off the axis lines); the ticks are.
  const double a = lo - pad * span;
  const double b = hi + pad * span;
  setAxisTicks(axis, a, b, niceTickInterval(b - a, 6.0));
}

}  // namespace cubeplan::widgets
