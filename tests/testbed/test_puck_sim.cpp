#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "planner/errors.hpp"
#include "planner/thrusters.hpp"
#include "testbed/puck_sim.hpp"

namespace {

using cubeplan::planner::InvalidInput;
using cubeplan::planner::ThrusterLayout;
using cubeplan::planner::Vehicle;
using namespace cubeplan::testbed;

PuckConfig sixFan() {
  Vehicle v;
  v.mass = 1.0;
  v.inertia = {0.004, 0.004, 0.006};
  return puckConfigFor(v, ThrusterLayout::airTable());
}

// Fan order of the preset: px_l, px_r, mx_l, mx_r, py, my.
TEST(PuckSim, PresetIsPlanarRankThreeAndSpansThePlane) {
  const ThrusterLayout l = ThrusterLayout::airTable();
  EXPECT_EQ(l.thrusters().size(), 6u);
  EXPECT_EQ(l.rank(), 3);  // τ_z, f_x, f_y
  for (const auto& t : l.thrusters()) {
    EXPECT_DOUBLE_EQ(t.minThrust, 0.001);
    EXPECT_DOUBLE_EQ(t.maxThrust, 0.01);
  }
  // Rows τ_x, τ_y, f_z are zero; the opposite pairs cancel.
  EXPECT_EQ(l.B().row(0).norm(), 0.0);
  EXPECT_EQ(l.B().row(1).norm(), 0.0);
  EXPECT_EQ(l.B().row(5).norm(), 0.0);
  EXPECT_NEAR((l.B().col(0) + l.B().col(2)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((l.B().col(1) + l.B().col(3)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((l.B().col(4) + l.B().col(5)).norm(), 0.0, 1e-15);
}

TEST(PuckSim, ConstantThrustFollowsTheLaggedAnalyticMotion) {
  PuckConfig c = sixFan();
  PuckSimulator sim(c, {});
  const double F = 0.004;  // two +x fans, 2 mN each
  const std::vector<double> u{0.002, 0.002, 0, 0, 0, 0};
  sim.step(3.0, u);
  const double tau = c.fanTimeConstant, t = 3.0, a = F / c.mass;
  // x = a (t²/2 − τ t + τ² (1 − e^{−t/τ})) for a first-order lag from zero thrust.
  const double x = a * (0.5 * t * t - tau * t + tau * tau * (1.0 - std::exp(-t / tau)));
  EXPECT_NEAR(sim.state().x, x, 1e-9);
  EXPECT_NEAR(sim.state().vx, a * (t - tau * (1.0 - std::exp(-t / tau))), 1e-10);
  EXPECT_NEAR(sim.state().y, 0.0, 1e-15);
  EXPECT_NEAR(sim.state().theta, 0.0, 1e-15);  // the two lever arms cancel
  EXPECT_DOUBLE_EQ(sim.time(), 3.0);
  EXPECT_NEAR(sim.appliedThrusts()[0], 0.002, 1e-12);
}

TEST(PuckSim, DifferentialFansTurnThePuck) {
  PuckConfig c = sixFan();
  c.fanTimeConstant = 0.0;
  PuckSimulator sim(c, {});
  // px_r and mx_l: no net force, torque 2 · 0.06 · 3 mN.
  sim.step(2.0, std::vector<double>{0, 0.003, 0.003, 0, 0, 0});
  const double alpha = 2 * 0.06 * 0.003 / c.inertia;
  EXPECT_NEAR(sim.state().omega, alpha * 2.0, 1e-12);
  EXPECT_NEAR(sim.state().theta, 0.5 * alpha * 4.0, 1e-12);
  EXPECT_NEAR(std::hypot(sim.state().x, sim.state().y), 0.0, 1e-15);
}

TEST(PuckSim, ForceTurnsWithTheBody) {
  PuckConfig c = sixFan();
  c.fanTimeConstant = 0.0;
  PuckSimulator sim(c, {0, 0, std::numbers::pi / 2, 0, 0, 0});
  sim.step(1.0, std::vector<double>{0, 0, 0, 0, 0.005, 0});  // body +y = table −x
  EXPECT_NEAR(sim.state().vx, -0.005, 1e-12);
  EXPECT_NEAR(sim.state().vy, 0.0, 1e-12);
}

TEST(PuckSim, MinimumThrustAndQuantum) {
  PuckConfig c = sixFan();
  c.fanTimeConstant = 0.0;
  PuckSimulator sim(c, {});
  sim.setCommand(std::vector<double>{0.0009, 0.002004, 0.02, -1.0, 0.001, 0});
  const auto s = sim.setpoints();
  EXPECT_EQ(s[0], 0.0);               // below 1 mN: off
  EXPECT_NEAR(s[1], 0.00200, 1e-15);  // rounded to 0.01 mN
  EXPECT_NEAR(s[2], 0.01, 1e-15);     // clamped to the maximum
  EXPECT_EQ(s[3], 0.0);
  EXPECT_NEAR(s[4], 0.001, 1e-15);
  sim.setCommand(std::vector<double>{0.0009, 0, 0, 0, 0, 0});
  sim.step(5.0);
  EXPECT_EQ(sim.state().x, 0.0);  // a sub-minimum command moves nothing
}

TEST(PuckSim, FrictionAndTilt) {
  PuckConfig c = sixFan();
  c.viscousFriction = 0.2;
  c.rotationalFriction = 0.5;
  PuckSimulator sim(c, {0, 0, 0, 0.1, 0, 0.2});
  sim.step(2.0);
  EXPECT_NEAR(sim.state().vx, 0.1 * std::exp(-0.4), 1e-12);
  EXPECT_NEAR(sim.state().x, 0.1 / 0.2 * (1 - std::exp(-0.4)), 1e-12);
  EXPECT_NEAR(sim.state().omega, 0.2 * std::exp(-1.0), 1e-12);
  PuckConfig g = sixFan();
  g.tilt = {0.0, -0.001};
  PuckSimulator slope(g, {});
  slope.step(4.0);
  EXPECT_NEAR(slope.state().y, -0.5 * 0.001 * 16.0, 1e-12);
}

TEST(PuckSim, SameSeedSameRunDifferentSeedDifferentRun) {
  auto run = [](std::uint64_t seed) {
    PuckConfig c = sixFan();
    c.thrustNoise = 2e-4;
    c.positionNoise = 1e-3;
    c.attitudeNoise = 0.003;
    c.seed = seed;
    PuckSimulator sim(c, {0.1, -0.2, 0.3, 0, 0, 0});
    std::vector<double> trace;
    for (int k = 0; k < 100; ++k) {
      sim.step(0.05, std::vector<double>{0.002, 0.003, 0, 0, 0.004 * (k % 2), 0});
      const PoseSample p = sim.measurePose();
      trace.insert(trace.end(),
                   {sim.state().x, sim.state().y, sim.state().theta, p.x, p.y, p.theta});
    }
    return trace;
  };
  EXPECT_EQ(run(7), run(7));
  EXPECT_NE(run(7), run(8));
}

TEST(PuckSim, PoseNoiseHasTheConfiguredSpread) {
  PuckConfig c = sixFan();
  c.positionNoise = 0.002;
  c.attitudeNoise = 0.01;
  PuckSimulator sim(c, {0.5, 0.25, 3.1, 0, 0, 0});
  double sx = 0, sxx = 0, st = 0;
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const PoseSample p = sim.measurePose();
    sx += p.x - 0.5;
    sxx += (p.x - 0.5) * (p.x - 0.5);
    st += std::abs(std::remainder(p.theta - 3.1, 2 * std::numbers::pi));
    EXPECT_LE(p.theta, std::numbers::pi);
    EXPECT_GT(p.theta, -std::numbers::pi);
  }
  EXPECT_NEAR(sx / n, 0.0, 5 * 0.002 / std::sqrt(n));                       // 5 standard errors
  EXPECT_NEAR(std::sqrt(sxx / n), 0.002, 0.1 * 0.002);                      // ±10 % at n = 4000
  EXPECT_NEAR(st / n, 0.01 * std::sqrt(2 / std::numbers::pi), 0.1 * 0.01);  // E|N(0,σ)|
}

TEST(PuckSim, BadInputNamesTheField) {
  PuckConfig c = sixFan();
  c.integrationStep = 0.002;
  try {
    PuckSimulator sim(c, {});
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "puck.integration_step");
  }
  PuckSimulator sim(sixFan(), {});
  try {
    sim.setCommand(std::vector<double>{0.0, 0.0});
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "command");
  }
  EXPECT_THROW(puckConfigFor(Vehicle{}, ThrusterLayout::t10()), InvalidInput);  // not planar
}

}  // namespace
