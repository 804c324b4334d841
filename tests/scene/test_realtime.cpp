// The real-time setting (N = 250, 10 iterations, as `cubeplan-cli bench` runs it) on the
// default scenario: plans on (almost) every seed, and a median cost that the detour
// components of p_0 and the carried elite bring well below what the plain optimizer
// reached (docs/engine.md, Planning: median 0.413 over seeds 1–6 before, about 0.19 with
// them; the converged N = 1000, 50 iterations is about 0.11). Ten iterations of 250
// samples can end without a feasible plan (measured over seeds 1–100: 1 run; 4 before
// the screen counted collisions of samples that also break another bound), so the test
// allows one failure in twelve and asserts the bounds on every plan found.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "planner/planning.hpp"
#include "scene/problem.hpp"
#include "scene/scenario.hpp"

namespace cp = cubeplan::planner;
namespace cs = cubeplan::scene;

TEST(RealTime, TheReconfigurationPlansOnAlmostEverySeedNearTheMeasuredMedian) {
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
  ASSERT_LE(failed, 1);
  std::sort(costs.begin(), costs.end());
  const double median = costs.size() % 2 == 1
                            ? costs[costs.size() / 2]
                            : 0.5 * (costs[costs.size() / 2 - 1] + costs[costs.size() / 2]);
  // Deterministic for the seeds (whatever the thread count): the bound only guards against
  // a change that loses the improvement, with room for a small drift.
  EXPECT_LT(median, 0.22);  // measured 0.190
}
