// The real-time setting (N = 250, 10 iterations, as `cubeplan-cli bench` runs it) on the
// default scenario: plans on every seed, with a median cost within 10 % of the converged
// one. The timed detour bends of p_0, the carried elite and the local descent bring it
// there (docs/engine.md, Planning: median 0.413 over seeds 1–6 with the plain optimizer,
// 0.180 with the former equally spaced bends, 0.096 with the timed ones, 0.085 with the
// descent; the converged N = 1000, 50 iterations is 0.079 with the descent, 0.080
// without). Measured over seeds 1–100: every run plans (one failed with the former
// bends), so the test allows none in twelve and asserts the bounds on every plan.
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
  int failed = 0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    cs::Scenario s = cs::loadBuiltinScenario("reconfiguration-acsz").scenario;
    s.planner.samples = 250;
    s.planner.iterations = 10;
    s.planner.seed = seed;
    s.planner.threads = 2;
    const cp::Plan plan = cp::plan(cs::makePlanningProblem(s).problem);
    if (plan.status != cp::PlanStatus::Planned) {
      ++failed;
      continue;
    }
    EXPECT_TRUE(plan.metrics.withinBounds()) << "seed " << seed;
    EXPECT_GE(plan.minClearance, s.constraints.clearance) << "seed " << seed;
    costs.push_back(plan.cost);
  }
  ASSERT_EQ(failed, 0);
  std::sort(costs.begin(), costs.end());
  const double median = costs.size() % 2 == 1
                            ? costs[costs.size() / 2]
                            : 0.5 * (costs[costs.size() / 2 - 1] + costs[costs.size() / 2]);
  // Deterministic for the seeds (whatever the thread count): the bound only guards against
  // a change that loses the improvement, with room for a small drift.
  EXPECT_LT(median, 1.1 * 0.0790);  // measured 0.0842 (seeds 1–6: 0.0852)
}
