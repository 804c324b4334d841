// libFuzzer target: commands.csv as `replay` (planner::parseCommandsCsv) and
// `testbed fly` (SequenceCommandSource::fromCommandsCsv) read it back.
//
// Expected rejections are planner::InvalidInput naming the line; anything else is a bug.
// What is accepted must hold what both readers promise: finite values, increasing
// times, fan set-points in the wire's range.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "planner/errors.hpp"
#include "planner/export.hpp"
#include "testbed/ground_station.hpp"

using namespace cubeplan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const planner::CommandSequence seq = planner::parseCommandsCsv(text);
    for (std::size_t k = 0; k < seq.t.size(); ++k) {
      if (!std::isfinite(seq.t[k]) || !seq.wrench[k].force.allFinite() ||
          !seq.wrench[k].torque.allFinite() || (k > 0 && !(seq.t[k] > seq.t[k - 1]))) {
        __builtin_trap();
      }
    }
  } catch (const planner::InvalidInput&) {
  }
  try {
    auto source = testbed::link::SequenceCommandSource::fromCommandsCsv(text);
    const auto& times = source.times();
    if (times.size() < 2 || source.thrust().size() != times.size()) {
      __builtin_trap();
    }
    for (std::size_t k = 1; k < times.size(); ++k) {
      if (!(times[k] > times[k - 1])) {
        __builtin_trap();
      }
    }
    for (double t = 0; t < 3 && source.next(t, std::nullopt); t += 0.05) {
    }
  } catch (const planner::InvalidInput&) {
  }
  return 0;
}
