#pragma once

#include <cstdint>
#include <optional>
#include <string>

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
  double rate = 10.0;  ///< Hz of trajectory.csv and commands.csv
};

int runPlan(const PlanOptions& options);
int runValidate(const std::string& scenario);
int runList();

}  // namespace cubeplan::app
