#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <random>

#include "planner/errors.hpp"
#include "planner/inversion.hpp"
#include "planner/metrics.hpp"
#include "planner/so3.hpp"
#include "planner/verification.hpp"

namespace cp = cubeplan::planner;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

struct Case {
  cp::ThrusterLayout layout;
  cp::Branch branch;
  const char* label;
};

struct RandomMotion {
  cp::BoundaryConditions bc;
  Eigen::Matrix3Xd positions;
  std::vector<Matrix3d> attitudes;
};

// A start and a goal about 1 m apart at rest, with m waypoints scattered about the
// straight line between them and attitudes perturbed about the geodesic.
RandomMotion randomMotion(std::mt19937_64& rng, int m, double spread) {
  std::normal_distribution<double> n;
  RandomMotion r;
  r.bc.start.x = Vector3d(n(rng), n(rng), n(rng)) * 0.3;
  r.bc.start.R = cp::so3::exp(Vector3d(n(rng), n(rng), n(rng)) * 0.5);
  r.bc.goalPosition = r.bc.start.x + Vector3d(1.0, 0.2 * n(rng), 0.2 * n(rng));
  r.bc.goalAttitude = cp::so3::exp(Vector3d(n(rng), n(rng), n(rng)) * 0.5);
  r.positions.resize(3, m);
  r.attitudes.resize(m);
  const Vector3d L = cp::so3::log(r.bc.start.R.transpose() * r.bc.goalAttitude);
  for (int i = 0; i < m; ++i) {
    const double f = (i + 1.0) / (m + 1.0);
    const double along = f * f * (3.0 - 2.0 * f);  // smooth start and stop
    r.positions.col(i) = (1 - along) * r.bc.start.x + along * r.bc.goalPosition +
                         spread * Vector3d(n(rng), n(rng), n(rng));
    r.attitudes[i] = r.bc.start.R * cp::so3::exp(f * L + 0.3 * Vector3d(n(rng), n(rng), n(rng)));
  }
  return r;
}

}  // namespace

// The core guarantee: the controls computed by the inversion, executed open loop, make
// the vehicle follow the planned trajectory (HCW on, T = 300 s, RK4 at 0.02 s).
TEST(InversionRoundTrip, OpenLoopExecutionFollowsThePlan) {
  const std::vector<Case> cases = {
      {cp::ThrusterLayout::acsPlusZ(), cp::Branch::Auto, "ACS+Z"},
      {cp::ThrusterLayout::acsPlusMinusX(), cp::Branch::Positive, "ACS±X +"},
      {cp::ThrusterLayout::acsPlusMinusX(), cp::Branch::Negative, "ACS±X −"},
      {cp::ThrusterLayout::t10(), cp::Branch::Auto, "T10"},
  };
  std::mt19937_64 rng(2024);
  for (const Case& c : cases) {
    int attempts = 0;
    for (int trial = 0; trial < 3; ++trial) {
      const int m = 2 + trial;  // 2, 3, 4 waypoints
      cp::GeneratorOptions opt;
      opt.horizon = 300.0;
      opt.waypoints = m;
      opt.branch = c.branch;
      // Only executable plans count: a waypoint set whose attitude would have to turn
      // faster than the ACS rate bound (the thrust direction sweeping through a
      // reversal) is one the optimizer rejects, so draw another.
      RandomMotion r;
      cp::Motion motion;
      cp::SampledTrajectory traj;
      std::unique_ptr<cp::TrajectoryGenerator> gen;
      do {
        ASSERT_LT(++attempts, 200) << c.label << ": no executable random plan";
        r = randomMotion(rng, m, 0.15);
        gen = std::make_unique<cp::TrajectoryGenerator>(cp::Vehicle{}, cp::Environment::hcw(),
                                                        c.layout, r.bc, opt);
        gen->generate(r.positions, r.attitudes, motion, traj);
      } while (traj.singular || cp::computeMetrics(*gen, traj).rateViolations > 0);
      if (c.branch == cp::Branch::Negative) {
        EXPECT_EQ(motion.initialBranch(), -1);
      }
      const cp::OpenLoopCheck rt = cp::checkOpenLoop(*gen, motion, 0.02);
      EXPECT_LT(rt.maxPositionError, 1e-3) << c.label << " trial " << trial;
      EXPECT_LT(rt.maxAttitudeError, 0.1 * std::numbers::pi / 180.0)
          << c.label << " trial " << trial;
      // The plan reaches the goal position and velocity.
      const cp::TrajectoryPoint end = motion.at(300.0);
      EXPECT_LT((end.state.x - r.bc.goalPosition).norm(), 1e-9);
      EXPECT_LT(end.state.v.norm(), 1e-9);
    }
  }
}

TEST(InversionRoundTrip, NegativeBranchFiresAgainstTheBodyAxis) {
  std::mt19937_64 rng(5);
  const RandomMotion r = randomMotion(rng, 3, 0.2);
  cp::GeneratorOptions opt;
  opt.waypoints = 3;
  opt.branch = cp::Branch::Negative;
  const cp::TrajectoryGenerator gen(cp::Vehicle{}, cp::Environment::hcw(),
                                    cp::ThrusterLayout::acsPlusMinusX(), r.bc, opt);
  cp::Motion motion;
  cp::SampledTrajectory traj;
  gen.generate(r.positions, r.attitudes, motion, traj);
  ASSERT_TRUE(motion.branchSwitches().empty());
  for (const cp::TrajectoryPoint& p : traj.points) {
    EXPECT_LE(p.wrench.force.x(), 1e-12);  // u4 ≤ 0: the −x thruster fires
    // Total force in the frame equals m ẍ − f_ext.
    const Vector3d alpha =
        3.0 * p.acceleration - cp::Environment::hcw().force(p.state.x, p.state.v, 3.0);
    EXPECT_LT((p.state.R * p.wrench.force - alpha).norm(), 1e-12 + 1e-9 * alpha.norm());
  }
}

TEST(InversionRoundTrip, AcsPlusZNeverThrustsBackwards) {
  std::mt19937_64 rng(9);
  const RandomMotion r = randomMotion(rng, 4, 0.3);
  cp::GeneratorOptions opt;
  const cp::TrajectoryGenerator gen(cp::Vehicle{}, cp::Environment::hcw(),
                                    cp::ThrusterLayout::acsPlusZ(), r.bc, opt);
  cp::Motion motion;
  cp::SampledTrajectory traj;
  gen.generate(r.positions, r.attitudes, motion, traj);
  for (const cp::TrajectoryPoint& p : traj.points) {
    EXPECT_GE(p.wrench.force.z(), 0.0);
    EXPECT_LT(p.wrench.force.head<2>().norm(), 1e-15);
  }
}

// A straight rest-to-rest motion with no external force: ΔV = ∫‖ẍ‖dt = 3D/T for the
// cubic 3s² − 2s³ (waypoints on that profile leave the spline unchanged).
TEST(InversionAnalytic, StraightRestToRestDeltaV) {
  const double D = 1.0, T = 100.0;
  for (const auto& layout : {cp::ThrusterLayout::t10(), cp::ThrusterLayout::acsPlusMinusX()}) {
    cp::BoundaryConditions bc;
    bc.goalPosition = Vector3d(D, 0, 0);
    cp::GeneratorOptions opt;
    opt.horizon = T;
    opt.waypoints = 4;
    Eigen::Matrix3Xd wp(3, 4);
    for (int i = 0; i < 4; ++i) {
      const double s = (i + 1) / 5.0;
      wp.col(i) = Vector3d(D * (3 * s * s - 2 * s * s * s), 0, 0);
    }
    const std::vector<Matrix3d> att(4, Matrix3d::Identity());
    const cp::TrajectoryGenerator gen(cp::Vehicle{}, cp::Environment::none(), layout, bc, opt);
    cp::Motion motion;
    cp::SampledTrajectory traj;
    gen.generate(wp, att, motion, traj);
    const cp::Metrics m = cp::computeMetrics(gen, traj);
    EXPECT_NEAR(m.deltaV, 3.0 * D / T, 1e-9) << layout.name();
    EXPECT_NEAR(m.angularMomentumChange, 0.0, 1e-12) << layout.name();
    EXPECT_NEAR(m.duration, T, 1e-12);
    EXPECT_TRUE(m.withinBounds()) << layout.name();
    if (layout.mode() == cp::ActuationMode::SingleAxis) {
      // The thrust reverses at mid-course: one branch switch, no attitude motion.
      ASSERT_EQ(motion.branchSwitches().size(), 1u);
      EXPECT_NEAR(motion.branchSwitches()[0], T / 2, 1e-6);
      EXPECT_LT(m.peakRate, 1e-12);
    }
  }
}

namespace {
template <typename F>
void expectField(F&& f, const std::string& field) {
  try {
    f();
    ADD_FAILURE() << "expected InvalidInput for " << field;
  } catch (const cp::InvalidInput& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos);
  }
}
}  // namespace

TEST(InversionBadInput, MessagesNameTheField) {
  cp::BoundaryConditions bc;
  bc.goalPosition = Vector3d(1, 0, 0);
  const auto make = [](cp::Vehicle v, cp::Environment e, cp::BoundaryConditions b,
                       cp::GeneratorOptions o) {
    cp::TrajectoryGenerator g(v, e, cp::ThrusterLayout::t10(), b, o);
  };
  cp::GeneratorOptions opt;
  cp::Vehicle v;
  v.mass = 0.0;
  expectField([&] { make(v, cp::Environment::hcw(), bc, opt); }, "vehicle.mass");
  v = cp::Vehicle{};
  v.inertia[1] = -0.1;
  expectField([&] { make(v, cp::Environment::hcw(), bc, opt); }, "vehicle.inertia[1]");
  v = cp::Vehicle{};
  v.inertia = Vector3d(0.01, 0.01, 0.05);
  expectField([&] { make(v, cp::Environment::hcw(), bc, opt); }, "vehicle.inertia");
  cp::GeneratorOptions o = opt;
  o.waypoints = -1;
  expectField([&] { make(cp::Vehicle{}, cp::Environment::hcw(), bc, o); }, "waypoints");
  o = opt;
  o.horizon = 0.0;
  expectField([&] { make(cp::Vehicle{}, cp::Environment::hcw(), bc, o); }, "horizon");
  o.horizon = std::nan("");
  expectField([&] { make(cp::Vehicle{}, cp::Environment::hcw(), bc, o); }, "horizon");
  cp::BoundaryConditions b = bc;
  b.start.x[2] = std::nan("");
  expectField([&] { make(cp::Vehicle{}, cp::Environment::hcw(), b, opt); }, "start.position[2]");
  b = bc;
  b.goalVelocity[0] = std::numeric_limits<double>::infinity();
  expectField([&] { make(cp::Vehicle{}, cp::Environment::hcw(), b, opt); }, "goal.velocity[0]");
  b = bc;
  b.goalPosition = b.start.x;
  b.goalVelocity = Vector3d(0.01, 0, 0);
  expectField([&] { make(cp::Vehicle{}, cp::Environment::hcw(), b, opt); }, "goal.position");
  cp::Environment e = cp::Environment::hcw(-1.0);
  expectField([&] { make(cp::Vehicle{}, e, bc, opt); }, "environment.orbit_rate");
  e = cp::Environment::constantGravity(Vector3d(0, 0, std::nan("")));
  expectField([&] { make(cp::Vehicle{}, e, bc, opt); }, "environment.gravity[2]");
  expectField(
      [&] {
        cp::TrajectoryGenerator g(cp::Vehicle{}, cp::Environment::hcw(),
                                  cp::ThrusterLayout::vacco(), bc, opt);
      },
      "vehicle.thrusters");
}

TEST(TrajectoryGenerator, SetHorizonGeneratesWhatTheGeneratorBuiltForThatHorizonDoes) {
  std::mt19937_64 rng(5);
  for (const cp::ThrusterLayout& layout :
       {cp::ThrusterLayout::acsPlusZ(), cp::ThrusterLayout::t10(),
        cp::ThrusterLayout::acsPlusMinusX()}) {
    const RandomMotion r = randomMotion(rng, 3, 0.1);
    cp::GeneratorOptions o;
    o.horizon = 300.0;
    o.waypoints = 3;
    cp::TrajectoryGenerator moved(cp::Vehicle{}, cp::Environment::hcw(), layout, r.bc, o);
    for (const double T : {90.0, 412.5, 300.0}) {
      moved.setHorizon(T);
      o.horizon = T;
      const cp::TrajectoryGenerator built(cp::Vehicle{}, cp::Environment::hcw(), layout, r.bc, o);
      EXPECT_EQ(moved.options().horizon, T);
      ASSERT_EQ(moved.sampleCount(), built.sampleCount());
      cp::Motion ma, mb;
      cp::SampledTrajectory a, b;
      moved.generate(r.positions, r.attitudes, ma, a);
      built.generate(r.positions, r.attitudes, mb, b);
      EXPECT_EQ(a.commands, b.commands) << layout.name() << ", T = " << T;
      EXPECT_EQ(a.points.back().t, T);
      EXPECT_EQ(a.points.back().state.x, b.points.back().state.x);
    }
    // A horizon shorter than the control step is refused and changes nothing.
    try {
      moved.setHorizon(0.1);
      FAIL() << "accepted";
    } catch (const cp::InvalidInput& e) {
      EXPECT_EQ(e.field(), "control_step");
    }
    EXPECT_EQ(moved.options().horizon, 300.0);
    EXPECT_EQ(moved.sampleCount(), 601);
  }
}

// Where the thrust must point half a turn from the desired body axis (a single-axis
// vehicle held upright, R_d = I, pushed straight down), there is no smallest rotation
// taking one onto the other: the sample is flagged singular, and its attitude is still a
// rotation whose thrust axis points along the demanded thrust (within the 1.5 mrad of the
// singular band), so that every consumer (slews, collision queries, exports) gets one.
TEST(InversionSingular, HalfATurnFromTheDesiredAxisIsFlaggedAndStillARotation) {
  cp::BoundaryConditions bc;
  bc.goalPosition = Vector3d(0.0, 0.0, -1.0);
  cp::GeneratorOptions opt;
  opt.horizon = 300.0;
  opt.waypoints = 2;
  const cp::TrajectoryGenerator gen(cp::Vehicle{}, cp::Environment::none(),
                                    cp::ThrusterLayout::acsPlusZ(), bc, opt);
  Eigen::Matrix3Xd positions(3, 2);
  positions.col(0) = Vector3d(0.0, 0.0, -0.1);
  positions.col(1) = Vector3d(0.0, 0.0, -0.9);
  const std::vector<Matrix3d> attitudes(2, Matrix3d::Identity());
  cp::Motion motion;
  cp::SampledTrajectory traj;
  gen.generate(positions, attitudes, motion, traj);
  ASSERT_TRUE(traj.singular);
  int singular = 0;
  for (const cp::TrajectoryPoint& p : traj.points) {
    EXPECT_TRUE(cp::so3::isRotation(p.state.R)) << "t = " << p.t;
    EXPECT_TRUE(p.state.R.allFinite() && p.state.w.allFinite()) << "t = " << p.t;
    if (p.singular) {
      ++singular;
      EXPECT_GT((p.state.R * Vector3d::UnitZ()).dot(p.thrustAxis), std::cos(2e-3)) << "t = " << p.t;
    }
  }
  EXPECT_GT(singular, 0);
}
