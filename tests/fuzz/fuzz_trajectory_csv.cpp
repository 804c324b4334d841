// libFuzzer target: trajectory.csv as `replay` and `check` read it back
// (planner::parseTrajectoryCsv).
//
// Expected rejections are planner::InvalidInput naming the line; anything else is a bug.
// What is accepted holds finite states with rotation matrices and increasing times.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "planner/errors.hpp"
#include "planner/export.hpp"

using namespace cubeplan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const planner::TrajectoryRows rows = planner::parseTrajectoryCsv(text, "fuzz.csv");
    if (rows.t.empty() || rows.t.size() != rows.states.size()) {
      __builtin_trap();
    }
    for (std::size_t k = 0; k < rows.t.size(); ++k) {
      const planner::State& x = rows.states[k];
      const bool rotation = (x.R.transpose() * x.R - Eigen::Matrix3d::Identity()).norm() < 1e-9 &&
                            x.R.determinant() > 0;
      if (!x.x.allFinite() || !x.v.allFinite() || !x.w.allFinite() || !rotation ||
          (k > 0 && !(rows.t[k] > rows.t[k - 1]))) {
        __builtin_trap();
      }
    }
  } catch (const planner::InvalidInput&) {
  }
  return 0;
}
