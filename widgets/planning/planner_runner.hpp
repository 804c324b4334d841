#pragma once

#include <QObject>
#include <QString>
#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "planner/cross_entropy.hpp"
#include "planner/planning.hpp"
#include "planner/thrusters.hpp"
#include "scene/scenario.hpp"
#include "widgets/planning/plan_result.hpp"

namespace cubeplan::widgets {

/// Runs planner::plan on a worker thread. The GUI thread never waits on it: start()
/// returns at once, results come back as signals emitted on the runner's thread (the
/// worker posts them through the event loop).
///
/// One run: snapshot the scenario → validate it as the file format would (field names
/// as in docs/scenario-format.md) → scene::makePlanningProblem → planner::plan with an
/// observer → finished() or failed(). Iterations: progress() arrives for every completed
/// iteration, in order; iteration() carries the optimizer's samples as paths (for the
/// spline methods at a fixed horizon, each sample's trajectory: the position curve
/// through its waypoints at kIterationPathPoints times; otherwise the polyline start →
/// waypoints → goal; IterationPaths::best likewise) and is
/// throttled: when the GUI has not yet taken the previous one, it is replaced by the
/// newer one (so a slow GUI sees fewer, never stale, iterations; the latest one always
/// arrives before finished()).
class PlannerRunner : public QObject {
  Q_OBJECT

 public:
  /// Points per sample trajectory of iteration() (a few dozen follow a spline closely).
  static constexpr int kIterationPathPoints = 33;

 public:
  explicit PlannerRunner(QObject* parent = nullptr);
  /// Requests a stop and joins the worker. The optimizer honours the stop within one
  /// sample's evaluation time; building the problem (mesh import) is not interruptible.
  ~PlannerRunner() override;

  PlannerRunner(const PlannerRunner&) = delete;
  PlannerRunner& operator=(const PlannerRunner&) = delete;

  /// Copies `scenario` and starts planning it; editing the original afterwards does not
  /// affect the run. Returns false (and does nothing) while a run is in progress.
  /// Emits started() before returning.
  bool start(const scene::Scenario& scenario);
  /// Asks the running plan to stop; finished() follows with status Cancelled and the best
  /// plan found so far (or Planned when the optimizer had just completed). No effect when
  /// idle.
  void stop();
  /// True from start() until finished() or failed() has been emitted.
  bool isRunning() const { return running_; }
  /// True when stop() was called during the current run.
  bool stopRequested() const { return stopRequested_; }
  /// The scenario of the current (or last) run, null before the first start().
  std::shared_ptr<const scene::Scenario> snapshot() const { return snapshot_; }
  /// Iterations the worker has completed in the current run (thread safe; may be ahead
  /// of the progress() signals delivered so far).
  int iterationsCompleted() const { return completed_.load(); }

 signals:
  void started();
  /// Statistics of every completed iteration, in order (none is dropped).
  void progress(const cubeplan::planner::CrossEntropyStatistics& statistics);
  /// The latest iteration's samples (throttled, see the class comment).
  void iteration(std::shared_ptr<const cubeplan::planner::IterationPaths> paths);
  /// The run ended with a plan status (Planned, NoFeasiblePlan or Cancelled). A plan
  /// cancelled before any sample was evaluated has an empty trajectory.
  void finished(std::shared_ptr<const cubeplan::widgets::PlanResult> result);
  /// The scenario cannot be planned; `message` names the field and says what to change,
  /// e.g. "start.position: the vehicle at the start intersects an obstacle".
  void failed(const QString& message);

 private:
  struct Channel;
  void deliver(const std::shared_ptr<Channel>& channel);
  void complete(std::shared_ptr<const PlanResult> result, const QString& error);

  std::shared_ptr<const scene::Scenario> snapshot_;
  std::shared_ptr<Channel> channel_;
  std::atomic<int> completed_{0};
  bool running_ = false;
  bool stopRequested_ = false;
  std::jthread worker_;  // last member: joined first
};

}  // namespace cubeplan::widgets
