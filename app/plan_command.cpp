// `cubeplan-cli plan`, `validate` and `list`: scenario files in, plan files out.
#include "app/plan_command.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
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
#include "scene/mesh.hpp"
#include "scene/problem.hpp"
#include "scene/scenario.hpp"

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
  char buf[160];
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
    case planner::Environment::Model::None:
      m.comments.push_back("No external force; CENTER_NAME is the scenario origin.");
      break;
  }
  return m;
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
  std::printf("%s: valid (%zu obstacles, %s, %s environment)\n", path.c_str(),
              r.scenario.obstacles.size(), sp.problem.layout.name().c_str(),
              sp.problem.environment.modelName());
  return kExitOk;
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
  scene::ScenarioProblem sp = scene::makePlanningProblem(s);
  for (const std::string& w : sp.warnings) {
    std::fprintf(stderr, "warning: %s\n", w.c_str());
  }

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
  nlohmann::ordered_json j;
  j["cubeplan_plan"] = 1;
  j["status"] = planner::toString(plan.status);
  j["method"] = planner::toString(plan.method);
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
  // The CCSDS files carry the rows of trajectory.csv: t = k / rate from 0 to T, the last
  // row at T exactly (as planner::trajectoryCsv samples; `check` compares them).
  std::vector<double> times;
  std::vector<planner::State> states;
  {
    const double T = plan.timeline->duration();
    const int n = static_cast<int>(std::floor(T * o.rate + 1e-9)) + 1;
    for (int k = 0; k < n; ++k) {
      const double t = (k == n - 1 && std::abs(k / o.rate - T) < 1e-9) ? T : k / o.rate;
      times.push_back(t);
      states.push_back(plan.timeline->at(t).state);
    }
  }
  const planner::CcsdsMetadata meta = ccsdsMetadata(s, o.epoch);
  const std::string oem = planner::oemText(times, states, meta);
  const std::string aem = planner::aemText(times, states, meta);

  std::filesystem::create_directories(o.outDir);
  scene::writeFileAtomically((std::filesystem::path(o.outDir) / "plan.json").string(), planJson);
  scene::writeFileAtomically((std::filesystem::path(o.outDir) / "trajectory.csv").string(), traj);
  scene::writeFileAtomically((std::filesystem::path(o.outDir) / "commands.csv").string(), cmds);
  scene::writeFileAtomically((std::filesystem::path(o.outDir) / "trajectory.oem").string(), oem);
  scene::writeFileAtomically((std::filesystem::path(o.outDir) / "attitude.aem").string(), aem);

  std::printf("\n%s after %zu iterations: cost %.6g\n", planner::toString(plan.status),
              plan.iterations.size(), plan.cost);
  std::printf("  delta-V %.4f m/s (paper, ACS+Z reconfiguration: 0.089)\n", m.deltaV);
  std::printf("  angular momentum change %.4f N m s (paper: 0.035)\n", m.angularMomentumChange);
  std::printf("  fuel %.4f N s, duration %.1f s, min clearance %.3f m, peak rate %.3f rad/s\n",
              m.fuel, m.duration, plan.minClearance, m.peakRate);
  std::printf("wrote %s/{plan.json,trajectory.csv,commands.csv,trajectory.oem,attitude.aem}\n",
              o.outDir.c_str());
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

}  // namespace

int runReplay(const std::string& dir) {
  const std::filesystem::path d(dir);
  const nlohmann::json plan = nlohmann::json::parse(readText(d / "plan.json"), nullptr, false);
  if (plan.is_discarded() || !plan.contains("scenario")) {
    throw planner::InvalidInput((d / "plan.json").string(), "is not a CubePlan plan file");
  }
  const scene::LoadResult loaded =
      scene::parseScenario(plan["scenario"].dump(), (d / "plan.json").string(), d.string());
  const scene::Scenario& s = loaded.scenario;
  // First trajectory row: the state the plan starts from.
  std::istringstream traj(readText(d / "trajectory.csv"));
  std::string line;
  std::getline(traj, line);
  if (!std::getline(traj, line)) {
    throw planner::InvalidInput((d / "trajectory.csv").string(), "has no data row");
  }
  double v[14];
  const char* p = line.c_str();
  for (double& x : v) {
    char* end = nullptr;
    x = std::strtod(p, &end);
    if (end == p) {
      throw planner::InvalidInput((d / "trajectory.csv").string(), "line 2: expected 14 numbers");
    }
    p = end + (*end == ',' ? 1 : 0);
  }
  planner::State x;
  x.x = Eigen::Vector3d(v[1], v[2], v[3]);
  x.v = Eigen::Vector3d(v[4], v[5], v[6]);
  x.R = planner::so3::fromQuaternion(Eigen::Quaterniond(v[7], v[8], v[9], v[10]));
  x.w = Eigen::Vector3d(v[11], v[12], v[13]);
  const planner::CommandSequence seq = planner::parseCommandsCsv(readText(d / "commands.csv"));
  const planner::Integrator integrator(s.vehicle.body, s.environment);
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
  return ok ? kExitOk : kExitCheckFailed;
}

int runCheck(const std::string& dir) {
  const std::filesystem::path d(dir);
  const nlohmann::json plan = nlohmann::json::parse(readText(d / "plan.json"), nullptr, false);
  if (plan.is_discarded() || !plan.contains("scenario")) {
    throw planner::InvalidInput((d / "plan.json").string(), "is not a CubePlan plan file");
  }
  const scene::LoadResult loaded =
      scene::parseScenario(plan["scenario"].dump(), (d / "plan.json").string(), d.string());
  const planner::CcsdsFrame frame = planner::ccsdsFrameFor(loaded.scenario.environment.model);
  const std::string csvPath = (d / "trajectory.csv").string();
  std::istringstream csv(readText(csvPath));
  std::string line;
  std::getline(csv, line);
  std::vector<std::array<double, 14>> rows;
  for (int lineNo = 2; std::getline(csv, line); ++lineNo) {
    if (line.empty())
      continue;
    std::array<double, 14> v{};
    const char* p = line.c_str();
    for (double& x : v) {
      char* end = nullptr;
      x = std::strtod(p, &end);
      if (end == p) {
        throw planner::InvalidInput(csvPath,
                                    "line " + std::to_string(lineNo) + ": expected 14 numbers");
      }
      p = end + (*end == ',' ? 1 : 0);
    }
    rows.push_back(v);
  }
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
  if (oem.t.size() != rows.size() || aem.t.size() != rows.size()) {
    problems.push_back("row counts differ: trajectory.csv " + std::to_string(rows.size()) +
                       ", trajectory.oem " + std::to_string(oem.t.size()) + ", attitude.aem " +
                       std::to_string(aem.t.size()));
  }
  double dt = 0, dx = 0, dv = 0, dR = 0, dw = 0;
  const std::size_t n = std::min({rows.size(), oem.t.size(), aem.t.size()});
  for (std::size_t k = 0; k < n; ++k) {
    const std::array<double, 14>& r = rows[k];
    const Eigen::Matrix3d R =
        planner::so3::fromQuaternion(Eigen::Quaterniond(r[7], r[8], r[9], r[10]));
    dt = std::max({dt, std::abs(oem.t[k] - r[0]), std::abs(aem.t[k] - r[0])});
    dx = std::max(dx, (oem.position[k] - Eigen::Vector3d(r[1], r[2], r[3])).norm());
    dv = std::max(dv, (oem.velocity[k] - Eigen::Vector3d(r[4], r[5], r[6])).norm());
    dR = std::max(dR, planner::so3::angleBetween(aem.attitude[k], R));
    dw = std::max(dw, (aem.rate[k] - Eigen::Vector3d(r[11], r[12], r[13])).norm());
  }
  // trajectory.csv holds 12 significant digits and the CCSDS time tags microseconds.
  if (dt > 1e-6 || dx > 1e-9 || dv > 1e-9 || dR > 1e-9 || dw > 1e-9) {
    problems.push_back("values differ from trajectory.csv");
  }
  std::printf(
      "trajectory.oem (%s, %zu states) and attitude.aem (%zu attitudes), %s to %s %s, against "
      "trajectory.csv (%zu rows):\n  largest differences: time %.1e s, position %.1e m, "
      "velocity %.1e m/s, attitude %.1e rad, rate %.1e rad/s\n",
      planner::ccsdsFrameName(oem.frame), oem.t.size(), aem.t.size(), oem.startTime.c_str(),
      oem.stopTime.c_str(), oem.timeSystem.c_str(), rows.size(), dt, dx, dv, dR, dw);
  for (const std::string& p : problems) {
    std::printf("  %s\n", p.c_str());
  }
  std::printf("%s\n", problems.empty() ? "exports agree" : "EXPORTS DISAGREE");
  return problems.empty() ? kExitOk : kExitCheckFailed;
}

int runBench(int repetitions, std::optional<int> threads) {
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
  std::printf("%-36s %10s %12s %6s %10s %9s %10s %6s\n", "setting (medians)", "wall [s]",
              "per sample", "iter", "cost", "dV [m/s]", "dH [N m s]", "ok");
  for (const Setting& st : settings) {
    std::vector<double> wall, perSample, cost, dv, dh, iters;
    int planned = 0;
    for (int r = 1; r <= repetitions; ++r) {
      scene::Scenario s = loaded.scenario;
      s.planner.samples = st.samples;
      s.planner.iterations = st.iterations;
      s.planner.klTolerance = 0.0;  // run every iteration: the settings fix the count
      s.planner.seed = static_cast<std::uint64_t>(r);
      if (threads)
        s.planner.threads = *threads;
      const scene::ScenarioProblem sp = scene::makePlanningProblem(s);
      const auto t0 = std::chrono::steady_clock::now();
      const planner::Plan plan = planner::plan(sp.problem);
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const auto n = static_cast<double>(plan.iterations.size());
      wall.push_back(seconds);
      perSample.push_back(seconds / (n * st.samples));
      iters.push_back(n);
      cost.push_back(plan.cost);
      dv.push_back(plan.metrics.deltaV);
      dh.push_back(plan.metrics.angularMomentumChange);
      planned += plan.status == planner::PlanStatus::Planned ? 1 : 0;
    }
    std::printf("%-36s %10.3f %9.1f us %6.0f %10.4f %9.4f %10.4f %3d/%d\n", st.label, median(wall),
                1e6 * median(perSample), median(iters), median(cost), median(dv), median(dh),
                planned, repetitions);
  }
  return kExitOk;
}

}  // namespace cubeplan::app
