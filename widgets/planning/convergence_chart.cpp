#include "widgets/planning/convergence_chart.hpp"

#include <QChart>
#include <QChartView>
#include <QCheckBox>
#include <QLegend>
#include <QLegendMarker>
#include <QLineSeries>
#include <QLogValueAxis>
#include <QPen>
#include <QScatterSeries>
#include <QVBoxLayout>
#include <QValueAxis>
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>

#include "widgets/planning/planner_runner.hpp"

namespace cubeplan::widgets {

ConvergenceChart::ConvergenceChart(QWidget* parent) : QWidget(parent) {
  chart_ = new QChart;
  chart_->setTitle(tr("Convergence"));
  chart_->legend()->setAlignment(Qt::AlignBottom);
  chart_->setMargins(QMargins(2, 2, 4, 2));
  // Small fonts: the chart lives in a dock under the planner settings, and a tall title,
  // legend and axis titles leave the cost axis too short for its labels ("…").
  QFont small = chart_->titleFont();
  small.setPointSizeF(8.5);
  chart_->setTitleFont(small);
  chart_->legend()->setFont(small);

  best_ = new QLineSeries;
  best_->setName(tr("best cost"));
  best_->setPointsVisible(true);
  QPen bestPen(QColor(0x1f, 0x77, 0xb4));
  bestPen.setWidthF(2.0);
  best_->setPen(bestPen);
  elite_ = new QLineSeries;
  elite_->setName(tr("elite γ"));
  elite_->setPointsVisible(true);
  QPen elitePen(QColor(0xff, 0x7f, 0x0e));
  elitePen.setWidthF(1.5);
  elitePen.setStyle(Qt::DashLine);
  elite_->setPen(elitePen);
  padded_ = new QScatterSeries;  // in the chart only while it has points
  padded_->setName(tr("γ, padded elite"));
  padded_->setMarkerShape(QScatterSeries::MarkerShapeStar);
  padded_->setMarkerSize(11.0);
  padded_->setColor(QColor(0xd6, 0x27, 0x28));
  padded_->setBorderColor(QColor(0xd6, 0x27, 0x28));
  chart_->addSeries(best_);
  chart_->addSeries(elite_);

  x_ = new QValueAxis;
  x_->setTitleText(tr("iteration"));
  x_->setTitleFont(small);
  x_->setLabelsFont(small);
  x_->setLabelFormat(QStringLiteral("%d"));
  x_->setTickType(QValueAxis::TicksDynamic);  // whole iterations only
  x_->setTickAnchor(1.0);
  yLinear_ = makeLinearAxis();
  chart_->addAxis(x_, Qt::AlignBottom);
  chart_->addAxis(yLinear_, Qt::AlignLeft);
  for (QXYSeries* s : std::initializer_list<QXYSeries*>{best_, elite_}) {
    s->attachAxis(x_);
    s->attachAxis(yLinear_);
  }

  view_ = new QChartView(chart_);
  view_->setObjectName(QStringLiteral("chart"));
  view_->setRenderHint(QPainter::Antialiasing);
  view_->setMinimumSize(240, 180);
  log_ = new QCheckBox(tr("log scale"));
  log_->setObjectName(QStringLiteral("logScale"));
  log_->setToolTip(tr("Logarithmic cost axis (iterations with a cost ≤ 0 are not drawn)"));
  connect(log_, &QCheckBox::toggled, this, &ConvergenceChart::setLogScale);

  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addWidget(view_, 1);
  layout->addWidget(log_);
  updateAxes();
}

ConvergenceChart::~ConvergenceChart() {
  if (padded_->chart() == nullptr) {
    delete padded_;  // not in the chart, which deletes its own series
  }
}

QValueAxis* ConvergenceChart::makeLinearAxis() const {
  auto* axis = new QValueAxis;
  axis->setTitleText(tr("cost"));
  axis->setLabelFormat(QStringLiteral("%.3g"));  // short labels: readable in a narrow dock
  axis->setTickCount(4);
  axis->setTitleFont(chart_->titleFont());
  axis->setLabelsFont(chart_->titleFont());
  return axis;
}

QLogValueAxis* ConvergenceChart::makeLogAxis() const {
  auto* axis = new QLogValueAxis;
  axis->setTitleText(tr("cost (log)"));
  axis->setLabelFormat(QStringLiteral("%.3g"));
  axis->setTitleFont(chart_->titleFont());
  axis->setLabelsFont(chart_->titleFont());
  axis->setBase(10.0);
  axis->setMinorTickCount(8);
  return axis;
}

void ConvergenceChart::connectRunner(PlannerRunner* runner) {
  connect(runner, &PlannerRunner::started, this, &ConvergenceChart::clear);
  connect(runner, &PlannerRunner::progress, this, &ConvergenceChart::addIteration);
}

void ConvergenceChart::clear() {
  stats_.clear();
  rebuildSeries();
}

void ConvergenceChart::setIterations(const std::vector<planner::CrossEntropyStatistics>& it) {
  stats_ = it;
  rebuildSeries();
}

void ConvergenceChart::addIteration(const planner::CrossEntropyStatistics& s) {
  stats_.push_back(s);
  const double x = s.iteration + 1;
  const bool log = logScale();
  const auto drawable = [log](double v) { return std::isfinite(v) && (!log || v > 0.0); };
  if (drawable(s.bestCost)) {
    best_->append(x, s.bestCost);
  }
  if (drawable(s.eliteThreshold)) {
    (s.infeasible ? static_cast<QXYSeries*>(padded_) : elite_)->append(x, s.eliteThreshold);
  }
  updateAxes();
}

bool ConvergenceChart::logScale() const {
  return log_->isChecked();
}

void ConvergenceChart::setLogScale(bool on) {
  if (log_->isChecked() != on) {
    log_->setChecked(on);  // re-enters through toggled
    return;
  }
  if ((on && yLog_ != nullptr) || (!on && yLinear_ != nullptr)) {
    return;
  }
  // A fresh axis of the other kind: a removed axis is not reliably erased from the chart.
  QAbstractAxis* old = on ? static_cast<QAbstractAxis*>(yLinear_) : yLog_;
  for (QXYSeries* s : std::initializer_list<QXYSeries*>{best_, elite_}) {
    s->detachAxis(old);
  }
  if (padded_->chart() != nullptr) {
    padded_->detachAxis(old);
  }
  chart_->removeAxis(old);
  delete old;
  yLinear_ = nullptr;
  yLog_ = nullptr;
  rebuildSeries();  // a log axis cannot show values <= 0: drop them first
  QAbstractAxis* axis = on ? static_cast<QAbstractAxis*>(yLog_ = makeLogAxis())
                           : static_cast<QAbstractAxis*>(yLinear_ = makeLinearAxis());
  chart_->addAxis(axis, Qt::AlignLeft);
  for (QXYSeries* s : std::initializer_list<QXYSeries*>{best_, elite_}) {
    s->attachAxis(axis);
  }
  if (padded_->chart() != nullptr) {
    padded_->attachAxis(axis);
  }
  updateAxes();
}

void ConvergenceChart::rebuildSeries() {
  const bool log = logScale();
  const auto drawable = [log](double v) { return std::isfinite(v) && (!log || v > 0.0); };
  QList<QPointF> best, elite, padded;
  for (const planner::CrossEntropyStatistics& s : stats_) {
    const double x = s.iteration + 1;
    if (drawable(s.bestCost)) {
      best.append(QPointF(x, s.bestCost));
    }
    if (drawable(s.eliteThreshold)) {
      (s.infeasible ? padded : elite).append(QPointF(x, s.eliteThreshold));
    }
  }
  best_->replace(best);
  elite_->replace(elite);
  padded_->replace(padded);
  updateAxes();
}

void ConvergenceChart::updateAxes() {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (QXYSeries* s : std::initializer_list<QXYSeries*>{best_, elite_, padded_}) {
    for (const QPointF& p : s->points()) {
      lo = std::min(lo, p.y());
      hi = std::max(hi, p.y());
    }
  }
  // The padded-elite markers are a series of the chart (and the legend) only while there
  // are any.
  if (padded_->count() > 0 && padded_->chart() == nullptr) {
    chart_->addSeries(padded_);
    padded_->attachAxis(x_);
    if (QAbstractAxis* y = yLog_ != nullptr ? static_cast<QAbstractAxis*>(yLog_) : yLinear_) {
      padded_->attachAxis(y);
    }
  } else if (padded_->count() == 0 && padded_->chart() != nullptr) {
    chart_->removeSeries(padded_);  // ours again: deleted by the destructor
  }
  const int n = stats_.empty() ? 0 : stats_.back().iteration + 1;
  x_->setRange(1.0, std::max(2, n));
  x_->setTickInterval(std::max(1.0, std::ceil((std::max(2, n) - 1) / 10.0)));
  if (yLog_ != nullptr) {
    if (!(lo <= hi)) {
      lo = 0.1;
      hi = 1.0;
    }
    yLog_->setRange(lo / 1.25, hi * 1.25);
  } else if (yLinear_ != nullptr) {
    if (!(lo <= hi)) {
      lo = 0.0;
      hi = 1.0;
    }
    const double pad = hi > lo ? 0.05 * (hi - lo) : std::max(1e-9, 0.05 * std::abs(hi));
    // Round ticks, at most five: more than fit the short cost axis of the dock are
    // elided by Qt Charts ("…"), which applyNiceNumbers() may choose.
    const double a0 = lo - pad, a1 = hi + pad;
    const double raw = (a1 - a0) / 3.0;
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    const double r = raw / mag;
    const double step = (r <= 1.0   ? 1.0
                         : r <= 2.0 ? 2.0
                         : r <= 2.5 ? 2.5
                         : r <= 5.0 ? 5.0
                                    : 10.0) *
                        mag;
    const double first = std::floor(a0 / step) * step;
    const int intervals = std::max(1, static_cast<int>(std::ceil((a1 - first) / step - 1e-9)));
    yLinear_->setRange(first, first + intervals * step);
    yLinear_->setTickCount(intervals + 1);
  }
}

}  // namespace cubeplan::widgets
