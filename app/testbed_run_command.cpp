#include "app/testbed_run_command.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <optional>

#include "planner/errors.hpp"
#include "scene/atomic_file.hpp"
#include "scene/scenario.hpp"
#include "testbed/receding_horizon.hpp"

namespace cubeplan::app {

namespace {

constexpr int kOk = 0, kUsage = 2, kCheckFailed = 4;

double number(const std::vector<std::string>& args, std::size_t& i) {
  const std::string& name = args[i];
  if (i + 1 >= args.size()) {
    throw planner::InvalidInput(name, "needs a value");
  }
  const std::string& text = args[++i];
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || !std::isfinite(v)) {
    throw planner::InvalidInput(name, "expected a number, got '" + text + "'");
  }
  return v;
}

std::uint64_t integer(const std::vector<std::string>& args, std::size_t& i) {
  const std::string name = args[i];
  const double v = number(args, i);
  if (v != std::floor(v) || v < 0 || v > 1e15) {
    throw planner::InvalidInput(name, "must be a non-negative integer");
  }
  return static_cast<std::uint64_t>(v);
}

scene::LoadResult loadScenarioOrBuiltin(const std::string& what) {
  const auto names = scene::builtinScenarioNames();
  if (!std::filesystem::exists(what) &&
      std::find(names.begin(), names.end(), what) != names.end()) {
    return scene::loadBuiltinScenario(what);
  }
  return scene::loadScenario(what);
}

void createDirectory(const std::filesystem::path& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) {
    throw scene::FileWriteError(dir.string(), "cannot create the directory: " + error.message());
  }
}

struct Verdict {
  bool ok = true;
  std::string why;
};

// The acceptance figures of a docking run (issue: 1 cm, 2°, the contact-speed bound, no
// collision, ΔV ≤ 1.3× the open loop's); without a dock target the goal tolerance.
Verdict judge(const scene::Scenario& s, const testbed::ClosedLoopResult& r) {
  Verdict v;
  auto fail = [&v](const std::string& why) {
    v.ok = false;
    v.why += (v.why.empty() ? "" : "; ") + why;
  };
  const bool dock = !s.airTable->dockTarget.empty();
  if (dock && !r.docked) {
    fail("did not dock");
  }
  if (r.finalPositionError > (dock ? 0.01 : s.goal.positionTolerance)) {
    fail("position error above " + std::string(dock ? "1 cm" : "the goal tolerance"));
  }
  if (r.finalAttitudeError * 180.0 / std::numbers::pi > 2.0) {
    fail("attitude error above 2°");
  }
  if (dock && r.contactSpeed > s.airTable->maxContactSpeed) {
    fail("contact speed above air_table.max_contact_speed");
  }
  if (r.collisions > 0) {
    fail("collision");
  }
  if (r.deltaV > 1.3 * r.openLoopDeltaV) {
    fail("delta-V above 1.3× the open-loop plan's");
  }
  return v;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) {
    return 0.0;
  }
  std::sort(v.begin(), v.end());
  const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())) - 1.0);
  return v[std::min(k, v.size() - 1)];
}

}  // namespace

int runTestbedRunUnchecked(const std::vector<std::string>& args);

int runTestbedRun(const std::vector<std::string>& args) {
  try {
    return runTestbedRunUnchecked(args);
  } catch (const testbed::NoFeasiblePlan& e) {
    std::fprintf(stderr, "cubeplan-cli testbed run: no feasible plan: %s\n", e.what());
    return 5;
  }
}

int runTestbedRunUnchecked(const std::vector<std::string>& args) {
  std::string scenarioName, outDir;
  bool sim = false;
  std::uint64_t seed = 1, seeds = 0;
  testbed::ClosedLoopOptions options;
  for (std::size_t i = 2; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--sim") {
      sim = true;
    } else if (a == "--seed") {
      seed = integer(args, i);
    } else if (a == "--seeds") {
      seeds = integer(args, i);
    } else if (a == "--offset-pos") {
      options.offsetPosition = number(args, i);
    } else if (a == "--offset-deg") {
      options.offsetDegrees = number(args, i);
    } else if (a == "--out") {
      if (i + 1 >= args.size()) {
        throw planner::InvalidInput("--out", "needs a value");
      }
      outDir = args[++i];
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "cubeplan-cli testbed run: unknown option '%s'\n", a.c_str());
      return kUsage;
    } else if (scenarioName.empty()) {
      scenarioName = a;
    } else {
      std::fprintf(stderr, "cubeplan-cli testbed run: more than one scenario given\n");
      return kUsage;
    }
  }
  if (scenarioName.empty() || outDir.empty() || !sim) {
    std::fputs(
        "usage: cubeplan-cli testbed run SCENARIO --sim [--seed S] [--seeds N] "
        "[--offset-pos M] [--offset-deg D] --out DIR\n"
        "(--sim: against the simulated puck, the only target of `run`)\n",
        stderr);
    return kUsage;
  }
  if (seeds == 0 && std::find(args.begin(), args.end(), "--seeds") != args.end()) {
    throw planner::InvalidInput("--seeds", "must be at least 1");
  }
  const scene::LoadResult loaded = loadScenarioOrBuiltin(scenarioName);
  const scene::Scenario& s = loaded.scenario;
  for (const std::string& w : loaded.warnings) {
    std::fprintf(stderr, "warning: %s\n", w.c_str());
  }
  if (!s.airTable) {
    throw planner::InvalidInput("air_table", s.name + " is not an air-table scenario");
  }
  const std::filesystem::path out(outDir);
  auto runOne = [&](std::uint64_t k, const std::filesystem::path& dir) {
    testbed::ClosedLoopOptions o = options;
    o.seed = k;
    testbed::ClosedLoopResult r = testbed::runClosedLoop(s, o);
    createDirectory(dir);
    scene::writeFileAtomically((dir / "telemetry.csv").string(), testbed::telemetryCsv(r));
    scene::writeFileAtomically((dir / "summary.json").string(), testbed::summaryJson(r));
    return r;
  };
  if (seeds == 0) {
    const testbed::ClosedLoopResult r = runOne(seed, out);
    const Verdict v = judge(s, r);
    std::printf(
        "%s, seed %llu: %s, position error %.2f mm, attitude error %.3f deg, contact speed "
        "%.2f mm/s, %d collisions, %d cycles, %.1f%% feasible, re-plan p50 %.2f ms p99 %.2f "
        "ms, dV %.4f m/s (open loop %.4f)\n",
        s.name.c_str(), static_cast<unsigned long long>(seed), r.docked ? "docked" : "ended",
        1e3 * r.finalPositionError, r.finalAttitudeError * 180.0 / std::numbers::pi,
        1e3 * r.contactSpeed, r.collisions, r.cycles, 100.0 * r.feasibleFraction,
        1e3 * percentile(r.replanSeconds, 0.5), 1e3 * percentile(r.replanSeconds, 0.99), r.deltaV,
        r.openLoopDeltaV);
    std::printf("wrote %s/{telemetry.csv,summary.json}: %s\n", outDir.c_str(),
                v.ok ? "acceptance met" : ("ACCEPTANCE MISSED: " + v.why).c_str());
    return v.ok ? kOk : kCheckFailed;
  }
  std::string csv =
      "seed,docked,position_error_m,attitude_error_deg,contact_speed_mps,collisions,cycles,"
      "feasible_fraction,replan_ms_p50,replan_ms_p99,replan_ms_max,delta_v_mps,"
      "open_loop_delta_v_mps,dv_ratio,ok\n";
  int passed = 0;
  std::vector<double> pos, att, speed, ratio, feasible, all;
  for (std::uint64_t k = seed; k < seed + seeds; ++k) {
    const testbed::ClosedLoopResult r = runOne(k, out / ("seed-" + std::to_string(k)));
    const Verdict v = judge(s, r);
    passed += v.ok ? 1 : 0;
    char row[512];
    std::snprintf(row, sizeof row,
                  "%llu,%d,%.6g,%.6g,%.6g,%d,%d,%.6g,%.4g,%.4g,%.4g,%.6g,%.6g,%.4f,%d\n",
                  static_cast<unsigned long long>(k), r.docked ? 1 : 0, r.finalPositionError,
                  r.finalAttitudeError * 180.0 / std::numbers::pi, r.contactSpeed, r.collisions,
                  r.cycles, r.feasibleFraction, 1e3 * percentile(r.replanSeconds, 0.5),
                  1e3 * percentile(r.replanSeconds, 0.99), 1e3 * percentile(r.replanSeconds, 1.0),
                  r.deltaV, r.openLoopDeltaV, r.deltaV / r.openLoopDeltaV, v.ok ? 1 : 0);
    csv += row;
    std::printf("seed %llu: %s%s", static_cast<unsigned long long>(k),
                v.ok ? "ok" : "MISSED: ", v.ok ? "\n" : (v.why + "\n").c_str());
    std::fflush(stdout);
    pos.push_back(r.finalPositionError);
    att.push_back(r.finalAttitudeError * 180.0 / std::numbers::pi);
    speed.push_back(r.contactSpeed);
    ratio.push_back(r.deltaV / r.openLoopDeltaV);
    feasible.push_back(r.feasibleFraction);
    all.insert(all.end(), r.replanSeconds.begin(), r.replanSeconds.end());
  }
  createDirectory(out);
  scene::writeFileAtomically((out / "study.csv").string(), csv);
  std::printf(
      "%s: %d of %llu seeds met the acceptance figures; worst position error %.2f mm, attitude "
      "%.3f deg, contact speed %.2f mm/s, dV ratio %.3f (median %.3f), lowest feasible "
      "fraction %.1f%%; re-plan (wall, lock step) p50 %.2f ms p99 %.2f ms max %.2f ms over %zu "
      "cycles\nwrote %s/study.csv\n",
      s.name.c_str(), passed, static_cast<unsigned long long>(seeds), 1e3 * percentile(pos, 1.0),
      percentile(att, 1.0), 1e3 * percentile(speed, 1.0), percentile(ratio, 1.0),
      percentile(ratio, 0.5), 100.0 * percentile(feasible, 0.0), 1e3 * percentile(all, 0.5),
      1e3 * percentile(all, 0.99), 1e3 * percentile(all, 1.0), all.size(), outDir.c_str());
  return passed == static_cast<int>(seeds) ? kOk : kCheckFailed;
}

}  // namespace cubeplan::app
