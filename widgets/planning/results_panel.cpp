#include "widgets/planning/results_panel.hpp"

#include <QChart>
#include <QChartView>
#include <QCoreApplication>
#include <QHeaderView>
#include <QLabel>
#include <QLegend>
#include <QLegendMarker>
#include <QLineSeries>
#include <QPen>
#include <QTabWidget>
#include <QTableWidget>
#include <QVBoxLayout>
#include <QValueAxis>
#include <algorithm>
#include <cmath>
#include <exception>

#include "widgets/planning/planner_runner.hpp"
#include "widgets/plots/plan_charts.hpp"
#include "widgets/plots/plan_series.hpp"

namespace cubeplan::widgets {

namespace {

struct RowInfo {
  const char* header;
  const char* tip;
};

// Indexed by ResultsPanel::MetricRow.
const RowInfo kRows[] = {
    {QT_TRANSLATE_NOOP("ResultsPanel", "ΔV [m/s]"),
     QT_TRANSLATE_NOOP("ResultsPanel", "Velocity change produced by the control force, ∫‖f‖/m dt")},
    {QT_TRANSLATE_NOOP("ResultsPanel", "Angular-momentum change [N·m·s]"),
     QT_TRANSLATE_NOOP("ResultsPanel", "∫‖τ‖ dt of the control torque")},
    {QT_TRANSLATE_NOOP("ResultsPanel", "Fuel (total impulse) [N·s]"),
     QT_TRANSLATE_NOOP("ResultsPanel", "∫ Σ thruster commands dt")},
    {QT_TRANSLATE_NOOP("ResultsPanel", "Duration [s]"),
     QT_TRANSLATE_NOOP("ResultsPanel", "Horizon T of the plan")},
    {QT_TRANSLATE_NOOP("ResultsPanel", "Minimum clearance [m]"),
     QT_TRANSLATE_NOOP("ResultsPanel",
                       "Smallest distance between the vehicle and an obstacle over the samples")},
    {QT_TRANSLATE_NOOP("ResultsPanel", "Peak thrust [N]"),
     QT_TRANSLATE_NOOP("ResultsPanel", "Largest single-thruster command")},
    {QT_TRANSLATE_NOOP("ResultsPanel", "Peak torque [N·m]"),
     QT_TRANSLATE_NOOP("ResultsPanel", "Largest component of the control torque")},
    {QT_TRANSLATE_NOOP("ResultsPanel", "Peak rate [rad/s]"),
     QT_TRANSLATE_NOOP("ResultsPanel", "Largest angular speed ‖ω‖")},
    {QT_TRANSLATE_NOOP("ResultsPanel", "Peak speed [m/s]"),
     QT_TRANSLATE_NOOP("ResultsPanel", "Largest speed ‖ẋ‖")},
    {QT_TRANSLATE_NOOP("ResultsPanel", "Cost"),
     QT_TRANSLATE_NOOP("ResultsPanel", "Value of the scenario's cost model for this plan")},
};
static_assert(std::size(kRows) == ResultsPanel::MetricRowCount);

// The plots of widgets/plots are styled for files (1200 px wide); in a dock they get a
// short title and smaller fonts, and a legend of many entries (T10's ten thrusters) goes
// to the right, one entry per row, where every name fits.
void fitChartToDock(QChart* chart, PlotKind kind, int legendEntries) {
  chart->setTitle(plotTitle(kind));
  QFont title = chart->titleFont();
  title.setPointSizeF(10.0);
  chart->setTitleFont(title);
  chart->setMargins(QMargins(2, 2, 6, 2));
  QLegend* legend = chart->legend();
  QFont legendFont = legend->font();
  legendFont.setPointSizeF(8.0);
  legend->setFont(legendFont);
  if (legendEntries > 4) {
    legend->setAlignment(Qt::AlignRight);
  }
  for (QAbstractAxis* axis : chart->axes()) {
    QFont t = axis->titleFont();
    t.setPointSizeF(8.5);
    axis->setTitleFont(t);
    QFont l = axis->labelsFont();
    l.setPointSizeF(8.0);
    axis->setLabelsFont(l);
  }
}

const PlotKind kTimePlots[] = {PlotKind::Thrust, PlotKind::Torque, PlotKind::Velocity,
                               PlotKind::AngularVelocity};

}  // namespace

ResultsPanel::ResultsPanel(QWidget* parent) : QWidget(parent) {
  tabs_ = new QTabWidget;
  tabs_->setObjectName(QStringLiteral("tabs"));
  summary_ = new QLabel(tr("No plan yet: press Plan."));
  summary_->setObjectName(QStringLiteral("summary"));
  summary_->setWordWrap(true);

  table_ = new QTableWidget(MetricRowCount, 1);
  table_->setObjectName(QStringLiteral("metrics"));
  table_->setHorizontalHeaderLabels({tr("Value")});
  QStringList headers;
  for (int r = 0; r < MetricRowCount; ++r) {
    headers << QCoreApplication::translate("ResultsPanel", kRows[r].header);
  }
  table_->setVerticalHeaderLabels(headers);
  for (int r = 0; r < MetricRowCount; ++r) {
    table_->verticalHeaderItem(r)->setToolTip(
        QCoreApplication::translate("ResultsPanel", kRows[r].tip));
  }
  table_->horizontalHeader()->setStretchLastSection(true);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);

  metricsPage_ = new QWidget;
  auto* ml = new QVBoxLayout(metricsPage_);
  ml->addWidget(summary_);
  ml->addWidget(table_, 1);
  tabs_->addTab(metricsPage_, tr("Metrics"));

  banner_ = new QLabel;
  banner_->setObjectName(QStringLiteral("banner"));
  banner_->setWordWrap(true);
  banner_->setMargin(6);
  banner_->hide();

  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addWidget(banner_);
  layout->addWidget(tabs_);
  clear();
}

ResultsPanel::~ResultsPanel() = default;

std::vector<QChart*> ResultsPanel::charts() const {
  std::vector<QChart*> out;
  for (const Plot& p : plots_) {
    out.push_back(p.chart);
  }
  return out;
}

void ResultsPanel::setStale(bool stale) {
  stale_ = stale && result_ != nullptr;
  updateBanner();
}

void ResultsPanel::updateBanner() {
  QString text;
  QString style;
  if (result_ && !result_->plan.trajectory.points.empty()) {
    const planner::Plan& plan = result_->plan;
    if (!result_->feasible()) {
      text = plan.status == planner::PlanStatus::Cancelled
                 ? tr("Stopped before any sample met every constraint: the plots show the "
                      "least-violating sample, which is not a plan to fly.")
                 : tr("No feasible plan: the plots show the least-violating sample, which is "
                      "not a plan to fly.");
      if (std::isfinite(plan.minClearance) && plan.minClearance < 0.0) {
        text +=
            QStringLiteral(" ") +
            tr("It collides with an obstacle (clearance %1 m).").arg(plan.minClearance, 0, 'f', 3);
      } else if (std::isfinite(plan.minClearance) &&
                 plan.minClearance < result_->scenario.constraints.clearance) {
        text +=
            QStringLiteral(" ") + tr("It comes closer to an obstacle than the clearance (%1 m).")
                                      .arg(plan.minClearance, 0, 'f', 3);
      }
      style = QStringLiteral("background: #fde0e0; color: #8a0010;");
    }
    if (stale_) {
      text = tr("Out of date: the scene has changed since this plan was made. Plan again "
                "(F5), or undo back to the planned scene.") +
             (text.isEmpty() ? QString() : QStringLiteral("\n") + text);
      style = QStringLiteral("background: #fff1c6; color: #5a4300;");
    }
  }
  banner_->setText(text);
  banner_->setStyleSheet(style);
  banner_->setVisible(!text.isEmpty());
}

void ResultsPanel::clear() {
  result_.reset();
  stale_ = false;
  if (banner_ != nullptr) {
    updateBanner();
  }
  // The plot pages (everything but the metrics page); a QChartView owns its chart.
  while (tabs_->count() > 1) {
    QWidget* page = tabs_->widget(0) == metricsPage_ ? tabs_->widget(1) : tabs_->widget(0);
    tabs_->removeTab(tabs_->indexOf(page));
    delete page;
  }
  plots_.clear();
  summary_->setText(tr("No plan yet: press Plan."));
  fillMetrics();
}

void ResultsPanel::setResult(std::shared_ptr<const PlanResult> result) {
  // A new result keeps the tab that was shown ("Velocity" stays "Velocity").
  const QString shownTab = result_ ? tabs_->tabText(tabs_->currentIndex()) : QString();
  clear();
  if (!result) {
    return;
  }
  result_ = std::move(result);
  const planner::Plan& plan = result_->plan;
  QString summary;
  switch (plan.status) {
    case planner::PlanStatus::Planned:
      summary = tr("Planned: every constraint holds.");
      break;
    case planner::PlanStatus::Cancelled:
      summary = plan.violation <= 0.0 ? tr("Stopped: the best plan found so far (feasible).")
                                      : tr("Stopped: the best sample found so far violates a "
                                           "constraint.");
      break;
    case planner::PlanStatus::NoFeasiblePlan:
      summary = tr("No feasible plan: shown is the sample of least constraint violation.");
      break;
  }
  if (!plan.trajectory.points.empty() && plan.violation > 0.0 && std::isfinite(plan.minClearance) &&
      plan.minClearance < 0.0) {
    summary += QStringLiteral(" ") +
               tr("It collides (minimum clearance %1 m).").arg(plan.minClearance, 0, 'f', 3);
  }
  if (plan.trajectory.points.empty()) {
    summary = tr("No plan: stopped before any sample was evaluated.");
  } else {
    try {
      const PlanSeries series = planSeries(plan, result_->layout);
      const std::vector<PlotKind> available = availablePlotKinds(series);
      int index = 0;
      for (const PlotKind kind : kTimePlots) {
        if (std::find(available.begin(), available.end(), kind) == available.end()) {
          continue;
        }
        QChart* chart = makeChart(kind, series, &result_->scenario);
        Plot p;
        p.chart = chart;
        const auto horizontal = chart->axes(Qt::Horizontal);
        const auto vertical = chart->axes(Qt::Vertical);
        if (!horizontal.isEmpty() && !vertical.isEmpty()) {
          // Attaching may widen the axes to the cursor's points: keep the chart's ranges.
          auto* ax = qobject_cast<QValueAxis*>(horizontal.first());
          auto* ay = qobject_cast<QValueAxis*>(vertical.first());
          if (ax != nullptr && ay != nullptr) {
            const double x0 = ax->min(), x1 = ax->max(), y0 = ay->min(), y1 = ay->max();
            p.cursor = new QLineSeries;
            p.cursor->setName(tr("playback time"));
            QPen pen(QColor(0x60, 0x60, 0x60));
            pen.setWidthF(1.5);
            pen.setStyle(Qt::DashLine);
            p.cursor->setPen(pen);
            chart->addSeries(p.cursor);
            p.cursor->attachAxis(ax);
            p.cursor->attachAxis(ay);
            for (QLegendMarker* m : chart->legend()->markers(p.cursor)) {
              m->setVisible(false);
            }
            ax->setRange(x0, x1);
            ay->setRange(y0, y1);
          }
        }
        // Legend entries: every series but the cursor (whose marker is hidden).
        fitChartToDock(chart, kind,
                       static_cast<int>(chart->series().size()) - (p.cursor != nullptr ? 1 : 0));
        auto* view = new QChartView(chart);
        view->setRenderHint(QPainter::Antialiasing);
        view->setMinimumSize(320, 220);
        tabs_->insertTab(index++, view, plotTitle(kind));
        plots_.push_back(p);
      }
      tabs_->setCurrentIndex(0);
      for (int i = 0; i < tabs_->count(); ++i) {
        if (tabs_->tabText(i) == shownTab) {
          tabs_->setCurrentIndex(i);
        }
      }
    } catch (const std::exception& e) {
      summary += QStringLiteral("\n") + tr("The plots cannot be drawn: %1").arg(e.what());
    }
  }
  summary_->setText(summary);
  fillMetrics();
  updateBanner();
  setCursorTime(cursor_);
}

void ResultsPanel::fillMetrics() {
  const bool has = result_ && !result_->plan.trajectory.points.empty();
  double values[MetricRowCount] = {};
  if (has) {
    const planner::Plan& p = result_->plan;
    const planner::Metrics& m = p.metrics;
    values[DeltaV] = m.deltaV;
    values[AngularMomentumChange] = m.angularMomentumChange;
    values[Fuel] = m.fuel;
    values[Duration] = m.duration;
    values[MinClearance] = p.minClearance;
    values[PeakThrust] = m.peakThrust;
    values[PeakTorque] = m.peakTorque;
    values[PeakRate] = m.peakRate;
    values[PeakSpeed] = m.peakSpeed;
    values[Cost] = p.cost;
  }
  for (int r = 0; r < MetricRowCount; ++r) {
    auto* item = new QTableWidgetItem;
    item->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
    if (!has) {
      item->setText(QStringLiteral("–"));
    } else {
      const double v = values[r];
      item->setData(Qt::UserRole, v);
      if (r == MinClearance && !std::isfinite(v)) {
        item->setText(tr("no obstacles"));
      } else {
        item->setText(QString::number(v, 'g', 6));
      }
    }
    table_->setItem(r, 0, item);
  }
}

void ResultsPanel::setCursorTime(double t) {
  if (!std::isfinite(t)) {
    return;
  }
  if (result_ && !result_->plan.trajectory.points.empty()) {
    const auto& pts = result_->plan.trajectory.points;
    t = std::clamp(t, pts.front().t, pts.back().t);
  }
  cursor_ = t;
  updateCursors();
}

void ResultsPanel::updateCursors() {
  for (const Plot& p : plots_) {
    if (p.cursor == nullptr) {
      continue;
    }
    const auto vertical = p.chart->axes(Qt::Vertical);
    auto* ay = vertical.isEmpty() ? nullptr : qobject_cast<QValueAxis*>(vertical.first());
    if (ay == nullptr) {
      continue;
    }
    p.cursor->replace(QList<QPointF>{QPointF(cursor_, ay->min()), QPointF(cursor_, ay->max())});
  }
}

}  // namespace cubeplan::widgets
