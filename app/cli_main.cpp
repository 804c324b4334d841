// cubeplan-cli: the headless face of the engine.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <mutex>
#include <numbers>
#include <string>
#include <vector>

#include "app/calibrate_command.hpp"
#include "app/error_report.hpp"
#include "app/fly_command.hpp"
#include "app/plan_command.hpp"
#include "app/testbed_run_command.hpp"
#include "app/vpe_command.hpp"
#include "planner/errors.hpp"
#include "planner/inversion.hpp"
#include "planner/metrics.hpp"
#include "planner/so3.hpp"
#include "planner/verification.hpp"
#include "scene/atomic_file.hpp"
#include "scene/mesh.hpp"
#include "scene/mesh_repository.hpp"
#include "scene/scenario.hpp"

namespace cp = cubeplan::planner;

namespace {

using namespace cubeplan::app;  // exit codes, in this translation unit only

const char* kUsage = R"(usage: cubeplan-cli <command> [options]

Commands:
  plan SCENARIO --out DIR [--seed S] [--threads N] [--samples N] [--iterations N]
            [--seeding none|rrt_star] [--rate HZ] [--epoch UTC] [--min-on-time S]
            [--no-plots]
            Plan the scenario (a JSON file, or the name of a built-in scenario; see
            `list`) with the cross-entropy optimizer, printing one line per
            iteration. Writes atomically DIR/plan.json and, at HZ rows per second
            (default 10), DIR/trajectory.csv, DIR/commands.csv and the CCSDS files
            DIR/trajectory.oem (OEM 2.0) and DIR/attitude.aem (AEM 1.0), and the
            plots DIR/path.png (two projections, obstacles outlined), thrust.png,
            torque.png (when the vehicle has ACS or the plan has torque),
            velocity.png, angular_velocity.png and convergence.png; no display is
            needed. --no-plots skips the plots. --epoch gives the UTC time of t = 0
            in the CCSDS files (YYYY-MM-DDThh:mm:ss[.f], default
            2000-01-01T00:00:00). --min-on-time S adds one column per thruster to
            commands.csv, <name>_on_time: PWM on-times (s from the row's start,
            valve fully open) for valves whose shortest opening is S; they carry
            each thruster's impulse to within one minimum impulse bit.
            --seeding overrides the scenario's planner.seeding (rrt_star: seed the
            optimizer with RRT* paths through the obstacles, for narrow passages).
            Ctrl-C stops the optimizer and keeps the best plan found so far.
  validate SCENARIO
            Load and check a scenario (and its meshes) without planning.
  list      List the built-in scenarios.
  bench [--repetitions R] [--threads N] [--seeding none|rrt_star]
            Time the default scenario at the paper's settings (N = 1000, 11
            iterations) and the real-time settings (N = 250, 10 iterations), R runs
            each (default 3), and print medians of wall time, CPU time (all
            threads), time per sample, iterations, cost, dV and dH beside the
            paper's figures. --seeding overrides the scenario's planner.seeding.
  bench --study [--out DIR] [--placements P] [--iterations I] [--repetitions R]
            [--samples-list N1,N2,...] [--threads N] [--full] [--no-plots]
            The paper's Fig. 6: cost against iterations and runtime of the
            optimizer alone (no local descent) for reconfiguration-acsz,
            averaged over P random obstacle placements
            (seeds 1..P; every obstacle but the servicer moved and turned at
            random near the start-goal line, clear of the start and the goal),
            each N planned for I iterations with planner seeds 1..R. Defaults:
            DIR out/study, P 6, I 100, R 1, N 250,1000 (about 20 seconds on 2
            idle cores); --full uses P 10 as the paper does (about 30 seconds).
            Writes DIR/study.csv and DIR/study.png and prints the mean cost at
            iteration 10 relative to the final cost for each N.
  replay DIR
            Execute DIR/commands.csv open loop (each row held until the next) from
            the first row of DIR/trajectory.csv with the scenario's equations of
            motion, and report how far from the goal it ends (exit 4 if outside
            the goal tolerances).
  testbed fly DIR --connect HOST:PORT [--key FILE] [--out OUT] [--lockstep]
            [--vehicle ID]
            Fly DIR/commands.csv's fan columns through the vehicle link against a
            vehicle or cubeplan-testbed-sim: connect (3 s timeout), ARM, stream the
            commands at their rate with a 10 Hz heartbeat, DISARM at the end. Writes
            OUT (default DIR/flight)/link.log (every frame, replayable),
            telemetry.csv, tracking.csv (t, plan x/y/theta, flown x/y/theta,
            position and attitude error against DIR/trajectory.csv at the same
            stream time) and summary.json (final error against plan.json's goal,
            max and RMS tracking error, watchdog trips, CRC errors, rejected
            frames, round trip). --key: the
            pre-shared HMAC key; --lockstep: the simulator runs with --lockstep.
            Exit 4 when the link is lost, a command is rejected, the watchdog trips
            or the vehicle ends outside the goal tolerances.
  check DIR
            Read DIR/trajectory.oem and DIR/attitude.aem back and compare every
            row with DIR/trajectory.csv (exit 4 if they disagree).
  testbed run SCENARIO --sim [--seed S] [--seeds N] [--offset-pos M]
            [--offset-deg D] --out DIR
            Fly an air-table scenario in closed loop against the simulated puck
            (lock-step clock): re-plan every 50 ms from the estimated state, fan
            commands at 20 Hz. The start is offset by a seeded uniform draw within
            ±M m in x and y and ±D degrees in theta. Writes DIR/telemetry.csv
            (t,x,y,theta,vx,vy,omega and each fan's applied thrust: the simulator's
            true state) and DIR/summary.json; --seeds N runs seeds S..S+N-1 into
            DIR/seed-K/ and writes DIR/study.csv. Exit 4 when a run misses the
            acceptance figures (docked within 1 cm and 2 deg, contact speed within
            the scenario's bound, no collision, dV at most 1.3x the open loop's).
  vpe --camera CAMERA.yml --leds LEDS.json --out POSES.csv IMAGE...
            LED-marker pose estimation: find each vehicle of the LED pattern file
            in each image (in order, tracked from one to the next) with the
            calibrated camera (OpenCV or ROS YAML, as `calibrate` writes) and
            write one row per image and vehicle, atomically:
            image,vehicle,found,x,y,z,qw,qx,qy,qz,inliers,rms_px (the body pose in
            the camera frame, x right, y down, z forward: p_cam = R p_body + t,
            (x, y, z) = t in m, q = R). A frame without a pose gets found 0 and the
            reason is printed.
  vpe --bench [--frames N] [--seed S]
            The LED pose estimation's acceptance trials on N rendered frames per
            case (default 1000): accuracy at 1 m and 2 m, centroid error, tracking
            and cold-start times, 2 spurious blobs + 1 occluded LED (exit 4 if a
            figure misses its limit).
  verify    Generate the built-in example trajectory for each thruster system,
            compute its controls by inversion, execute them open loop with the
            equations of motion and report the metrics and the tracking error.
            Options:
              --system NAME   acs+z, acs-x, t10 or all (default all)
              --horizon T     horizon in seconds (default 300)
              --waypoints M   number of waypoints, 0..8 (default 4)
              --step H        RK4 step of the open-loop check, s (default 0.02)

Options:
  --help      show this help
  --version   show the version

Exit codes: 0 success; 2 bad command line; 3 invalid input (scenario, mesh,
option value, start or goal inside an obstacle, malformed file); 4 verify, replay or
check: a plan failed its open-loop check, violates a bound or misses the goal, or the
exports disagree; 5 no feasible plan; 6 cancelled (the best plan so far is written
when one exists).
)";

// kUsage with the testbed commands' entries added before `verify`.
std::string usageText() {
  std::string u = kUsage;
  u.insert(u.find("  verify    Generate"), kCalibrateUsage);
  return u;
}

struct VerifyOptions {
  std::string system = "all";
  double horizon = 300.0;
  int waypoints = 4;
  double step = 0.02;
};

double parseNumber(const char* text, const char* option) {
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0') {
    throw cp::InvalidInput(option, std::string("expected a number, got '") + text + "'");
  }
  return v;
}

// Walks the options of a subcommand: `value()` takes the argument after the current
// option, naming the option in the error when there is none.
struct OptionCursor {
  const std::vector<std::string>& args;
  std::size_t i = 1;
  bool done() const { return i >= args.size(); }
  const std::string& current() const { return args[i]; }
  const char* value() {
    if (i + 1 >= args.size()) {
      throw cp::InvalidInput(args[i], "needs a value");
    }
    return args[++i].c_str();
  }
  double number() {
    const std::string name = args[i];
    return parseNumber(value(), name.c_str());
  }
  double integer() {
    const std::string name = args[i];
    const double v = parseNumber(value(), name.c_str());
    if (v != std::floor(v) || v < 0 || v > 1e15) {
      throw cp::InvalidInput(name, "must be a non-negative integer");
    }
    return v;
  }
};

// The built-in example: a 1 m reconfiguration in the HCW frame, at rest at both ends,
// through waypoints that arc 0.2 m around the straight line (where the larger
// spacecraft sits in the planner's scenario) with a quarter turn about z on the way.
// The desired attitude keeps the thrust axis up (frame +z) while it turns a quarter turn
// about z: `base` maps the layout's thrust axis (body z for ACS+Z and T10, body x for
// ACS±X) onto frame z.
void exampleWaypoints(int m, const cp::BoundaryConditions& bc, const Eigen::Matrix3d& base,
                      Eigen::Matrix3Xd& positions, std::vector<Eigen::Matrix3d>& attitudes) {
  positions.resize(3, m);
  attitudes.resize(m);
  for (int i = 0; i < m; ++i) {
    const double f = (i + 1.0) / (m + 1.0);
    const double along = f * f * (3.0 - 2.0 * f);  // smooth start and stop
    positions.col(i) = (1.0 - along) * bc.start.x + along * bc.goalPosition +
                       Eigen::Vector3d(0.0, 0.0, 0.2 * std::sin(std::numbers::pi * f));
    attitudes[i] = cp::so3::exp(Eigen::Vector3d(0.0, 0.0, f * std::numbers::pi / 2)) * base;
  }
}

int verify(const VerifyOptions& o) {
  std::vector<cp::ThrusterLayout> layouts;
  if (o.system == "all" || o.system == "acs+z")
    layouts.push_back(cp::ThrusterLayout::acsPlusZ());
  if (o.system == "all" || o.system == "acs-x") {
    layouts.push_back(cp::ThrusterLayout::acsPlusMinusX());
  }
  if (o.system == "all" || o.system == "t10")
    layouts.push_back(cp::ThrusterLayout::t10());
  if (layouts.empty()) {
    throw cp::InvalidInput("--system",
                           "unknown system '" + o.system + "' (expected acs+z, acs-x, t10 or all)");
  }
  if (o.waypoints > 8) {
    throw cp::InvalidInput("--waypoints", "at most 8 for the built-in example");
  }
  cp::GeneratorOptions opt;
  opt.horizon = o.horizon;
  opt.waypoints = o.waypoints;

  std::printf("CubePlan %s — trajectory generation and open-loop check\n", CUBEPLAN_VERSION);
  std::printf(
      "example: 1 m reconfiguration at rest, HCW (w_c = %.8f rad/s), T = %g s, m = %d, "
      "controls every %g s, RK4 step %g s\n",
      cp::Environment{}.orbitRate, o.horizon, o.waypoints, opt.controlStep, o.step);
  std::printf(
      "(the paper's reconfiguration also avoids obstacles; its ACS+Z plan needs "
      "dV = 0.089 m/s, dH = 0.035 N m s)\n\n");
  std::printf("%-7s %-14s %4s %9s %10s %9s %9s %10s %9s %7s %10s %10s\n", "system", "inversion",
              "rank", "dV[m/s]", "dH[N m s]", "fuel[N s]", "thrust[N]", "torque[N m]", "rate[r/s]",
              "bounds", "pos.err[m]", "att.err[deg]");
  bool allOk = true;
  for (const cp::ThrusterLayout& layout : layouts) {
    const Eigen::Vector3d axis = layout.mode() == cp::ActuationMode::SingleAxis
                                     ? layout.thrustAxis()
                                     : Eigen::Vector3d::UnitZ();
    const Eigen::Matrix3d base =
        Eigen::Quaterniond::FromTwoVectors(axis, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    cp::BoundaryConditions bc;
    bc.start.R = base;
    bc.goalPosition = Eigen::Vector3d(1.0, 0.0, 0.0);
    bc.goalAttitude = cp::so3::exp(Eigen::Vector3d(0.0, 0.0, std::numbers::pi / 2)) * base;
    Eigen::Matrix3Xd positions;
    std::vector<Eigen::Matrix3d> attitudes;
    exampleWaypoints(o.waypoints, bc, base, positions, attitudes);
    const cp::TrajectoryGenerator gen(cp::Vehicle{}, cp::Environment::hcw(), layout, bc, opt);
    cp::Motion motion;
    cp::SampledTrajectory traj;
    const auto t0 = std::chrono::steady_clock::now();
    gen.generate(positions, attitudes, motion, traj);
    const double genSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const cp::Metrics m = cp::computeMetrics(gen, traj);
    const cp::OpenLoopCheck check = cp::checkOpenLoop(gen, motion, o.step);
    const double attDeg = check.maxAttitudeError * 180.0 / std::numbers::pi;
    const bool ok = check.maxPositionError < 1e-3 && attDeg < 0.1 && m.withinBounds();
    allOk = allOk && ok;
    std::printf("%-7s %-14s %4d %9.5f %10.6f %9.5f %9.5f %10.2e %9.5f %7s %10.2e %10.2e\n",
                layout.name().c_str(), gen.flat() ? "flatness" : "full inversion", layout.rank(),
                m.deltaV, m.angularMomentumChange, m.fuel, m.peakThrust, m.peakTorque, m.peakRate,
                m.withinBounds() ? "ok" : "VIOLATED", check.maxPositionError, attDeg);
    std::printf(
        "        generated %d control samples in %.3f ms; final state %.2e m from the "
        "goal, %.2e m/s\n",
        gen.sampleCount(), genSeconds * 1e3, (check.final.x - bc.goalPosition).norm(),
        check.final.v.norm());
  }
  std::printf("\n%s\n", allOk ? "all plans executed open loop follow the plan (< 1 mm, < 0.1 deg)"
                              : "CHECK FAILED: see the rows above");
  return allOk ? kExitOk : kExitCheckFailed;
}

bool isStudyOption(const std::string& a) {
  return a == "--out" || a == "--placements" || a == "--iterations" || a == "--samples-list" ||
         a == "--full" || a == "--no-plots";
}

// `bench --study ...`
int runStudyCommand(const std::vector<std::string>& args) {
  StudyOptions o;
  std::optional<int> placements;
  bool full = false;
  for (OptionCursor c{args}; !c.done(); ++c.i) {
    const std::string& a = c.current();
    if (a == "--study") {
      continue;
    } else if (a == "--out") {
      o.outDir = c.value();
    } else if (a == "--placements") {
      placements = static_cast<int>(c.integer());
    } else if (a == "--iterations") {
      o.iterations = static_cast<int>(c.integer());
    } else if (a == "--repetitions") {
      o.repetitions = static_cast<int>(c.integer());
    } else if (a == "--threads") {
      o.threads = static_cast<int>(c.integer());
    } else if (a == "--full") {
      full = true;
    } else if (a == "--no-plots") {
      o.plots = false;
    } else if (a == "--samples-list") {
      o.samples.clear();
      const std::string list = c.value();
      std::size_t begin = 0;
      while (begin <= list.size()) {
        const std::size_t comma = std::min(list.find(',', begin), list.size());
        const std::string item = list.substr(begin, comma - begin);
        const double n = parseNumber(item.c_str(), "--samples-list");
        if (n != std::floor(n) || n < 2 || n > 1e7) {
          throw cp::InvalidInput("--samples-list",
                                 "expected whole numbers of at least 2, got '" + item + "'");
        }
        o.samples.push_back(static_cast<int>(n));
        begin = comma + 1;
      }
    } else {
      std::fprintf(stderr, "cubeplan-cli bench --study: unknown option '%s'\n", a.c_str());
      return kExitUsage;
    }
  }
  if (full) {
    o.placements = 10;
  }
  if (placements) {
    o.placements = *placements;
  }
  return runStudy(o);
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
    std::fputs(usageText().c_str(), stderr);
    return kExitUsage;
  }
  if (args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::fputs(usageText().c_str(), stdout);
    return kExitOk;
  }
  if (args[0] == "--version") {
    std::printf("cubeplan-cli %s\n", CUBEPLAN_VERSION);
    return kExitOk;
  }
  // Mesh files are imported by cubeplan-mesh-import, next to this program, in a process of
  // its own: a file that crashes or hangs assimp is an error naming the file (exit 3), as
  // in the desktop application, and does not end this process.
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::string worker = (self.parent_path() / "cubeplan-mesh-import").string();
  if (ec ||
      !cubeplan::scene::useMeshImportWorker(cubeplan::scene::MeshRepository::global(), worker)) {
    // Without the worker: in this process, said once, when the first mesh is read.
    cubeplan::scene::MeshRepository::global().setImporter(
        [worker](const std::string& path, double scale) {
          static std::once_flag said;
          std::call_once(said, [&] {
            std::fprintf(stderr,
                         "cubeplan-cli: %s is missing; meshes are imported in this process (a "
                         "mesh file that crashes the importer then ends this program)\n",
                         worker.c_str());
          });
          return cubeplan::scene::importMesh(path, scale);
        });
  }
  try {
    if (args[0] == "verify") {
      VerifyOptions o;
      for (OptionCursor c{args}; !c.done(); ++c.i) {
        const std::string& a = c.current();
        if (a == "--system") {
          o.system = c.value();
        } else if (a == "--horizon") {
          o.horizon = c.number();
        } else if (a == "--waypoints") {
          o.waypoints = static_cast<int>(c.integer());
        } else if (a == "--step") {
          o.step = c.number();
        } else {
          std::fprintf(stderr, "cubeplan-cli verify: unknown option '%s'\n", a.c_str());
          return kExitUsage;
        }
      }
      return verify(o);
    }
    if (args[0] == "replay") {
      if (args.size() != 2) {
        std::fputs("usage: cubeplan-cli replay DIR\n", stderr);
        return kExitUsage;
      }
      return runReplay(args[1]);
    }
    if (args[0] == "testbed" && args.size() >= 2 && args[1] == "fly") {
      FlyOptions o;
      for (OptionCursor c{args, 2}; !c.done(); ++c.i) {
        const std::string& a = c.current();
        if (a == "--connect") {
          o.connect = c.value();
        } else if (a == "--key") {
          o.keyFile = c.value();
        } else if (a == "--out") {
          o.outDir = c.value();
        } else if (a == "--lockstep") {
          o.lockstep = true;
        } else if (a == "--vehicle") {
          o.vehicle = static_cast<int>(c.integer());
        } else if (!a.empty() && a[0] == '-') {
          std::fprintf(stderr, "cubeplan-cli testbed fly: unknown option '%s'\n", a.c_str());
          return kExitUsage;
        } else if (o.dir.empty()) {
          o.dir = a;
        } else {
          std::fprintf(stderr, "cubeplan-cli testbed fly: more than one folder given\n");
          return kExitUsage;
        }
      }
      if (o.dir.empty() || o.connect.empty()) {
        std::fputs(
            "usage: cubeplan-cli testbed fly DIR --connect HOST:PORT [--key FILE] [--out OUT] "
            "[--lockstep]\n",
            stderr);
        return kExitUsage;
      }
      if (o.vehicle < 0 || o.vehicle > 254) {
        throw cp::InvalidInput("--vehicle", "must be 0..254");
      }
      return runTestbedFly(o);
    }
    if (args[0] == "check") {
      if (args.size() != 2) {
        std::fputs("usage: cubeplan-cli check DIR\n", stderr);
        return kExitUsage;
      }
      return runCheck(args[1]);
    }
    if (args[0] == "bench") {
      const bool study = std::find(args.begin(), args.end(), "--study") != args.end();
      if (study) {
        return runStudyCommand(args);
      }
      int repetitions = 3;
      std::optional<int> threads;
      std::optional<cp::SeedingMethod> seeding;
      for (OptionCursor c{args}; !c.done(); ++c.i) {
        if (c.current() == "--repetitions") {
          repetitions = static_cast<int>(c.integer());
        } else if (c.current() == "--threads") {
          threads = static_cast<int>(c.integer());
        } else if (c.current() == "--seeding") {
          seeding = parseSeeding(c.value(), "--seeding");
        } else {
          std::fprintf(stderr, "cubeplan-cli bench: unknown option '%s'%s\n", c.current().c_str(),
                       isStudyOption(c.current()) ? " (it needs --study)" : "");
          return kExitUsage;
        }
      }
      return runBench(repetitions, threads, seeding);
    }
    if (args[0] == "vpe") {
      return runVpeCommand(args);
    }
    if (args[0] == "list") {
      return runList();
    }
    if (args[0] == "testbed" && args.size() > 1 && args[1] == "run") {
      return runTestbedRun(args);
    }
    if (args[0] == "validate") {
      if (args.size() != 2) {
        std::fputs("usage: cubeplan-cli validate SCENARIO\n", stderr);
        return kExitUsage;
      }
      return runValidate(args[1]);
    }
    if (args[0] == "calibrate") {
      return runCalibrate(args);
    }
    if (args[0] == "plan") {
      PlanOptions o;
      for (OptionCursor c{args}; !c.done(); ++c.i) {
        const std::string& a = c.current();
        if (a == "--out") {
          o.outDir = c.value();
        } else if (a == "--seed") {
          o.seed = static_cast<std::uint64_t>(c.integer());
        } else if (a == "--threads") {
          o.threads = static_cast<int>(c.integer());
        } else if (a == "--samples") {
          o.samples = static_cast<int>(c.integer());
        } else if (a == "--iterations") {
          o.iterations = static_cast<int>(c.integer());
        } else if (a == "--seeding") {
          o.seeding = parseSeeding(c.value(), "--seeding");
        } else if (a == "--rate") {
          o.rate = c.number();
        } else if (a == "--no-plots") {
          o.plots = false;
        } else if (a == "--epoch") {
          o.epoch = c.value();
        } else if (a == "--min-on-time") {
          o.minOnTime = c.number();
        } else if (!a.empty() && a[0] == '-') {
          std::fprintf(stderr, "cubeplan-cli plan: unknown option '%s'\n", a.c_str());
          return kExitUsage;
        } else if (o.scenario.empty()) {
          o.scenario = a;
        } else {
          std::fprintf(stderr, "cubeplan-cli plan: more than one scenario given\n");
          return kExitUsage;
        }
      }
      if (o.scenario.empty() || o.outDir.empty()) {
        std::fputs("usage: cubeplan-cli plan SCENARIO --out DIR [options] (see --help)\n", stderr);
        return kExitUsage;
      }
      return runPlan(o);
    }
    std::fprintf(stderr, "cubeplan-cli: unknown command '%s' (see --help)\n", args[0].c_str());
    return kExitUsage;
  } catch (const cubeplan::Error& e) {
    return cubeplan::app::reportError("cubeplan-cli", e);
  }
}
