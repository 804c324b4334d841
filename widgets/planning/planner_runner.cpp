#include "widgets/planning/planner_runner.hpp"

#include <QMetaObject>
#include <chrono>
#include <exception>
#include <mutex>
#include <utility>

#include "planner/errors.hpp"
#include "planner/planning.hpp"
#include "planner/spline.hpp"
#include "scene/mesh.hpp"
#include "scene/problem.hpp"

namespace cubeplan::widgets {

namespace {

/// "field: problem" for the user: the scene is in memory, its file name is not the point.
QString messageOf(const Error& e) {
  if (e.field().empty()) {
    return QString::fromStdString(e.what());
  }
  return QString::fromStdString(e.field() + ": " + e.problem());
}

// Replaces the polylines of `paths` (start → waypoints → goal) by the trajectories the
// waypoints produce: the position curve fitted through them, at `points` times. Only for
// the spline methods at a fixed horizon (a free horizon's stage horizon, burn–coast and
// air-table paths are not known here: their polylines stay).
void drawAsTrajectories(const planner::PlanningProblem& problem, planner::IterationPaths& paths,
                        const planner::CrossEntropyIteration& it, int points) {
  const planner::ActuationMode mode = problem.layout.mode();
  if (problem.freeHorizon || problem.planar || mode == planner::ActuationMode::Underactuated) {
    return;
  }
  const planner::BoundaryConditions& boundary = problem.boundary;
  const double T = problem.generator.horizon;
  const planner::PositionSplineModel model(problem.generator.waypoints, T,
                                           planner::positionContinuity(mode));
  planner::PositionCurve curve;
  auto trajectory = [&](const Eigen::VectorXd& z, Eigen::Matrix3Xd& out) {
    model.fit(boundary.start.x, boundary.start.v, planner::samplePositions(problem, z),
              boundary.goalPosition, boundary.goalVelocity, curve);
    out.resize(3, points);
    for (int k = 0; k < points; ++k) {
      out.col(k) = curve.eval(T * k / (points - 1));
    }
  };
  try {
    for (std::size_t i = 0; i < paths.samples.size() && i < it.samples.size(); ++i) {
      trajectory(it.samples[i], paths.samples[i]);
    }
    if (it.bestZ.size() > 0) {
      trajectory(it.bestZ, paths.best);
    }
  } catch (const std::exception&) {
    // A sample the curves cannot be fitted through keeps its polyline.
  }
}

}  // namespace

struct PlannerRunner::Channel {
  std::mutex mutex;
  std::shared_ptr<const planner::IterationPaths> latest;    // not yet taken by the GUI
  std::vector<planner::CrossEntropyStatistics> statistics;  // not yet taken by the GUI
  bool posted = false;                                      // a deliver() call is queued
};

PlannerRunner::PlannerRunner(QObject* parent) : QObject(parent) {
  registerPlanningMetaTypes();
}

PlannerRunner::~PlannerRunner() {
  if (worker_.joinable()) {
    worker_.request_stop();
    worker_.join();
  }
  // Deliveries still queued for this object are discarded by ~QObject.
}

bool PlannerRunner::start(const scene::Scenario& scenario) {
  if (running_) {
    return false;
  }
  if (worker_.joinable()) {
    worker_.join();  // the previous run has posted its result: the thread is returning
  }
  auto snapshot = std::make_shared<const scene::Scenario>(scenario);
  auto channel = std::make_shared<Channel>();
  snapshot_ = snapshot;
  channel_ = channel;
  completed_.store(0);
  running_ = true;
  stopRequested_ = false;
  worker_ = std::jthread([this, snapshot, channel](std::stop_token stop) {
    const auto t0 = std::chrono::steady_clock::now();
    std::shared_ptr<const PlanResult> result;
    QString error;
    try {
      // The file format's rules (scene::validate), with the field paths a file would get.
      scene::throwIfInvalid(*snapshot, snapshot->name.empty() ? "scenario" : snapshot->name);
      scene::ScenarioProblem sp = scene::makePlanningProblem(*snapshot);
      scene::checkStartAndGoal(*snapshot, sp);  // names the obstacle and the depth
      const planner::PlanningProblem& problem = sp.problem;
      const auto observer = [&](const planner::CrossEntropyIteration& it) {
        auto editable =
            std::make_shared<planner::IterationPaths>(planner::iterationPaths(problem, it));
        drawAsTrajectories(problem, *editable, it, kIterationPathPoints);
        std::shared_ptr<const planner::IterationPaths> paths = std::move(editable);
        bool post = false;
        {
          std::lock_guard lock(channel->mutex);
          channel->latest = std::move(paths);
          channel->statistics.push_back(it.statistics);
          post = !channel->posted;
          channel->posted = true;
        }
        completed_.fetch_add(1);
        if (post) {
          QMetaObject::invokeMethod(
              this, [this, channel] { deliver(channel); }, Qt::QueuedConnection);
        }
      };
      planner::Plan plan = planner::plan(problem, observer, stop);
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      // The points of a failed plan that come too close to an obstacle (drawn marked).
      std::vector<char> colliding;
      if (sp.world && plan.minClearance < problem.constraints.clearance) {
        colliding.reserve(plan.trajectory.points.size());
        for (const planner::TrajectoryPoint& p : plan.trajectory.points) {
          colliding.push_back(
              sp.world->clearance(p.state.R, p.state.x) < problem.constraints.clearance ? 1 : 0);
        }
      }
      result = std::make_shared<const PlanResult>(PlanResult{
          *snapshot, std::move(plan), problem.layout, sp.warnings, seconds, std::move(colliding)});
    } catch (const Error& e) {
      error = messageOf(e);
    } catch (const std::exception& e) {
      error = QStringLiteral("planning failed: %1").arg(QString::fromStdString(e.what()));
    }
    QMetaObject::invokeMethod(
        this, [this, result, error] { complete(result, error); }, Qt::QueuedConnection);
  });
  emit started();
  return true;
}

void PlannerRunner::stop() {
  if (running_ && worker_.joinable()) {
    stopRequested_ = true;
    worker_.request_stop();
  }
}

void PlannerRunner::deliver(const std::shared_ptr<Channel>& channel) {
  std::vector<planner::CrossEntropyStatistics> statistics;
  std::shared_ptr<const planner::IterationPaths> latest;
  {
    // The worker holds the lock for a few moves only, but it may be preempted meanwhile:
    // the GUI thread does not wait for it, it comes back through the event loop.
    std::unique_lock lock(channel->mutex, std::try_to_lock);
    if (!lock.owns_lock()) {
      QMetaObject::invokeMethod(
          this, [this, channel] { deliver(channel); }, Qt::QueuedConnection);
      return;
    }
    statistics.swap(channel->statistics);
    latest = std::move(channel->latest);
    channel->latest.reset();
    channel->posted = false;
  }
  for (const planner::CrossEntropyStatistics& s : statistics) {
    emit progress(s);
  }
  if (latest) {
    emit iteration(std::move(latest));
  }
}

void PlannerRunner::complete(std::shared_ptr<const PlanResult> result, const QString& error) {
  running_ = false;
  if (result) {
    emit finished(std::move(result));
  } else {
    emit failed(error);
  }
}

}  // namespace cubeplan::widgets
