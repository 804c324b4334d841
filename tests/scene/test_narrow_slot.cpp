// The narrow passage of issue 11: the built-in `narrow-slot-t10` (a 0.35 m slot the
// 0.3 m vehicle passes only turned, clearance 0.02 m) plans when the optimizer is seeded
// by RRT* (PlanningProblem::seeding), on at least 9 of 10 seeds, and the seeding keeps the
// results a function of the seed alone.
#include <gtest/gtest.h>

#include <string>

#include "planner/errors.hpp"
#include "planner/planning.hpp"
#include "planner/verification.hpp"
#include "scene/problem.hpp"
#include "scene/scenario.hpp"

namespace cp = cubeplan::planner;
namespace cs = cubeplan::scene;

namespace {

cs::Scenario slot() {
  return cs::loadBuiltinScenario("narrow-slot-t10").scenario;
}

// Reduced setting for ctest: N = 300 samples, 8 iterations (the scenario's own setting is
// N = 1000, 20 iterations; docs/engine.md has its 10-seed result). The seeding (RRT*,
// 1000 iterations) is the scenario's own, so the slot is exercised as a user meets it.
cs::Scenario reduced(std::uint64_t seed) {
  cs::Scenario s = slot();
  s.planner.samples = 300;
  s.planner.iterations = 8;
  s.planner.seed = seed;
  s.planner.threads = 2;
  return s;
}

// Status planned, every constraint on the whole plan, and the controls executed open loop
// with the equations of motion reach the goal.
::testing::AssertionResult plansThroughTheSlot(const cs::Scenario& s) {
  const cs::ScenarioProblem sp = cs::makePlanningProblem(s);
  const cp::Plan plan = cp::plan(sp.problem);
  if (plan.status != cp::PlanStatus::Planned) {
    return ::testing::AssertionFailure() << "status " << cp::toString(plan.status);
  }
  if (plan.seedPaths != 1) {
    return ::testing::AssertionFailure() << "RRT* found no path";
  }
  const cp::Metrics& m = plan.metrics;
  if (plan.violation != 0.0 || m.allocationFailures + m.thrustViolations + m.torqueViolations +
                                       m.rateViolations + m.singularSamples !=
                                   0) {
    return ::testing::AssertionFailure()
           << "a bound is broken (violation " << plan.violation << ")";
  }
  if (!(m.peakSpeed <= s.constraints.maxSpeed)) {
    return ::testing::AssertionFailure() << "speed " << m.peakSpeed;
  }
  if (!(plan.minClearance >= s.constraints.clearance)) {
    return ::testing::AssertionFailure() << "clearance " << plan.minClearance;
  }
  const cp::OpenLoopCheck check = cp::checkOpenLoop(*plan.generator, plan.motion, 0.05);
  if (!(check.maxPositionError < 1e-6) ||
      !((check.final.x - s.goal.position).norm() < s.goal.positionTolerance) ||
      !((check.final.v - s.goal.velocity).norm() < s.goal.velocityTolerance)) {
    return ::testing::AssertionFailure()
           << "open loop: tracking " << check.maxPositionError << " m, final error "
           << (check.final.x - s.goal.position).norm() << " m";
  }
  return ::testing::AssertionSuccess() << "cost " << plan.cost;
}

}  // namespace

TEST(NarrowSlot, SeededByRrtStarItPlansOnAtLeastNineOfTenSeeds) {
  int planned = 0;
  std::string report;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const ::testing::AssertionResult r = plansThroughTheSlot(reduced(seed));
    planned += r ? 1 : 0;
    report +=
        "seed " + std::to_string(seed) + ": " + (r ? "planned, " : "failed, ") + r.message() + "\n";
  }
  EXPECT_GE(planned, 9) << report;
}

TEST(NarrowSlot, SeedingIsAFunctionOfTheSeedAloneWhateverTheThreadCount) {
  cs::Scenario s = reduced(4);
  s.planner.iterations = 3;
  s.planner.threads = 1;
  const cp::Plan one = cp::plan(cs::makePlanningProblem(s).problem);
  s.planner.threads = 2;
  const cp::Plan two = cp::plan(cs::makePlanningProblem(s).problem);
  const cp::Plan again = cp::plan(cs::makePlanningProblem(s).problem);  // OMPL's state moved on
  ASSERT_EQ(one.seedPaths, 1);
  EXPECT_EQ(one.cost, two.cost);
  EXPECT_EQ(two.cost, again.cost);
  EXPECT_TRUE(one.waypoints == two.waypoints);
  EXPECT_TRUE(two.waypoints == again.waypoints);
}

TEST(NarrowSlot, SeedingSettingsRoundTripAndBadValuesNameTheField) {
  const cs::Scenario s = slot();
  EXPECT_EQ(s.planner.seeding, cp::SeedingMethod::RrtStar);
  const cs::Scenario back = cs::parseScenario(cs::toJson(s), "slot.json", ".").scenario;
  EXPECT_EQ(back.planner.seeding, cp::SeedingMethod::RrtStar);
  EXPECT_EQ(back.planner.seedingIterations, s.planner.seedingIterations);
  EXPECT_EQ(back.planner.seedingPaths, s.planner.seedingPaths);

  std::string text = cs::toJson(s);
  const auto at = text.find("\"rrt_star\"");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 10, "\"rrt\"");
  try {
    (void)cs::parseScenario(text, "slot.json", ".");
    FAIL() << "accepted an unknown seeding";
  } catch (const cs::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("slot.json: planner.seeding: expected \"none\" or "
                                         "\"rrt_star\", found \"rrt\""),
              std::string::npos)
        << e.what();
  }
}

TEST(NarrowSlot, SeedingIsRefusedWhereThePlannerHasNoSplineWaypoints) {
  cs::Scenario s = cs::loadBuiltinScenario("reconfiguration-vacco").scenario;
  s.planner.seeding = cp::SeedingMethod::RrtStar;
  cp::PlanningProblem p = cs::makePlanningProblem(s).problem;
  try {
    p.validate();
    FAIL() << "burn-coast planning accepted RRT* seeding";
  } catch (const cp::InvalidInput& e) {
    EXPECT_EQ(e.field(), "planner.seeding");
  }
}
