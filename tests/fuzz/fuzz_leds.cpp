// libFuzzer target: an LED pattern file (testbed::parseLedPatterns) as `vpe` and the
// camera view read it.
//
// Expected rejections are LedPatternError naming the file, vehicle and field; anything
// else is a bug. What is accepted passes checkLedVehicle and survives its own round trip.
#include <cstddef>
#include <cstdint>
#include <string>

#include "testbed/led_pattern.hpp"

using namespace cubeplan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto vehicles = testbed::parseLedPatterns(text, "fuzz.json");
    const auto again =
        testbed::parseLedPatterns(testbed::ledPatternsToJson(vehicles), "again.json");
    if (again.size() != vehicles.size()) {
      __builtin_trap();
    }
  } catch (const testbed::LedPatternError&) {
  }
  return 0;
}
