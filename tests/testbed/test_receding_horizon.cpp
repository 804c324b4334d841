#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "planner/dynamics.hpp"
#include "planner/planar.hpp"
#include "scene/problem.hpp"
#include "scene/scenario.hpp"
#include "testbed/receding_horizon.hpp"

namespace {

using namespace cubeplan;

scene::Scenario docking() {
  scene::Scenario s = scene::loadBuiltinScenario("airtable-docking").scenario;
  s.planner.samples = 150;  // the open-loop plan: enough for this 1 m approach
  s.planner.iterations = 8;
  return s;
}

testbed::ClosedLoopOptions offset(std::uint64_t seed) {
  testbed::ClosedLoopOptions o;
  o.seed = seed;
  o.offsetPosition = 0.1;
  o.offsetDegrees = 20.0;
  return o;
}

// The acceptance figures of the issue, for a few offset seeds (the 50-seed study is the
// `testbed run --seeds 50` command).
TEST(ClosedLoop, DocksFromOffsetStartsWithinTheFigures) {
  const scene::Scenario s = docking();
  for (std::uint64_t seed : {2u, 5u}) {
    const testbed::ClosedLoopResult r = testbed::runClosedLoop(s, offset(seed));
    EXPECT_TRUE(r.docked) << seed;
    EXPECT_LE(r.finalPositionError, 0.01) << seed;
    EXPECT_LE(r.finalAttitudeError, 2.0 * std::numbers::pi / 180.0) << seed;
    EXPECT_LE(r.contactSpeed, s.airTable->maxContactSpeed) << seed;
    EXPECT_EQ(r.collisions, 0) << seed;
    EXPECT_GE(r.feasibleFraction, 0.98) << seed;
    EXPECT_LE(r.deltaV, 1.3 * r.openLoopDeltaV) << seed;
    // Telemetry: every cycle recorded, times on the 50 ms grid.
    ASSERT_GE(r.telemetry.size(), static_cast<std::size_t>(r.cycles));
    EXPECT_NEAR(r.telemetry[1].t - r.telemetry[0].t, 0.05, 1e-12);
    EXPECT_EQ(r.telemetry.front().thrusts.size(), 6u);
  }
}

TEST(ClosedLoop, SameSeedSameTelemetry) {
  const scene::Scenario s = docking();
  const std::string a = testbed::telemetryCsv(testbed::runClosedLoop(s, offset(7)));
  const std::string b = testbed::telemetryCsv(testbed::runClosedLoop(s, offset(7)));
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.substr(0, a.find('\n')),
            "t,x,y,theta,vx,vy,omega,fan_px_l,fan_px_r,fan_mx_l,fan_mx_r,fan_py,fan_my");
}

// The estimator follows the simulator: after a commanded manoeuvre under pose noise the
// velocity estimate is within a fraction of a mm/s.
TEST(ClosedLoop, EstimatorTracksTheTrueVelocity) {
  const scene::Scenario s = docking();
  const scene::ScenarioProblem sp = scene::makePlanningProblem(s);
  testbed::PuckConfig c = testbed::puckConfigFor(s.vehicle.body, sp.problem.layout);
  c.positionNoise = 0.001;
  c.attitudeNoise = 0.005;
  c.thrustNoise = 1e-4;
  c.seed = 3;
  testbed::PuckSimulator sim(c, {});
  testbed::PuckConfig model = c;
  model.thrustNoise = 0.0;
  testbed::PlanarEstimator est(model, 0.001, 0.005);
  est.reset(sim.measurePose());
  const std::vector<double> u{0.003, 0.002, 0, 0, 0.002, 0};
  for (int k = 0; k < 200; ++k) {
    sim.step(0.05, u);
    est.predict(0.05, u);
    est.update(sim.measurePose());
  }
  EXPECT_NEAR(est.state().vx, sim.state().vx, 5e-4);
  EXPECT_NEAR(est.state().vy, sim.state().vy, 5e-4);
  EXPECT_NEAR(est.state().x, sim.state().x, 2e-3);
  EXPECT_NEAR(est.state().omega, sim.state().omega, 5e-3);
}

}  // namespace
