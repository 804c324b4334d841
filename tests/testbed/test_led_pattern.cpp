// LED pattern files: what is read, and every refusal names the file, field and vehicle.
#include <gtest/gtest.h>

#include <string>

#include "testbed/led_pattern.hpp"
#include "testbed/led_trials.hpp"

namespace tb = cubeplan::testbed;

namespace {

std::string refusal(const std::string& text) {
  try {
    tb::parseLedPatterns(text, "leds.json");
  } catch (const tb::LedPatternError& e) {
    return e.what();
  }
  return "(accepted)";
}

const char* kGood =
    R"({"cubeplan_leds": 1, "vehicles": [{"name": "chaser", "leds": [[-0.05, -0.05, -0.05],
      [0.05, -0.05, -0.03], [0.05, 0.05, -0.05], [-0.04, 0.04, -0.02], [-0.02, -0.05, 0.05]]}]})";

}  // namespace

TEST(LedPattern, ReadsAFile) {
  const auto v = tb::parseLedPatterns(kGood, "leds.json");
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].name, "chaser");
  ASSERT_EQ(v[0].leds.size(), 5u);
  EXPECT_DOUBLE_EQ(v[0].leds[3].y(), 0.04);
}

TEST(LedPattern, RoundTripOfTheTrialPatterns) {
  const auto patterns = tb::trialPatterns(3);
  const auto back = tb::parseLedPatterns(tb::ledPatternsToJson(patterns), "x");
  ASSERT_EQ(back.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(back[i].name, patterns[i].name);
    ASSERT_EQ(back[i].leds.size(), patterns[i].leds.size());
    for (std::size_t j = 0; j < back[i].leds.size(); ++j)
      EXPECT_EQ(back[i].leds[j], patterns[i].leds[j]);
  }
}

TEST(LedPattern, RefusesVersionAndFields) {
  EXPECT_EQ(refusal(R"({"vehicles": []})"),
            "leds.json: cubeplan_leds: required field is missing (the format version, 1)");
  EXPECT_EQ(refusal(R"({"cubeplan_leds": 2, "vehicles": []})"),
            "leds.json: cubeplan_leds: unsupported version 2 (this reader reads 1)");
  EXPECT_EQ(refusal(R"({"cubeplan_leds": 1, "vehicles": []})"),
            "leds.json: vehicles: expected a non-empty array of vehicles, found an empty array");
  EXPECT_EQ(refusal(R"({"cubeplan_leds": 1, "vehicle": []})"),
            "leds.json: vehicle: unknown field (expected cubeplan_leds, vehicles)");
  EXPECT_EQ(refusal(R"({"cubeplan_leds": 1, "vehicles": [{"leds": []}]})"),
            "leds.json: vehicles[0].name: required field is missing");
  EXPECT_EQ(refusal(R"({"cubeplan_leds": 1, "vehicles": [{"name": "a", "leds": [[0, 0, "x"]]}]})"),
            "leds.json: vehicles[0].leds[0][2]: expected a finite number, found string \"x\"");
  EXPECT_EQ(refusal(R"({"cubeplan_leds": 1, "vehicles": [{"name": "a", "leds": [[0, 0]]}]})"),
            "leds.json: vehicles[0].leds[0]: expected [x, y, z] (m), found [0,0]");
  EXPECT_EQ(refusal("{\"cubeplan_leds\": 1,\n \"vehicles\": [}"),
            "leds.json:2:15: invalid JSON: syntax error while parsing value - unexpected '}'; "
            "expected '[', '{', or a literal");
  EXPECT_EQ(refusal(""), "leds.json:1:1: invalid JSON: the file is empty");
  EXPECT_THROW(tb::loadLedPatterns("/nonexistent/leds.json"), tb::LedPatternError);
}

TEST(LedPattern, RefusesPatternsThatCannotGiveAPose) {
  EXPECT_EQ(refusal(R"({"cubeplan_leds": 1, "vehicles": [{"name": "tiny", "leds":
                       [[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0.1]]}]})"),
            "leds.json: vehicles[0].leds: vehicle 'tiny' has 3 LEDs; the pose needs at least 4 "
            "(non-coplanar)");
  const std::string flat = refusal(R"({"cubeplan_leds": 1, "vehicles": [{"name": "flat", "leds":
      [[0, 0, 0], [0.1, 0, 0], [0, 0.07, 0], [0.1, 0.1, 0.001], [0.03, 0.05, 0]]}]})");
  EXPECT_NE(flat.find("leds.json: vehicles[0].leds: vehicle 'flat': the LEDs are coplanar"),
            std::string::npos)
      << flat;
  // The corners of a cube: a quarter turn maps it onto itself.
  const std::string cube = refusal(R"({"cubeplan_leds": 1, "vehicles": [{"name": "cube", "leds":
      [[0,0,0],[0.1,0,0],[0,0.1,0],[0.1,0.1,0],[0,0,0.1],[0.1,0,0.1],[0,0.1,0.1],[0.1,0.1,0.1]]}]})");
  EXPECT_NE(cube.find("vehicle 'cube': the pattern is symmetric"), std::string::npos) << cube;
  // A tetrahedron with two equal edges opposite... a half turn about their common normal.
  const std::string sym = refusal(R"({"cubeplan_leds": 1, "vehicles": [{"name": "twofold",
      "leds": [[0.05, 0, 0], [-0.05, 0, 0], [0, 0.03, 0.04], [0, -0.03, 0.04]]}]})");
  EXPECT_NE(sym.find("vehicle 'twofold': the pattern is symmetric"), std::string::npos) << sym;
  const std::string close = refusal(R"({"cubeplan_leds": 1, "vehicles": [{"name": "close",
      "leds": [[0, 0, 0], [0.002, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]}]})");
  EXPECT_NE(close.find("vehicle 'close': LEDs 0 and 1 are less than 5 mm apart"), std::string::npos)
      << close;
}

TEST(LedPattern, RefusesTwoVehiclesWithTheSamePattern) {
  // The second is the first turned and moved: the camera could not tell them apart.
  const std::string twins = refusal(R"({"cubeplan_leds": 1, "vehicles": [
      {"name": "a", "leds": [[-0.05, -0.05, -0.05], [0.05, -0.05, -0.03], [0.05, 0.05, -0.05],
                             [-0.04, 0.04, -0.02], [-0.02, -0.05, 0.05]]},
      {"name": "b", "leds": [[0.05, -0.05, 1.95], [0.05, 0.05, 1.97], [-0.05, 0.05, 1.95],
                             [-0.04, -0.04, 1.98], [0.05, -0.02, 2.05]]}]})");
  EXPECT_NE(twins.find("leds.json: vehicles[1].leds: vehicle 'b' has the same pattern as "
                       "vehicle 'a'"),
            std::string::npos)
      << twins;
  EXPECT_EQ(refusal(R"({"cubeplan_leds": 1, "vehicles": [
      {"name": "a", "leds": [[0,0,0],[0.1,0,0],[0,0.07,0],[0.02,0.03,0.08]]},
      {"name": "a", "leds": [[0,0,0],[0.1,0,0],[0,0.07,0],[0.02,0.03,0.08]]}]})"),
            "leds.json: vehicles[1].name: vehicle 'a' is named twice");
}

// Found by fuzz_leds: a number beyond double's range made nlohmann::json throw
// out_of_range, which escaped parseLedPatterns (std::terminate in the fuzzer; not the
// file error the command line and the camera view report). It is an invalid-JSON refusal.
TEST(LedPattern, FuzzRegressionNumberOverflowIsRefused) {
  const std::string path = std::string(CUBEPLAN_TEST_DATA) + "/fuzz/leds-number-overflow.json";
  try {
    tb::loadLedPatterns(path);
    ADD_FAILURE() << "accepted";
  } catch (const tb::LedPatternError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": invalid JSON: number overflow parsing '5E50000'");
  }
  EXPECT_EQ(
      refusal(R"({"cubeplan_leds": 1, "vehicles": [{"name": "a", "leds": [[0, 0, 1e400]]}]})"),
      "leds.json: invalid JSON: number overflow parsing '1e400'");
}
