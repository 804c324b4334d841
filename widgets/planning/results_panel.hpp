#pragma once

#include <QWidget>
#include <memory>
#include <vector>

#include "widgets/planning/plan_result.hpp"

class QChart;
class QLabel;
class QLineSeries;
class QTabWidget;
class QTableWidget;

namespace cubeplan::widgets {

/// The results of a plan: tabs with its plots against time (thrust per thruster,
/// torque, velocity, angular velocity; drawn by widgets/plots' makeChart, only those the
/// plan has something to show in) with a vertical cursor at the playback time, and a
/// "Metrics" tab with a table of the plan's figures of merit (units in the row headers).
/// Above the tabs, a banner (object name "banner", hidden for a current, feasible plan)
/// says in words when the result is not a feasible plan (and whether it collides) or is
/// out of date. A new result keeps the tab that was shown.
/// Child object names: "tabs", "metrics" (the table), "summary", "banner".
class ResultsPanel : public QWidget {
  Q_OBJECT

 public:
  /// Rows of the metrics table, in this order.
  enum MetricRow {
    DeltaV,                 ///< ∫‖f‖/m dt, m/s
    AngularMomentumChange,  ///< ∫‖τ‖ dt, N·m·s
    Fuel,                   ///< total impulse, N·s
    Duration,               ///< s
    MinClearance,           ///< m (+∞ without obstacles)
    PeakThrust,             ///< N
    PeakTorque,             ///< N·m
    PeakRate,               ///< rad/s
    PeakSpeed,              ///< m/s
    Cost,                   ///< the scenario's cost model
    MetricRowCount
  };

  explicit ResultsPanel(QWidget* parent = nullptr);
  ~ResultsPanel() override;

  /// Shows `result` (null: clear()). The cursor stays at the current time, clamped.
  void setResult(std::shared_ptr<const PlanResult> result);
  void clear();
  std::shared_ptr<const PlanResult> result() const { return result_; }

  /// The table: one column "Value"; each cell's Qt::UserRole holds the number (double).
  QTableWidget* metricsTable() const { return table_; }
  /// The plot charts shown, in tab order.
  std::vector<QChart*> charts() const;
  double cursorTime() const { return cursor_; }
  /// Marks the result as made for a scene that has changed since (or, false, current).
  void setStale(bool stale);
  bool isStale() const { return stale_; }

 public slots:
  /// Moves the vertical cursor line of every plot to time `t`, s.
  void setCursorTime(double t);

 private:
  struct Plot {
    QChart* chart = nullptr;
    QLineSeries* cursor = nullptr;
  };
  void fillMetrics();
  void updateCursors();

  std::shared_ptr<const PlanResult> result_;
  QTabWidget* tabs_ = nullptr;
  QTableWidget* table_ = nullptr;
  QLabel* summary_ = nullptr;
  QLabel* banner_ = nullptr;
  bool stale_ = false;
  void updateBanner();
  QWidget* metricsPage_ = nullptr;
  std::vector<Plot> plots_;
  double cursor_ = 0.0;
};

}  // namespace cubeplan::widgets
