#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "planner/errors.hpp"
#include "scene/problem.hpp"
#include "scene/scenario.hpp"

namespace cs = cubeplan::scene;
using json = nlohmann::json;

namespace {

cs::Scenario parse(const json& horizon) {
  const json j = {{"cubeplan_scenario", 1},
                  {"vehicle", {{"thrusters", "t10"}}},
                  {"start", {{"position", {0.0, 0.0, 0.0}}}},
                  {"goal", {{"position", {1.0, 0.0, 0.0}}}},
                  {"horizon", horizon}};
  return cs::parseScenario(j.dump(), "test.json", ".").scenario;
}

}  // namespace

TEST(ScenarioProblem, AFreeHorizonBecomesTheRangeWithTheGuessAsInitialHorizon) {
  const cs::ScenarioProblem sp = cs::makePlanningProblem(
      parse({{"free", true}, {"min", 60}, {"max", 600}, {"duration", 120}}));
  ASSERT_TRUE(sp.problem.freeHorizon.has_value());
  EXPECT_EQ(sp.problem.freeHorizon->min, 60.0);
  EXPECT_EQ(sp.problem.freeHorizon->max, 600.0);
  EXPECT_EQ(sp.problem.generator.horizon, 120.0);
  EXPECT_NO_THROW(sp.problem.validate());
}

TEST(ScenarioProblem, AFixedHorizonIsNotFree) {
  const cs::ScenarioProblem sp = cs::makePlanningProblem(parse({{"duration", 250}}));
  EXPECT_FALSE(sp.problem.freeHorizon.has_value());
  EXPECT_EQ(sp.problem.generator.horizon, 250.0);
}

TEST(ScenarioProblem, AFreeHorizonWithoutMinimumStartsAtOneControlStep) {
  // min = 0 (the default): the planner's shortest horizon is one control step.
  const cs::ScenarioProblem sp = cs::makePlanningProblem(parse({{"free", true}, {"max", 200}}));
  ASSERT_TRUE(sp.problem.freeHorizon.has_value());
  EXPECT_EQ(sp.problem.freeHorizon->min, 0.0);
  EXPECT_EQ(sp.problem.generator.horizon, 200.0);
  EXPECT_NO_THROW(sp.problem.validate());
}

TEST(ScenarioProblem, ARangeWithoutAWholeControlStepIsAScenarioErrorNamingHorizonMax) {
  try {
    cs::makePlanningProblem(
        parse({{"free", true}, {"min", 100.1}, {"max", 100.4}, {"duration", 100.2}}));
    FAIL() << "accepted";
  } catch (const cs::ScenarioError& e) {
    EXPECT_EQ(e.file(), "test.json");
    EXPECT_EQ(e.field(), "horizon.max");
    EXPECT_NE(e.problem().find("control steps"), std::string::npos) << e.what();
  }
}
