#pragma once

#include <string>
#include <vector>

namespace cubeplan::app {

/// `cubeplan-cli testbed run SCENARIO --sim [--seed S] [--seeds N] [--offset-pos M]
/// [--offset-deg D] --out DIR`: the air-table closed loop against the simulated puck
/// (testbed/receding_horizon.hpp). One seed: writes DIR/telemetry.csv and DIR/summary.json
/// atomically. --seeds N: seeds S … S + N − 1, each into DIR/seed-<k>/, plus DIR/study.csv
/// (one row per seed) and a printed summary of the acceptance figures. `args` is the whole
/// command line after the program name ("testbed", "run", …). Returns the exit code (0;
/// 2 bad command line; 4 when a run misses the acceptance figures: not docked within
/// 1 cm and 2°, a contact speed above the scenario's bound, a collision, or ΔV above 1.3×
/// the open-loop plan's); throws planner::InvalidInput / scene::ScenarioError for bad input.
int runTestbedRun(const std::vector<std::string>& args);

}  // namespace cubeplan::app
