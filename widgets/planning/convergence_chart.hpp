#pragma once

#include <QWidget>
#include <vector>

#include "planner/cross_entropy.hpp"
#include "widgets/planning/plan_result.hpp"

class QCheckBox;
class QChart;
class QChartView;
class QScatterSeries;
class QLineSeries;
class QLogValueAxis;
class QValueAxis;

namespace cubeplan::widgets {

class PlannerRunner;

/// Live convergence of a cross-entropy run: the best feasible cost so far and the elite
/// threshold γ per iteration (iterations counted from 1), with a log-scale option for the
/// cost axis. Iterations without a finite value (no feasible sample yet) leave a gap.
/// An iteration whose elite set had to be filled with infeasible samples (statistics
/// .infeasible) has no γ on the line: its γ is a red cross of the series "padded" (the
/// threshold then mixes infeasible samples' costs and may lie below the best cost).
/// Child object names: "chart" (the QChartView), "logScale".
class ConvergenceChart : public QWidget {
  Q_OBJECT

 public:
  explicit ConvergenceChart(QWidget* parent = nullptr);
  ~ConvergenceChart() override;

  /// Follows `runner`: cleared when a run starts, one point per progress() signal.
  void connectRunner(PlannerRunner* runner);
  /// Forgets every iteration (a new run).
  void clear();
  /// Replaces the curves with `iterations` (e.g. a finished plan's statistics).
  void setIterations(const std::vector<planner::CrossEntropyStatistics>& iterations);
  const std::vector<planner::CrossEntropyStatistics>& iterations() const { return stats_; }

  void setLogScale(bool on);
  bool logScale() const;
  QChart* chart() const { return chart_; }

 public slots:
  /// Appends one iteration (PlannerRunner::progress).
  void addIteration(const cubeplan::planner::CrossEntropyStatistics& statistics);

 private:
  QValueAxis* makeLinearAxis() const;
  QLogValueAxis* makeLogAxis() const;
  void rebuildSeries();
  void updateAxes();

  std::vector<planner::CrossEntropyStatistics> stats_;
  QChartView* view_ = nullptr;
  QChart* chart_ = nullptr;
  QLineSeries* best_ = nullptr;
  QLineSeries* elite_ = nullptr;
  QScatterSeries* padded_ = nullptr;  // γ of iterations whose elite was padded
 public:
  /// The padded-elite markers (for tests).
  QScatterSeries* paddedSeries() const { return padded_; }
  QLineSeries* eliteSeries() const { return elite_; }

 private:
  QValueAxis* x_ = nullptr;
  QValueAxis* yLinear_ = nullptr;  // the cost axis: exactly one of these two is in the chart
  QLogValueAxis* yLog_ = nullptr;
  QCheckBox* log_ = nullptr;
};

}  // namespace cubeplan::widgets
