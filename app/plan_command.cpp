// `cubeplan-cli plan`, `validate` and `list`: scenario files in, plan files out.
#include "app/plan_command.hpp"

#include <QApplication>
#include <QByteArray>
#include <QtCharts/QChart>
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>
#include <sstream>
#include <stop_token>
#include <thread>

#include "planner/ccsds.hpp"
#include "planner/dynamics.hpp"
#include "planner/errors.hpp"
#include "planner/export.hpp"
#include "planner/planning.hpp"
#include "planner/so3.hpp"
#include "scene/atomic_file.hpp"
#include "scene/collision_world.hpp"
#include "scene/mesh.hpp"
#include "scene/problem.hpp"
#include "scene/scenario.hpp"
#include "widgets/plots/chart_render.hpp"
#include "widgets/plots/chart_style.hpp"
#include "widgets/plots/plan_charts.hpp"
#include "widgets/plots/plan_series.hpp"
#include "widgets/plots/study_chart.hpp"

namespace cubeplan::app {

namespace {

std::atomic<bool> gInterrupted{false};

extern "C" void onSigint(int) {
  gInterrupted.store(true);
}

scene::LoadResult loadScenarioOrBuiltin(const std::string& what) {
  const auto names = scene::builtinScenarioNames();
  if (!std::filesystem::exists(what) &&
      std::find(names.begin(), names.end(), what) != names.end()) {
    return scene::loadBuiltinScenario(what);
  }
  return scene::loadScenario(what);
}

nlohmann::ordered_json vec(const Eigen::Vector3d& v) {
  return {v.x(), v.y(), v.z()};
}

std::string toStdString(const QByteArray& bytes) {
  return std::string(bytes.constData(), static_cast<std::size_t>(bytes.size()));
}

// Qt's messages while plotting: warnings reach stderr marked as Qt's, except the
// offscreen platform's note that XDG_RUNTIME_DIR is unset (harmless for rendering files).
void plotMessage(QtMsgType type, const QMessageLogContext&, const QString& message) {
  if (type == QtDebugMsg || type == QtInfoMsg || message.contains("XDG_RUNTIME_DIR")) {
    return;
  }
  std::fprintf(stderr, "cubeplan-cli: Qt: %s\n", message.toLocal8Bit().constData());
}

// Runs `render` with a QApplication (Qt Charts needs one), created for the call only and
// on the offscreen platform unless QT_QPA_PLATFORM says otherwise, so that the command
// line works without a display.
template <class F>
auto withPlotApplication(F&& render) {
  if (QCoreApplication::instance() != nullptr) {
    return render();
  }
  if (qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM")) {
    qputenv("QT_QPA_PLATFORM", "offscreen");
  }
  const QtMessageHandler previous = qInstallMessageHandler(plotMessage);
  struct Restore {
    QtMessageHandler handler;
    ~Restore() { qInstallMessageHandler(handler); }
  } restore{previous};
  int argc = 1;
  char name[] = "cubeplan-cli";
  char* argv[] = {name, nullptr};
  QApplication app(argc, argv);
  return render();
}

// The output directory (and its parents); FileWriteError naming it when it cannot be made.
void createOutputDirectory(const std::filesystem::path& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) {
    throw scene::FileWriteError(dir.string(), "cannot create the directory: " + error.message());
  }
}

using ChartPtr = std::unique_ptr<QChart>;

// The plan plots as PNG files: path.png (two projections side by side), thrust.png,
// torque.png (when the plan has torque), velocity.png, angular_velocity.png,
// convergence.png.
std::vector<OutputFile> renderPlanPlots(const planner::Plan& plan,
                                        const planner::ThrusterLayout& layout,
                                        const scene::Scenario& scenario) {
  return withPlotApplication([&] {
    const widgets::PlanSeries series = widgets::planSeries(plan, layout);
    const QSize size(widgets::kDefaultChartWidth, widgets::kDefaultChartHeight);
    std::vector<OutputFile> files;
    for (widgets::PlotKind kind : widgets::availablePlotKinds(series)) {
      std::vector<ChartPtr> owned;
      std::vector<QChart*> charts;
      QSize imageSize = size;
      if (kind == widgets::PlotKind::Path) {
        for (QChart* c : widgets::makePathCharts(series, &scenario)) {
          owned.emplace_back(c);
          charts.push_back(c);
        }
        imageSize = QSize(1600, 800);
      } else {
        owned.emplace_back(widgets::makeChart(kind, series, &scenario));
        charts.push_back(owned.back().get());
      }
      files.push_back(
          {widgets::plotFileName(kind).toStdString(),
           toStdString(widgets::renderChartsData(charts, imageSize, widgets::ImageFormat::Png))});
    }
    return files;
  });
}

// A KVN value from free text: printable ASCII, blanks as '_', "UNKNOWN" when empty.
std::string kvnName(const std::string& text) {
  std::string out;
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    out += u > 0x20 && u < 0x7f && c != '=' ? c : '_';
  }
  return out.empty() ? "UNKNOWN" : out.substr(0, 80);
}

// The current time as a CCSDS UTC time tag (CREATION_DATE).
std::string utcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

// The OEM/AEM metadata of a plan of scenario `s`.
planner::CcsdsMetadata ccsdsMetadata(const scene::Scenario& s, const std::string& epoch) {
  planner::CcsdsMetadata m;
  m.objectName = kvnName(s.name);
  m.centerName = kvnName(s.name) + "_ORIGIN";
  m.epoch = epoch;
  m.creationDate = utcNow();
  m.frame = planner::ccsdsFrameFor(s.environment.model);
  m.comments.push_back(std::string("Planned by CubePlan ") + CUBEPLAN_VERSION + ", scenario " +
                       kvnName(s.name) + ".");
  char buf[320];
  switch (s.environment.model) {
    case planner::Environment::Model::Hcw:
      std::snprintf(buf, sizeof buf,
                    "HCW relative motion, orbit rate %.8g rad/s; CENTER_NAME is the scenario "
                    "origin,",
                    s.environment.orbitRate);
      m.comments.push_back(buf);
      m.comments.push_back("the reference point on the target's circular orbit.");
      break;
    case planner::Environment::Model::Gravity:
      std::snprintf(buf, sizeof buf,
                    "Constant gravity (%.6g, %.6g, %.6g) m/s**2 in the scenario axes; "
                    "CENTER_NAME is",
                    s.environment.gravity.x(), s.environment.gravity.y(),
                    s.environment.gravity.z());
      m.comments.push_back(buf);
      m.comments.push_back("the scenario origin.");
      break;
    case planner::Environment::Model::Polyhedron:
      std::snprintf(buf, sizeof buf,
                    "Polyhedron gravity of obstacle '%.40s' (%s %.6g %s), body spin "
                    "(%.6g, %.6g, %.6g) rad/s;",
                    s.environment.body.c_str(), s.environment.gm > 0.0 ? "GM" : "density",
                    s.environment.gm > 0.0 ? s.environment.gm : s.environment.density,
                    s.environment.gm > 0.0 ? "m**3/s**2" : "kg/m**3", s.environment.spin.x(),
                    s.environment.spin.y(), s.environment.spin.z());
      m.comments.push_back(buf);
      m.comments.push_back("body-fixed scenario axes; CENTER_NAME is the scenario origin.");
      break;
    case planner::Environment::Model::None:
      m.comments.push_back("No external force; CENTER_NAME is the scenario origin.");
      break;
  }
  return m;
}

// The paper's figures for a built-in scenario that reproduces one of its examples.
struct PaperFigures {
  const char* scenario;          ///< the built-in scenario
  const char* example;           ///< the paper's example, for the printout
  double deltaV;                 ///< m/s
  double angularMomentumChange;  ///< N m s; NaN when the paper gives none
};
constexpr PaperFigures kPaperFigures[] = {
    {"reconfiguration-acsz", "ACS+Z reconfiguration, N = 1000", 0.089, 0.035},
    {"crater-acsz", "ACS+Z crater sampling, 10 iterations", 0.126, 0.051},
    {"crater-t10", "T10 crater sampling, iteration 6", 0.86,
     std::numeric_limits<double>::quiet_NaN()},
};

// The scenario as JSON without what does not change the problem (name, description,
// and the optimizer's seed, threads, samples and iterations, which the command line
// may override), mesh paths resolved.
nlohmann::ordered_json problemIdentity(scene::Scenario s) {
  s.name.clear();
  s.description.clear();
  s.planner.seed = 0;
  s.planner.threads = 0;
  s.planner.samples = 2;
  s.planner.iterations = 1;
  for (scene::ObstacleSpec& o : s.obstacles) {
    o.mesh = o.meshResolved;
  }
  return scene::toJsonValue(s);
}

// The paper's figures when `s` is the paper's example (the built-in scenario of that
// name, changed at most in the settings problemIdentity ignores); else null.
const PaperFigures* paperFiguresFor(const scene::Scenario& s) {
  for (const PaperFigures& f : kPaperFigures) {
    if (s.name != f.scenario) {
      continue;
    }
    try {
      const scene::LoadResult builtin = scene::loadBuiltinScenario(f.scenario);
      return problemIdentity(builtin.scenario) == problemIdentity(s) ? &f : nullptr;
    } catch (const std::exception&) {
      return nullptr;  // no resources: nothing to compare with
    }
  }
  return nullptr;
}

}  // namespace

int runList() {
  for (const std::string& name : scene::builtinScenarioNames()) {
    const scene::LoadResult r = scene::loadBuiltinScenario(name);
    std::printf("%-24s %s\n", name.c_str(), r.scenario.description.c_str());
  }
  return kExitOk;
}

int runValidate(const std::string& path) {
  const scene::LoadResult r = loadScenarioOrBuiltin(path);
  for (const std::string& w : r.warnings) {
    std::fprintf(stderr, "warning: %s\n", w.c_str());
  }
  const scene::ScenarioProblem sp = scene::makePlanningProblem(r.scenario);
  for (const std::string& w : sp.warnings) {
    std::fprintf(stderr, "warning: %s\n", w.c_str());
  }
  sp.problem.validate();
  scene::checkStartAndGoal(r.scenario, sp);
  std::printf("%s: valid (%zu obstacles, %s, %s environment)\n", path.c_str(),
              r.scenario.obstacles.size(), sp.problem.layout.name().c_str(),
              sp.problem.environment.modelName());
  return kExitOk;
}

std::vector<OutputFile> planFiles(const scene::Scenario& s, const planner::Plan& plan,
                                  const planner::ThrusterLayout& layout, const PlanOptions& o) {
  if (!plan.timeline) {
    throw planner::InvalidInput("plan", "there is no planned motion to export");
  }
  if (o.minOnTime && !(*o.minOnTime > 0.0 && std::isfinite(*o.minOnTime))) {
    throw planner::InvalidInput("--min-on-time", "must be a positive number of seconds");
  }
  nlohmann::ordered_json j;
  j["cubeplan_plan"] = 1;
  j["status"] = planner::toString(plan.status);
  j["method"] = planner::toString(plan.method);
  j["seeding"] = {{"method", planner::toString(s.planner.seeding)},
                  {"paths", plan.seedPaths},
                  {"seconds", plan.seedingSeconds}};
  j["descent"] = {{"steps", plan.descentSteps},
                  {"optimizer_cost", std::isfinite(plan.descentCostBefore)
                                         ? nlohmann::ordered_json(plan.descentCostBefore)
                                         : nlohmann::ordered_json(nullptr)},
                  {"seconds", plan.descentSeconds}};
  j["scenario"] = scene::toJsonValue(s, o.outDir);
  const planner::Metrics& m = plan.metrics;
  j["metrics"] = {
      {"delta_v", m.deltaV},
      {"angular_momentum_change", m.angularMomentumChange},
      {"fuel", m.fuel},
      {"duration", m.duration},
      {"min_clearance", std::isfinite(plan.minClearance) ? nlohmann::ordered_json(plan.minClearance)
                                                         : nlohmann::ordered_json(nullptr)},
      {"peak_thrust", m.peakThrust},
      {"peak_torque", m.peakTorque},
      {"peak_rate", m.peakRate},
      {"peak_speed", m.peakSpeed},
      {"cost", plan.cost},
      {"within_bounds", m.withinBounds()}};
  const planner::TrajectoryPoint first = plan.trajectory.points.front();
  const Eigen::Quaterniond q0 = planner::so3::toQuaternion(first.state.R);  // qw ≥ 0
  j["initial_state"] = {{"position", vec(first.state.x)},
                        {"velocity", vec(first.state.v)},
                        {"orientation", {q0.w(), q0.x(), q0.y(), q0.z()}},
                        {"angular_velocity", vec(first.state.w)}};
  nlohmann::ordered_json wps = nlohmann::ordered_json::array();
  for (int i = 0; i < plan.waypoints.cols(); ++i) {
    nlohmann::ordered_json w = {{"position", vec(plan.waypoints.col(i))}};
    if (static_cast<std::size_t>(i) < plan.waypointAttitudes.size()) {  // not burn-coast
      const Eigen::Quaterniond q = planner::so3::toQuaternion(plan.waypointAttitudes[i]);
      w["orientation"] = {q.w(), q.x(), q.y(), q.z()};
    }
    wps.push_back(w);
  }
  j["waypoints"] = wps;
  nlohmann::ordered_json iters = nlohmann::ordered_json::array();
  for (const planner::CrossEntropyStatistics& st : plan.iterations) {
    iters.push_back({{"iteration", st.iteration + 1},
                     {"best_cost", st.bestCost},
                     {"elite_threshold", st.eliteThreshold},
                     {"feasible_fraction", st.feasibleFraction},
                     {"components", st.components},
                     {"kl_divergence", st.klDivergence},
                     {"elapsed_seconds", st.elapsedSeconds}});
  }
  j["iterations"] = iters;
  const std::string planJson = j.dump(2) + "\n";
  const std::string traj = planner::trajectoryCsv(*plan.timeline, o.rate);
  const std::string cmds =
      o.minOnTime ? planner::commandsCsv(*plan.timeline, o.rate, planner::PwmOptions{*o.minOnTime})
                  : planner::commandsCsv(*plan.timeline, o.rate);
  // The CCSDS files carry the rows of trajectory.csv (planner::exportTimes; `check`
  // compares them).
  const std::vector<double> times = planner::exportTimes(plan.timeline->duration(), o.rate);
  std::vector<planner::State> states;
  for (const double t : times) {
    states.push_back(plan.timeline->at(t).state);
  }
  const planner::CcsdsMetadata meta = ccsdsMetadata(s, o.epoch);
  const std::string oem = planner::oemText(times, states, meta);
  const std::string aem = planner::aemText(times, states, meta);

  std::vector<OutputFile> files{{"plan.json", planJson},
                                {"trajectory.csv", traj},
                                {"commands.csv", cmds},
                                {"trajectory.oem", oem},
                                {"attitude.aem", aem}};
  if (o.plots) {
    for (OutputFile& f : renderPlanPlots(plan, layout, s)) {
      files.push_back(std::move(f));
    }
  }

  return files;
}

std::string writePlanFiles(const std::string& outDir, const std::vector<OutputFile>& files,
                           bool plots) {
  const std::filesystem::path dir(outDir);
  createOutputDirectory(dir);
  std::string written;
  for (const OutputFile& f : files) {
    scene::writeFileAtomically((dir / f.name).string(), f.contents);
    written += (written.empty() ? "" : ",") + f.name;
  }
  if (plots) {
    // A plot this plan does not have (torque.png after a layout without torque) must not
    // survive from an earlier plan into the same directory.
    for (widgets::PlotKind kind : widgets::allPlotKinds()) {
      const std::string name = widgets::plotFileName(kind).toStdString();
      if (std::none_of(files.begin(), files.end(),
                       [&name](const OutputFile& f) { return f.name == name; })) {
        std::error_code ignored;
        std::filesystem::remove(dir / name, ignored);
      }
    }
  }

  return written;
}

int runPlan(const PlanOptions& o) {
  if (o.minOnTime && !(*o.minOnTime > 0.0 && std::isfinite(*o.minOnTime))) {
    throw planner::InvalidInput("--min-on-time", "must be a positive number of seconds");
  }
  planner::ccsdsSecondsBetween(o.epoch, o.epoch, "--epoch");  // reject a bad epoch up front
  scene::LoadResult loaded = loadScenarioOrBuiltin(o.scenario);
  scene::Scenario& s = loaded.scenario;
  for (const std::string& w : loaded.warnings) {
    std::fprintf(stderr, "warning: %s\n", w.c_str());
  }
  if (o.seed)
    s.planner.seed = *o.seed;
  if (o.threads)
    s.planner.threads = *o.threads;
  if (o.samples)
    s.planner.samples = *o.samples;
  if (o.iterations)
    s.planner.iterations = *o.iterations;
  if (o.seeding) {
    s.planner.seeding = *o.seeding;
  }
  scene::ScenarioProblem sp = scene::makePlanningProblem(s);
  for (const std::string& w : sp.warnings) {
    std::fprintf(stderr, "warning: %s\n", w.c_str());
  }

  // Refuse a start or goal inside an obstacle before the iteration table starts.
  sp.problem.validate();
  scene::checkStartAndGoal(s, sp);

  char horizon[96];
  if (sp.problem.freeHorizon) {
    std::snprintf(horizon, sizeof horizon, "T free in [%g, %g] s (guess %g s)",
                  sp.problem.freeHorizon->min, sp.problem.freeHorizon->max,
                  sp.problem.generator.horizon);
  } else {
    std::snprintf(horizon, sizeof horizon, "T = %g s", sp.problem.generator.horizon);
  }
  std::printf("planning %s: %s, %s, %s, m = %d, N = %d\n", s.name.c_str(),
              sp.problem.layout.name().c_str(), sp.problem.environment.modelName(), horizon,
              sp.problem.generator.waypoints, sp.problem.optimizer.samples);
  std::printf("%5s %14s %14s %9s %9s\n", "iter", "best cost", "elite <=", "feasible", "time [s]");
  std::fflush(stdout);

  std::stop_source stop;
  gInterrupted.store(false);
  auto previous = std::signal(SIGINT, onSigint);
  std::jthread watcher([&stop](std::stop_token done) {
    while (!done.stop_requested()) {
      if (gInterrupted.load()) {
        stop.request_stop();
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  const planner::Plan plan = planner::plan(
      sp.problem,
      [](const planner::CrossEntropyIteration& it) {
        const auto& st = it.statistics;
        std::printf("%5d %14.6g %14.6g %8.1f%% %9.2f\n", st.iteration + 1, st.bestCost,
                    st.eliteThreshold, 100.0 * st.feasibleFraction, st.elapsedSeconds);
        std::fflush(stdout);
      },
      stop.get_token());
  watcher.request_stop();
  watcher.join();
  std::signal(SIGINT, previous);

  if (!plan.timeline) {
    std::fprintf(stderr, "no feasible plan%s: no sample met every constraint\n",
                 plan.status == planner::PlanStatus::Cancelled ? " (cancelled)" : "");
    return plan.status == planner::PlanStatus::Cancelled ? kExitCancelled : kExitNoFeasiblePlan;
  }

  // Everything is computed in memory first; files are written atomically afterwards.
  const std::vector<OutputFile> files = planFiles(s, plan, sp.problem.layout, o);
  const std::string written = writePlanFiles(o.outDir, files, o.plots);
  const planner::Metrics& m = plan.metrics;

  std::printf("\n%s after %zu iterations: cost %.6g\n", planner::toString(plan.status),
              plan.iterations.size(), plan.cost);
  if (plan.descentSteps > 0) {
    std::printf("  local descent: %d step(s) from the optimizer's cost %.6g, %.1f ms\n",
                plan.descentSteps, plan.descentCostBefore, 1e3 * plan.descentSeconds);
  }
  if (s.planner.seeding == planner::SeedingMethod::RrtStar) {
    std::printf("  seeding: RRT* found %d of %d path(s) in %.2f s\n", plan.seedPaths,
                s.planner.seedingPaths, plan.seedingSeconds);
  }
  if (const PaperFigures* paper = paperFiguresFor(s)) {
    std::printf("  delta-V %.4f m/s (the paper, %s: %.3g)\n", m.deltaV, paper->example,
                paper->deltaV);
    if (std::isfinite(paper->angularMomentumChange)) {
      std::printf("  angular momentum change %.4f N m s (the paper: %.3g)\n",
                  m.angularMomentumChange, paper->angularMomentumChange);
    } else {
      std::printf("  angular momentum change %.4f N m s\n", m.angularMomentumChange);
    }
  } else {
    std::printf("  delta-V %.4f m/s\n", m.deltaV);
    std::printf("  angular momentum change %.4f N m s\n", m.angularMomentumChange);
  }
  std::printf("  fuel %.4f N s, duration %.1f s, min clearance %.3f m, peak rate %.3f rad/s\n",
              m.fuel, m.duration, plan.minClearance, m.peakRate);
  std::printf("wrote %s/{%s}\n", o.outDir.c_str(), written.c_str());
  switch (plan.status) {
    case planner::PlanStatus::Planned:
      return kExitOk;
    case planner::PlanStatus::Cancelled:
      return kExitCancelled;
    case planner::PlanStatus::NoFeasiblePlan:
      break;
  }
  return kExitNoFeasiblePlan;
}

namespace {

std::string readText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw planner::InvalidInput(path.string(), "cannot be opened");
  }
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Refuses a plan folder whose plan.json (`plan`, read from `file`) does not hold a
// planned motion: after exit 5 or 6 of `plan` the files hold the least-violating or the
// interrupted sample, which may collide or violate a bound.
void requirePlanned(const nlohmann::json& plan, const std::filesystem::path& file) {
  const std::string status = plan.contains("status") && plan["status"].is_string()
                                 ? plan["status"].get<std::string>()
                                 : std::string("(missing)");
  if (status == planner::toString(planner::PlanStatus::Planned)) {
    return;
  }
  std::string why = "this folder holds no plan that meets every constraint";
  if (status == planner::toString(planner::PlanStatus::NoFeasiblePlan)) {
    why =
        "no feasible plan was found: the files hold the least-violating sample, which may "
        "collide or break a bound";
  } else if (status == planner::toString(planner::PlanStatus::Cancelled)) {
    why =
        "planning was cancelled: the files hold the best sample so far, which may not meet "
        "every constraint";
  }
  throw planner::InvalidInput(file.string() + ": status",
                              "is '" + status + "', not 'planned': " + why);
}

/// The scenario a plan folder was planned for (plan.json's "scenario", mesh paths relative
/// to the folder). Throws unless plan.json is a CubePlan plan file whose status is planned.
scene::LoadResult readPlannedScenario(const std::filesystem::path& d) {
  const nlohmann::json plan = nlohmann::json::parse(readText(d / "plan.json"), nullptr, false);
  if (plan.is_discarded() || !plan.contains("scenario")) {
    throw planner::InvalidInput((d / "plan.json").string(), "is not a CubePlan plan file");
  }
  requirePlanned(plan, d / "plan.json");
  return scene::parseScenario(plan["scenario"].dump(), (d / "plan.json").string(), d.string());
}

}  // namespace

int runReplay(const std::string& dir) {
  const std::filesystem::path d(dir);
  const scene::LoadResult loaded = readPlannedScenario(d);
  const scene::Scenario& s = loaded.scenario;
  // First trajectory row: the state the plan starts from.
  const planner::TrajectoryRows traj =
      planner::parseTrajectoryCsv(readText(d / "trajectory.csv"), (d / "trajectory.csv").string());
  // The plan must start where the vehicle is: its first row against the scenario's start.
  const planner::State& first = traj.states.front();
  constexpr double kStartAttitude = 0.1;   // deg
  constexpr double kStartRate = 1e-5;      // rad/s
  constexpr double kStartPosition = 1e-6;  // m (and m/s): the rows hold 12 digits
  constexpr double kFinalRate = 1e-4;      // rad/s
  constexpr double kFinalAttitude = 0.5;   // deg
  const double deg = 180.0 / std::numbers::pi;
  const double startAngle = planner::so3::angleBetween(first.R, s.start.R) * deg;
  const double startRate = (first.w - s.start.w).norm();
  const double startPos = std::max((first.x - s.start.x).norm(), (first.v - s.start.v).norm());
  const bool startOk =
      startAngle <= kStartAttitude && startRate <= kStartRate && startPos <= kStartPosition;
  std::printf(
      "plan start against the scenario start: attitude %.3g deg (tolerance %g), rate %.3e rad/s "
      "(tolerance %g), position/velocity %.3e: %s\n",
      startAngle, kStartAttitude, startRate, kStartRate, startPos,
      startOk ? "starts at the start state" : "START MISMATCH");
  // Executed open loop from the scenario's own start state.
  planner::State x = s.start;
  const planner::CommandSequence seq = planner::parseCommandsCsv(readText(d / "commands.csv"));
  // The environment the plan was made in (the polyhedron's field built from its mesh).
  planner::Environment environment = s.environment;
  if (environment.model == planner::Environment::Model::Polyhedron) {
    environment.polyhedron = scene::makePolyhedronGravity(s);
  }
  const planner::Integrator integrator(s.vehicle.body, environment);
  for (std::size_t k = 0; k + 1 < seq.t.size(); ++k) {
    const planner::Wrench w = seq.wrench[k];
    x = integrator.integrate(x, seq.t[k], seq.t[k + 1], 0.05,
                             [&w](double, const planner::State&) { return w; });
  }
  const double dx = (x.x - s.goal.position).norm();
  const double dv = (x.v - s.goal.velocity).norm();
  const bool ok = dx <= s.goal.positionTolerance && dv <= s.goal.velocityTolerance;
  std::printf(
      "replayed %zu commands open loop: final position %.3e m from the goal "
      "(tolerance %g), velocity error %.3e m/s (tolerance %g): %s\n",
      seq.t.size(), dx, s.goal.positionTolerance, dv, s.goal.velocityTolerance,
      ok ? "goal reached" : "GOAL MISSED");
  const double dw = (x.w - s.goal.angularVelocity).norm();
  const bool rateOk = dw <= kFinalRate;
  bool attitudeOk = true;
  if (s.goal.orientation) {
    const double angle =
        planner::so3::angleBetween(x.R, s.goal.orientation->normalized().toRotationMatrix()) * deg;
    attitudeOk = angle <= kFinalAttitude;
    std::printf(
        "  final rate error %.3e rad/s (tolerance %g), attitude %.3g deg from the goal's "
        "(tolerance %g): %s\n",
        dw, kFinalRate, angle, kFinalAttitude,
        rateOk && attitudeOk ? "at the goal attitude and rate" : "GOAL ATTITUDE OR RATE MISSED");
  } else {
    std::printf("  final rate error %.3e rad/s (tolerance %g; goal attitude free): %s\n", dw,
                kFinalRate, rateOk ? "at the goal rate" : "GOAL RATE MISSED");
  }
  return ok && startOk && rateOk && attitudeOk ? kExitOk : kExitCheckFailed;
}

int runCheck(const std::string& dir) {
  const std::filesystem::path d(dir);
  const scene::LoadResult loaded = readPlannedScenario(d);
  const planner::CcsdsFrame frame = planner::ccsdsFrameFor(loaded.scenario.environment.model);
  const std::string csvPath = (d / "trajectory.csv").string();
  const planner::TrajectoryRows rows = planner::parseTrajectoryCsv(readText(csvPath), csvPath);
  const planner::OemEphemeris oem =
      planner::parseOem(readText(d / "trajectory.oem"), (d / "trajectory.oem").string());
  const planner::AemEphemeris aem =
      planner::parseAem(readText(d / "attitude.aem"), (d / "attitude.aem").string());
  std::vector<std::string> problems;
  if (oem.frame != frame || aem.frame != frame) {
    problems.push_back(std::string("the frame should be ") + planner::ccsdsFrameName(frame) +
                       " for this scenario's environment");
  }
  if (oem.startTime != aem.startTime || oem.stopTime != aem.stopTime) {
    problems.push_back("trajectory.oem and attitude.aem cover different time spans");
  }
  if (oem.t.size() != rows.t.size() || aem.t.size() != rows.t.size()) {
    problems.push_back("row counts differ: trajectory.csv " + std::to_string(rows.t.size()) +
                       ", trajectory.oem " + std::to_string(oem.t.size()) + ", attitude.aem " +
                       std::to_string(aem.t.size()));
  }
  double dt = 0, dx = 0, dv = 0, dR = 0, dw = 0;
  double xMax = 0, vMax = 0;  // the largest |position| and |velocity| in trajectory.csv
  const std::size_t n = std::min({rows.t.size(), oem.t.size(), aem.t.size()});
  for (std::size_t k = 0; k < n; ++k) {
    const planner::State& r = rows.states[k];
    xMax = std::max(xMax, r.x.norm());
    vMax = std::max(vMax, r.v.norm());
    dt = std::max({dt, std::abs(oem.t[k] - rows.t[k]), std::abs(aem.t[k] - rows.t[k])});
    dx = std::max(dx, (oem.position[k] - r.x).norm());
    dv = std::max(dv, (oem.velocity[k] - r.v).norm());
    dR = std::max(dR, planner::so3::angleBetween(aem.attitude[k], r.R));
    dw = std::max(dw, (aem.rate[k] - r.w).norm());
  }
  // trajectory.csv holds every value exactly (shortest round trip), the OEM and AEM 16
  // significant digits (km, km/s) and the CCSDS time tags microseconds: positions and
  // velocities agree to 1e-9 plus 1e-13 of the largest magnitude (4 km from the origin:
  // 4e-10 m, about 400 times the OEM's last digit).
  if (dt > 1e-6 || dx > 1e-9 + 1e-13 * xMax || dv > 1e-9 + 1e-13 * vMax || dR > 1e-9 || dw > 1e-9) {
    problems.push_back("values differ from trajectory.csv");
  }
  std::printf(
      "trajectory.oem (%s, %zu states) and attitude.aem (%zu attitudes), %s to %s %s, against "
      "trajectory.csv (%zu rows):\n  largest differences: time %.1e s, position %.1e m, "
      "velocity %.1e m/s, attitude %.1e rad, rate %.1e rad/s\n",
      planner::ccsdsFrameName(oem.frame), oem.t.size(), aem.t.size(), oem.startTime.c_str(),
      oem.stopTime.c_str(), oem.timeSystem.c_str(), rows.t.size(), dt, dx, dv, dR, dw);
  for (const std::string& p : problems) {
    std::printf("  %s\n", p.c_str());
  }
  std::printf("%s\n", problems.empty() ? "exports agree" : "EXPORTS DISAGREE");
  return problems.empty() ? kExitOk : kExitCheckFailed;
}

planner::SeedingMethod parseSeeding(const std::string& value, const std::string& option) {
  if (value == "none") {
    return planner::SeedingMethod::None;
  }
  if (value == "rrt_star") {
    return planner::SeedingMethod::RrtStar;
  }
  throw planner::InvalidInput(option, "expected none or rrt_star, got '" + value + "'");
}

int runBench(int repetitions, std::optional<int> threads,
             std::optional<planner::SeedingMethod> seeding) {
  if (repetitions < 1) {
    throw planner::InvalidInput("--repetitions", "must be at least 1");
  }
  scene::LoadResult loaded = scene::loadBuiltinScenario("reconfiguration-acsz");
  struct Setting {
    const char* label;
    int samples;
    int iterations;
  };
  const Setting settings[] = {{"paper (N = 1000, 11 iterations)", 1000, 11},
                              {"real time (N = 250, 10 iterations)", 250, 10}};
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  };
  std::printf(
      "cubeplan bench: reconfiguration-acsz (ACS+Z, T = 300 s, m = 4, h = 0.5 s), %d "
      "run(s) per setting, seeds 1..%d, %u hardware threads\n",
      repetitions, repetitions, std::thread::hardware_concurrency());
  std::printf(
      "the paper: 30 s on a 2 GHz Core i7 for N = 1000 and 11 iterations; "
      "dV = 0.089 m/s, dH = 0.035 N m s\n\n");
  std::printf("%-36s %10s %9s %12s %6s %10s %9s %10s %6s\n", "setting (medians)", "wall [s]",
              "cpu [s]", "per sample", "iter", "cost", "dV [m/s]", "dH [N m s]", "ok");
  for (const Setting& st : settings) {
    std::vector<double> wall, cpu, perSample, cost, dv, dh, iters;
    int planned = 0;
    for (int r = 1; r <= repetitions; ++r) {
      scene::Scenario s = loaded.scenario;
      s.planner.samples = st.samples;
      s.planner.iterations = st.iterations;
      s.planner.klTolerance = 0.0;  // run every iteration: the settings fix the count
      s.planner.seed = static_cast<std::uint64_t>(r);
      if (threads)
        s.planner.threads = *threads;
      if (seeding) {
        s.planner.seeding = *seeding;
      }
      const scene::ScenarioProblem sp = scene::makePlanningProblem(s);
      const auto t0 = std::chrono::steady_clock::now();
      const std::clock_t c0 = std::clock();  // CPU time of all threads: robust to load
      const planner::Plan plan = planner::plan(sp.problem);
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      cpu.push_back(static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC);
      const auto n = static_cast<double>(plan.iterations.size());
      wall.push_back(seconds);
      perSample.push_back(seconds / (n * st.samples));
      iters.push_back(n);
      cost.push_back(plan.cost);
      dv.push_back(plan.metrics.deltaV);
      dh.push_back(plan.metrics.angularMomentumChange);
      planned += plan.status == planner::PlanStatus::Planned ? 1 : 0;
    }
    std::printf("%-36s %10.3f %9.3f %9.1f us %6.0f %10.4f %9.4f %10.4f %3d/%d\n", st.label,
                median(wall), median(cpu), 1e6 * median(perSample), median(iters), median(cost),
                median(dv), median(dh), planned, repetitions);
  }
  return kExitOk;
}

namespace {

// [0, 1) from the top 53 bits: the same numbers on every platform (std distributions are
// implementation defined).
double unit(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

// Uniformly distributed rotation (Shoemake's subgroup algorithm).
Eigen::Quaterniond randomRotation(std::mt19937_64& rng) {
  const double u1 = unit(rng);
  const double u2 = 2.0 * std::numbers::pi * unit(rng);
  const double u3 = 2.0 * std::numbers::pi * unit(rng);
  const double a = std::sqrt(1.0 - u1);
  const double b = std::sqrt(u1);
  return Eigen::Quaterniond(a * std::cos(u2), a * std::sin(u2), b * std::cos(u3), b * std::sin(u3));
}

double obstacleVolume(const scene::ObstacleSpec& o) {
  switch (o.shape) {
    case scene::ObstacleSpec::Shape::Box:
      return o.size.prod();
    case scene::ObstacleSpec::Shape::Sphere:
      return 4.0 / 3.0 * std::numbers::pi * o.radius * o.radius * o.radius;
    case scene::ObstacleSpec::Shape::Mesh:
      break;
  }
  return std::numeric_limits<double>::infinity();  // a mesh (e.g. a surface) stays put
}

constexpr double kStudyStartGoalClearance = 0.15;  // m, see runStudy's documentation

// Placement p of the study (documented at runStudy in plan_command.hpp).
scene::Scenario studyPlacement(const scene::Scenario& base, int p) {
  scene::Scenario s = base;
  std::size_t large = 0;
  for (std::size_t i = 1; i < s.obstacles.size(); ++i) {
    if (obstacleVolume(s.obstacles[i]) > obstacleVolume(s.obstacles[large])) {
      large = i;
    }
  }
  const Eigen::Vector3d lo0 = s.start.x.cwiseMin(s.goal.position);
  const Eigen::Vector3d hi0 = s.start.x.cwiseMax(s.goal.position);
  int mainAxis = 0;
  (hi0 - lo0).maxCoeff(&mainAxis);
  Eigen::Vector3d grow = Eigen::Vector3d::Constant(0.8);
  grow[mainAxis] = 0.1;
  const Eigen::Vector3d lo = lo0 - grow;
  const Eigen::Vector3d hi = hi0 + grow;
  std::mt19937_64 rng(static_cast<std::uint64_t>(p));
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    if (i == large) {
      continue;
    }
    scene::ObstacleSpec& o = s.obstacles[i];
    for (int attempt = 0;; ++attempt) {
      if (attempt == 10000) {
        throw planner::InvalidInput("bench --study", "cannot place obstacle '" + o.name +
                                                         "' clear of the start and the goal");
      }
      for (int k = 0; k < 3; ++k) {
        o.position[k] = lo[k] + (hi[k] - lo[k]) * unit(rng);
      }
      o.orientation = randomRotation(rng);
      scene::Scenario one = s;
      one.obstacles = {o};
      const scene::CollisionWorld world = scene::buildCollisionWorld(one);
      if (world.clearance(s.start.R, s.start.x) >= kStudyStartGoalClearance &&
          world.clearance(s.start.R, s.goal.position) >= kStudyStartGoalClearance) {
        break;
      }
    }
  }
  return s;
}

struct StudyRun {
  int samples = 0;
  int placement = 0;
  std::uint64_t seed = 0;
  std::vector<planner::CrossEntropyStatistics> iterations;
  double finalCost() const {
    return iterations.empty() ? std::numeric_limits<double>::infinity()
                              : iterations.back().bestCost;
  }
};

std::string csvNumber(double v) {
  if (std::isinf(v)) {
    return v > 0 ? "inf" : "-inf";
  }
  if (std::isnan(v)) {
    return "nan";
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

int runStudy(const StudyOptions& o) {
  if (o.placements < 1) {
    throw planner::InvalidInput("--placements", "must be at least 1");
  }
  if (o.iterations < 1) {
    throw planner::InvalidInput("--iterations", "must be at least 1");
  }
  if (o.repetitions < 1) {
    throw planner::InvalidInput("--repetitions", "must be at least 1");
  }
  if (o.samples.empty()) {
    throw planner::InvalidInput("--samples-list", "needs at least one sample count");
  }
  for (int n : o.samples) {
    if (n < 2) {
      throw planner::InvalidInput("--samples-list", "every sample count must be at least 2");
    }
  }
  const scene::LoadResult loaded = scene::loadBuiltinScenario("reconfiguration-acsz");
  const int runs = o.placements * o.repetitions * static_cast<int>(o.samples.size());
  std::printf(
      "cubeplan bench --study: reconfiguration-acsz (ACS+Z, T = 300 s, m = 4), %d random "
      "obstacle placement(s) (seeds 1..%d), N =",
      o.placements, o.placements);
  for (int n : o.samples) {
    std::printf(" %d", n);
  }
  std::printf(
      ", %d iterations each (no KL stop, no local descent), planner seed(s) 1..%d: %d runs, %u "
      "hardware threads\n\n",
      o.iterations, o.repetitions, runs, std::thread::hardware_concurrency());
  std::fflush(stdout);

  std::vector<StudyRun> results;
  const auto t0 = std::chrono::steady_clock::now();
  for (int p = 1; p <= o.placements; ++p) {
    const scene::Scenario placed = studyPlacement(loaded.scenario, p);
    for (int n : o.samples) {
      for (int r = 1; r <= o.repetitions; ++r) {
        scene::Scenario s = placed;
        s.planner.samples = n;
        s.planner.iterations = o.iterations;
        s.planner.klTolerance = 0.0;  // run every iteration: the study fixes the count
        s.planner.descentSteps = 0;   // the optimizer's convergence alone (Fig. 6)
        s.planner.seed = static_cast<std::uint64_t>(r);
        if (o.threads)
          s.planner.threads = *o.threads;
        const scene::ScenarioProblem sp = scene::makePlanningProblem(s);
        const planner::Plan plan = planner::plan(sp.problem);
        StudyRun run{n, p, static_cast<std::uint64_t>(r), plan.iterations};
        const double seconds = run.iterations.empty() ? 0.0 : run.iterations.back().elapsedSeconds;
        std::printf("placement %2d, N = %4d, seed %d: cost %.5g after %zu iterations, %.1f s\n", p,
                    n, r, run.finalCost(), run.iterations.size(), seconds);
        std::fflush(stdout);
        results.push_back(std::move(run));
      }
    }
  }
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // Reference per placement: the least final cost of any run on it.
  std::vector<double> reference(static_cast<std::size_t>(o.placements) + 1,
                                std::numeric_limits<double>::infinity());
  for (const StudyRun& r : results) {
    reference[r.placement] = std::min(reference[r.placement], r.finalCost());
  }

  std::string csv =
      "samples,placement,seed,iteration,elapsed_s,best_cost,normalized_cost,elite_threshold,"
      "feasible_fraction\n";
  for (const StudyRun& r : results) {
    for (const planner::CrossEntropyStatistics& st : r.iterations) {
      csv += std::to_string(r.samples) + "," + std::to_string(r.placement) + "," +
             std::to_string(r.seed) + "," + std::to_string(st.iteration + 1) + "," +
             csvNumber(st.elapsedSeconds) + "," + csvNumber(st.bestCost) + "," +
             csvNumber(std::isfinite(st.bestCost) ? st.bestCost / reference[r.placement]
                                                  : st.bestCost) +
             "," + csvNumber(st.eliteThreshold) + "," + csvNumber(st.feasibleFraction) + "\n";
    }
  }

  // Means per N and iteration over the runs, drawn from the first iteration at which
  // every run has a feasible plan.
  std::vector<widgets::CostCurve> curves;
  for (int n : o.samples) {
    widgets::CostCurve c;
    c.label = "N = " + std::to_string(n);
    for (int i = 0; i < o.iterations; ++i) {
      double cost = 0.0, seconds = 0.0;
      int count = 0;
      bool all = true;
      for (const StudyRun& r : results) {
        if (r.samples != n) {
          continue;
        }
        if (i >= static_cast<int>(r.iterations.size()) ||
            !std::isfinite(r.iterations[i].bestCost) || !std::isfinite(reference[r.placement])) {
          all = false;
          continue;
        }
        cost += r.iterations[i].bestCost / reference[r.placement];
        seconds += r.iterations[i].elapsedSeconds;
        ++count;
      }
      if (all && count > 0) {
        c.iteration.push_back(i + 1.0);
        c.seconds.push_back(seconds / count);
        c.cost.push_back(cost / count);
      }
    }
    curves.push_back(std::move(c));
  }

  std::vector<OutputFile> files{{"study.csv", csv}};
  if (o.plots) {
    files.push_back(
        {"study.png", withPlotApplication([&] {
           const QString yTitle = QStringLiteral("mean cost / best final cost on the placement");
           ChartPtr byIteration(widgets::makeCostStudyChart(
               curves, widgets::StudyAxis::Iteration,
               QStringLiteral("Cost against iterations (%1 placement%2)")
                   .arg(o.placements)
                   .arg(o.placements == 1 ? "" : "s"),
               yTitle));
           ChartPtr byTime(widgets::makeCostStudyChart(curves, widgets::StudyAxis::Runtime,
                                                       QStringLiteral("Cost against runtime"),
                                                       yTitle));
           return toStdString(widgets::renderChartsData(
               {byIteration.get(), byTime.get()}, QSize(1600, 700), widgets::ImageFormat::Png));
         })});
  }
  const std::filesystem::path dir(o.outDir);
  createOutputDirectory(dir);
  std::string written;
  for (const OutputFile& f : files) {
    scene::writeFileAtomically((dir / f.name).string(), f.contents);
    written += (written.empty() ? "" : ",") + f.name;
  }

  // Summary: cost at iteration 10 (or the last, if fewer) against the final cost.
  const int early = std::min(10, o.iterations);
  std::printf(
      "\nstudy finished in %.1f s; mean over runs of cost(iteration %d) / cost(iteration %d):\n",
      total, early, o.iterations);
  const std::string timeEarly = "time@" + std::to_string(early) + " [s]";
  std::printf("%6s %6s %10s %16s %18s %13s %13s\n", "N", "runs", "feasible", "vs own final",
              "vs best final", timeEarly.c_str(), "time@end [s]");
  for (int n : o.samples) {
    double ownSum = 0.0, bestSum = 0.0, tEarly = 0.0, tEnd = 0.0;
    int count = 0, runsOfN = 0;
    for (const StudyRun& r : results) {
      if (r.samples != n) {
        continue;
      }
      ++runsOfN;
      if (static_cast<int>(r.iterations.size()) < early) {
        continue;
      }
      const double c = r.iterations[early - 1].bestCost;
      if (!std::isfinite(c) || !std::isfinite(r.finalCost())) {
        continue;
      }
      ownSum += c / r.finalCost();
      bestSum += c / reference[r.placement];
      tEarly += r.iterations[early - 1].elapsedSeconds;
      tEnd += r.iterations.back().elapsedSeconds;
      ++count;
    }
    if (count == 0) {
      std::printf("%6d %6d %7d/%-2d %16s %18s %13s %13s\n", n, runsOfN, count, runsOfN, "-", "-",
                  "-", "-");
      continue;
    }
    std::printf("%6d %6d %7d/%-2d %15.1f%% %17.1f%% %13.2f %13.2f\n", n, runsOfN, count, runsOfN,
                100.0 * (ownSum / count - 1.0), 100.0 * (bestSum / count - 1.0), tEarly / count,
                tEnd / count);
  }
  std::printf(
      "(percent: how much worse the cost at iteration %d is; 'best final': the least final "
      "cost of any run on the placement. The paper: N = 250 after 10 iterations is roughly "
      "20%% worse than after 100.)\n",
      early);
  std::printf("wrote %s/{%s}\n", o.outDir.c_str(), written.c_str());
  return kExitOk;
}

}  // namespace cubeplan::app
