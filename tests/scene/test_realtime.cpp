// The real-time setting (N = 250, 10 iterations, as `cubeplan-cli bench` runs it) on the
// default scenario: a plan on every seed, and a median cost that the detour components
// of p_0 and the carried elite bring well below what the plain optimizer reached
// (docs/engine.md, Planning: median 0.413 over seeds 1–6 before, 0.269 with them; the
// converged N = 1000, 50 iterations is about 0.12).
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "planner/planning.hpp"
#include "scene/problem.hpp"
#include "scene/scenario.hpp"

namespace cp = cubeplan::planner;
namespace cs = cubeplan::scene;

TEST(RealTime, TheReconfigurationPlansOnEverySeedNearTheMeasuredMedian) {
  std::vector<double> costs;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    cs::Scenario s = cs::loadBuiltinScenario("reconfiguration-acsz").scenario;
    s.planner.samples = 250;
    s.planner.iterations = 10;
    s.planner.seed = seed;
    s.planner.threads = 2;
    const cp::Plan plan = cp::plan(cs::makePlanningProblem(s).problem);
    ASSERT_EQ(plan.status, cp::PlanStatus::Planned) << "seed " << seed;
    EXPECT_TRUE(plan.metrics.withinBounds()) << "seed " << seed;
    EXPECT_GE(plan.minClearance, s.constraints.clearance) << "seed " << seed;
    costs.push_back(plan.cost);
  }
  std::sort(costs.begin(), costs.end());
  const double median = 0.5 * (costs[2] + costs[3]);
  // Deterministic for the seeds (whatever the thread count): the bound only guards against
  // a change that loses the improvement, with room for a small drift.
  EXPECT_LT(median, 0.30);
}
