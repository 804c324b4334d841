#include "widgets/planning/planner_runner.hpp"

#include <QMetaObject>
#include <chrono>
#include <exception>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <utility>

#include "planner/errors.hpp"
#include "scene/mesh.hpp"
#include "scene/problem.hpp"

namespace cubeplan::widgets {

namespace {

/// Checks the snapshot with the file format's rules (toJsonValue + parseScenario), so an
/// edited scene is refused with the same field paths a file would be, before planning.
void validateAsFile(const scene::Scenario& s) {
  namespace fs = std::filesystem;
  const std::string base = s.sourcePath.empty() ? fs::current_path().string()
                                                : fs::path(s.sourcePath).parent_path().string();
  const std::string name = s.name.empty() ? std::string("scenario") : s.name;
  scene::parseScenario(scene::toJsonValue(s, base).dump(), name, base);
}

/// "field: problem" for the user: the scene is in memory, its file name is not the point.
QString messageOf(const scene::ScenarioError& e) {
  if (e.field().empty()) {
    return QString::fromStdString(e.what());
  }
  return QString::fromStdString(e.field() + ": " + e.problem());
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
      validateAsFile(*snapshot);
      scene::ScenarioProblem sp = scene::makePlanningProblem(*snapshot);
      const planner::PlanningProblem& problem = sp.problem;
      const auto observer = [&](const planner::CrossEntropyIteration& it) {
        auto paths =
            std::make_shared<const planner::IterationPaths>(planner::iterationPaths(problem, it));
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
      result = std::make_shared<const PlanResult>(
          PlanResult{*snapshot, std::move(plan), problem.layout, sp.warnings, seconds});
    } catch (const scene::ScenarioError& e) {
      error = messageOf(e);
    } catch (const planner::InvalidInput& e) {
      error = QString::fromStdString(e.what());
    } catch (const scene::MeshError& e) {
      error = QString::fromStdString(e.what());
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
