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

namespace {

// T10 (0.1 m cube by default) from the origin to (1, 0, 0) with one box obstacle.
cs::Scenario withBox(const json& box, double clearance = 0.0) {
  const json j = {{"cubeplan_scenario", 1},
                  {"vehicle", {{"thrusters", "t10"}, {"size", {0.1, 0.1, 0.1}}}},
                  {"obstacles", json::array({box})},
                  {"constraints", {{"clearance", clearance}}},
                  {"start", {{"position", {0.0, 0.0, 0.0}}}},
                  {"goal", {{"position", {1.0, 0.0, 0.0}}}}};
  return cs::parseScenario(j.dump(), "test.json", ".").scenario;
}

}  // namespace

TEST(StartGoalProblems, AGoalInsideABoxNamesTheFileTheObstacleAndTheDepth) {
  // Box [0.8, 1.2]³ around the goal: the vehicle (half-width 0.05) is 0.2 + 0.05 deep.
  const cs::Scenario s = withBox(
      {{"name", "block"}, {"shape", "box"}, {"size", {0.4, 0.4, 0.4}}, {"position", {1, 0, 0}}});
  const std::vector<cs::ScenarioError> problems =
      cs::startGoalProblems(s, cs::makePlanningProblem(s));
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].file(), "test.json");
  EXPECT_EQ(problems[0].field(), "goal.position");
  EXPECT_EQ(problems[0].problem(),
            "the vehicle at the goal intersects obstacle 'block' by 0.25 m: the goal is "
            "unreachable");
  EXPECT_THROW(cs::checkStartAndGoal(s, cs::makePlanningProblem(s)), cs::ScenarioError);
}

TEST(StartGoalProblems, AStartCloserThanTheClearanceIsNamedWithTheDistance) {
  // Box face at x = 0.1; the vehicle's face at 0.05: 0.05 m apart, clearance 0.08 m.
  const cs::Scenario s = withBox(
      {{"name", "wall"}, {"shape", "box"}, {"size", {0.2, 2, 2}}, {"position", {0.2, 0, 0.0}}},
      0.08);
  const std::vector<cs::ScenarioError> problems =
      cs::startGoalProblems(s, cs::makePlanningProblem(s));
  ASSERT_GE(problems.size(), 1u);
  EXPECT_EQ(problems[0].field(), "start.position");
  EXPECT_EQ(problems[0].problem(),
            "the vehicle at the start is 0.05 m from obstacle 'wall', closer than "
            "constraints.clearance (0.08 m)");
}

TEST(StartGoalProblems, ClearPosesHaveNoProblems) {
  const cs::Scenario s = withBox(
      {{"name", "aside"}, {"shape", "sphere"}, {"radius", 0.1}, {"position", {0.5, 0.5, 0}}});
  EXPECT_TRUE(cs::startGoalProblems(s, cs::makePlanningProblem(s)).empty());
  EXPECT_NO_THROW(cs::checkStartAndGoal(s, cs::makePlanningProblem(s)));
}
