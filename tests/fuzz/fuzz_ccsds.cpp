// libFuzzer target: the CCSDS OEM and AEM files `check` reads back (planner::parseOem,
// planner::parseAem). Byte 0 picks the reader; the rest is the file.
//
// Expected rejections are planner::InvalidInput naming the file and line; anything else
// is a bug. What is accepted holds as many times as states, all finite.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "planner/ccsds.hpp"
#include "planner/errors.hpp"

using namespace cubeplan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) {
    return 0;
  }
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  try {
    if ((data[0] & 1) == 0) {
      const planner::OemEphemeris oem = planner::parseOem(text, "fuzz.oem");
      if (oem.position.size() != oem.t.size() || oem.velocity.size() != oem.t.size()) {
        __builtin_trap();
      }
      for (std::size_t k = 0; k < oem.t.size(); ++k) {
        if (!std::isfinite(oem.t[k]) || !oem.position[k].allFinite() ||
            !oem.velocity[k].allFinite()) {
          __builtin_trap();
        }
      }
    } else {
      const planner::AemEphemeris aem = planner::parseAem(text, "fuzz.aem");
      if (aem.attitude.size() != aem.t.size() || aem.rate.size() != aem.t.size()) {
        __builtin_trap();
      }
      for (std::size_t k = 0; k < aem.t.size(); ++k) {
        if (!std::isfinite(aem.t[k]) || !aem.attitude[k].allFinite() || !aem.rate[k].allFinite()) {
          __builtin_trap();
        }
      }
    }
  } catch (const planner::InvalidInput&) {
  }
  return 0;
}
