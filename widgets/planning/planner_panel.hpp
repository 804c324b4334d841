#pragma once

#include <QElapsedTimer>
#include <QString>
#include <QWidget>
#include <cstdint>
#include <memory>

#include "planner/cross_entropy.hpp"
#include "scene/scenario.hpp"
#include "widgets/planning/plan_result.hpp"

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QLineEdit;
class QProgressBar;
class QPushButton;
class QSpinBox;
class QTimer;

namespace cubeplan::widgets {

class PlannerRunner;

/// The part of a scenario the planner panel edits.
struct PlannerSettings {
  scene::PlannerSpec planner;
  scene::HorizonSpec horizon;
};
bool operator==(const PlannerSettings& a, const PlannerSettings& b);

/// Editors for the planner settings (N, ρ, m, K or adaptive with K_max, iterations, ε,
/// α, seed, threads, h, horizon T fixed or free with min/max), Plan and Stop buttons and
/// the live state of a run (iterations done / maximum, best cost, feasible fraction,
/// elapsed time, outcome).
///
/// The widgets only accept values the scenario format accepts (ranges, ⌈ρN⌉ bound on K,
/// h ≤ T, min ≤ T ≤ max); each editor's tooltip states its meaning and unit. Child
/// widgets have object names for automation: "samples", "eliteFraction", "waypoints",
/// "adaptive", "components", "maxComponents", "iterations", "klTolerance", "smoothing",
/// "seed", "threads", "controlStep", "horizonMode", "duration", "horizonMin",
/// "horizonMax", "plan", "stop", "progress", "bestCost", "feasibleFraction", "elapsed",
/// "status".
class PlannerPanel : public QWidget {
  Q_OBJECT

 public:
  explicit PlannerPanel(QWidget* parent = nullptr);
  ~PlannerPanel() override;

  /// Shows `settings` (e.g. the document's); does not emit settingsEdited.
  void setSettings(const PlannerSettings& settings);
  PlannerSettings settings() const;

  /// Live updates from `runner` (started, progress, finished, failed) and Stop →
  /// runner->stop(). Plan only emits planRequested(): the owner starts the runner with
  /// the whole scenario. A failure is shown in the status line and as a (non-modal)
  /// dialog that says what to change.
  void connectRunner(PlannerRunner* runner);
  bool isRunning() const { return running_; }

 signals:
  /// The user changed a setting (once per edit, after the editor lost focus, pressed
  /// Enter or stepped); push it into the document.
  void settingsEdited(const cubeplan::widgets::PlannerSettings& settings);
  /// Plan was pressed (only enabled while no run is in progress).
  void planRequested();
  /// Stop was pressed (only enabled while a run is in progress).
  void stopRequested();

 public slots:
  /// A run started with this iteration limit: Plan disabled, Stop enabled, counters reset.
  void runStarted(int maxIterations);
  void runProgress(const cubeplan::planner::CrossEntropyStatistics& statistics);
  void runFinished(std::shared_ptr<const cubeplan::widgets::PlanResult> result);
  void runFailed(const QString& message);

 private:
  void onEdited();
  void applyConstraints();
  void setRunning(bool running);
  void updateElapsed();

  QSpinBox* samples_ = nullptr;
  QDoubleSpinBox* eliteFraction_ = nullptr;
  QSpinBox* waypoints_ = nullptr;
  QCheckBox* adaptive_ = nullptr;
  QSpinBox* components_ = nullptr;
  QSpinBox* maxComponents_ = nullptr;
  QSpinBox* iterations_ = nullptr;
  QDoubleSpinBox* klTolerance_ = nullptr;
  QDoubleSpinBox* smoothing_ = nullptr;
  QLineEdit* seed_ = nullptr;
  QSpinBox* threads_ = nullptr;
  QDoubleSpinBox* controlStep_ = nullptr;
  QComboBox* horizonMode_ = nullptr;
  QLabel* durationLabel_ = nullptr;
  QDoubleSpinBox* duration_ = nullptr;
  QDoubleSpinBox* horizonMin_ = nullptr;
  QDoubleSpinBox* horizonMax_ = nullptr;
  QPushButton* plan_ = nullptr;
  QPushButton* stop_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QLabel* bestCost_ = nullptr;
  QLabel* feasibleFraction_ = nullptr;
  QLabel* elapsed_ = nullptr;
  QLabel* status_ = nullptr;
  QTimer* clock_ = nullptr;
  QElapsedTimer runTime_;

  std::uint64_t seedValue_ = 1;
  bool updating_ = false;  // setting values programmatically: no settingsEdited
  bool running_ = false;
  bool stopPressed_ = false;
};

}  // namespace cubeplan::widgets

Q_DECLARE_METATYPE(cubeplan::widgets::PlannerSettings)
