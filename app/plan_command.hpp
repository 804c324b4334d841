#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "planner/ccsds.hpp"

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
  std::optional<double> minOnTime;  ///< s: add PWM on-time columns to commands.csv
  double rate = 10.0;               ///< Hz of trajectory.csv, commands.csv and the CCSDS files
  std::string epoch = planner::kDefaultCcsdsEpoch;  ///< UTC of t = 0 in the CCSDS files
};

int runPlan(const PlanOptions& options);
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
/// 1..repetitions, and prints medians beside the paper's figures.
int runBench(int repetitions, std::optional<int> threads);

}  // namespace cubeplan::app
