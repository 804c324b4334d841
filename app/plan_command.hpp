#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "planner/ccsds.hpp"
#include "planner/planning.hpp"
#include "scene/scenario.hpp"

namespace cubeplan::app {

// Exit codes of cubeplan-cli (documented in --help and the README).
inline constexpr int kExitOk = 0;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitInvalidInput = 3;
inline constexpr int kExitCheckFailed = 4;
inline constexpr int kExitNoFeasiblePlan = 5;
inline constexpr int kExitCancelled = 6;

struct PlanOptions {
  std::string scenario;  ///< a file, or the name of a built-in scenario
  std::string outDir;
  std::optional<std::uint64_t> seed;
  std::optional<int> threads;
  std::optional<int> samples;
  std::optional<int> iterations;
  std::optional<planner::SeedingMethod> seeding;  ///< --seeding: overrides planner.seeding
  std::optional<double> minOnTime;                ///< s: add PWM on-time columns to commands.csv
  double rate = 10.0;  ///< Hz of trajectory.csv, commands.csv and the CCSDS files
  std::string epoch = planner::kDefaultCcsdsEpoch;  ///< UTC of t = 0 in the CCSDS files
  bool plots = true;  ///< also write the PNG plots (path, thrust, torque, velocity, ...)
};

int runPlan(const PlanOptions& options);

/// A file of a plan directory, computed in memory.
struct OutputFile {
  std::string name;
  std::string contents;
};
/// Every file `cubeplan-cli plan` writes for `plan` of scenario `s`: plan.json,
/// trajectory.csv, commands.csv (with PWM columns when options.minOnTime is set),
/// trajectory.oem, attitude.aem and, when options.plots, the PNG plots (these need a
/// QApplication: one is made for the call when none exists). options.outDir is where
/// plan.json's relative mesh paths point from. Throws planner::InvalidInput for bad
/// options or a plan without motion.
std::vector<OutputFile> planFiles(const scene::Scenario& s, const planner::Plan& plan,
                                  const planner::ThrusterLayout& layout,
                                  const PlanOptions& options);
/// Writes `files` atomically into `outDir` (created when missing; scene::FileWriteError
/// naming it otherwise); with `plots`, removes plot files of an earlier plan that this one
/// does not have. Returns the names written, comma-separated.
std::string writePlanFiles(const std::string& outDir, const std::vector<OutputFile>& files,
                           bool plots);
int runValidate(const std::string& scenario);
int runList();
/// Re-executes DIR/commands.csv (zero-order hold) from the first row of
/// DIR/trajectory.csv with the equations of motion of DIR/plan.json's scenario and
/// reports the final distance to the goal; exit 0 within the goal tolerances, else 4.
int runReplay(const std::string& dir);
/// Reads DIR/trajectory.oem and DIR/attitude.aem back with the CCSDS readers and compares
/// every row with DIR/trajectory.csv (times, positions, velocities, attitudes, rates, in
/// the frame DIR/plan.json's environment calls for); exit 0 when they agree, else 4.
int runCheck(const std::string& dir);
/// Times the default scenario at the paper's settings (N = 1000, 11 iterations) and at
/// the real-time settings (N = 250, 10 iterations), `repetitions` runs each with seeds
/// 1..repetitions, and prints medians beside the paper's figures. `seeding` overrides the
/// scenario's planner.seeding (e.g. to time what RRT* seeding costs).
int runBench(int repetitions, std::optional<int> threads,
             std::optional<planner::SeedingMethod> seeding = {});
/// "none" or "rrt_star" (planner::SeedingMethod); InvalidInput naming `option` otherwise.
planner::SeedingMethod parseSeeding(const std::string& value, const std::string& option);

/// The cost-against-effort study of the paper's Fig. 6 (`bench --study`).
struct StudyOptions {
  std::string outDir = "out/study";
  int placements = 6;                   ///< random obstacle placements (the paper: 10: `--full`)
  int iterations = 100;                 ///< iterations per run, all run (no KL stop)
  int repetitions = 1;                  ///< runs per placement and N, planner seeds 1..R
  std::vector<int> samples{250, 1000};  ///< the sample counts N compared
  std::optional<int> threads;
  bool plots = true;  ///< also write study.png
};

/// Plans reconfiguration-acsz on `placements` random obstacle placements for every N and
/// planner seed, `iterations` iterations each, and writes DIR/study.csv (one row per run
/// and iteration) and DIR/study.png (mean cost against the iteration and against the
/// wall time), then prints the mean cost at iteration 10 relative to the final cost for
/// each N.
///
/// Placement p = 1..placements: the scenario's largest obstacle (by volume) stays; each
/// other obstacle gets a position drawn uniformly from the box around the start–goal
/// segment (its bounding box grown by 0.1 m along the segment's main axis and 0.8 m along
/// the other two) and a uniformly random orientation, from a std::mt19937_64 seeded with
/// p (bits mapped to [0, 1) by hand, so every platform draws the same placements). A draw
/// is redrawn while the vehicle (at the start attitude) would be closer than 0.15 m to
/// that obstacle at the start or at the goal, which keeps both poses clear at any
/// attitude.
int runStudy(const StudyOptions& options);

}  // namespace cubeplan::app
