#include <gtest/gtest.h>

#include <cmath>

#include "planner/burn_plan.hpp"
#include "planner/errors.hpp"
#include "planner/export.hpp"
#include "planner/planning.hpp"

namespace cp = cubeplan::planner;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

// One sphere, against the vehicle's bounding sphere (closed form, conservative).
class Ball final : public cp::CollisionQuery {
 public:
  Ball(Vector3d centre, double radius, double vehicleRadius)
      : c_(std::move(centre)), r_(radius), v_(vehicleRadius) {}
  double clearance(const Matrix3d&, const Vector3d& x) const override {
    return (x - c_).norm() - r_ - v_;
  }
  bool intersects(const Matrix3d&, const Vector3d& x, double margin) const override {
    return (x - c_).norm() < r_ + v_ + margin;
  }
  double boundingRadius() const override { return v_; }

 private:
  Vector3d c_;
  double r_, v_;
};

cp::PlanningProblem vaccoProblem() {
  cp::PlanningProblem p;
  p.layout = cp::ThrusterLayout::vacco();
  p.environment = cp::Environment::hcw();
  p.boundary.goalPosition = Vector3d(1.0, 0.0, 0.0);
  p.generator.horizon = 300.0;
  p.generator.waypoints = 2;
  p.constraints.maxSpeed = 0.05;
  p.cost = cp::CostModel::Fuel;
  p.optimizer.samples = 120;
  p.optimizer.maxIterations = 4;
  p.optimizer.seed = 3;
  p.optimizer.threads = 2;
  return p;
}

// Executes commands.csv open loop (zero-order hold, RK4 at 0.05 s as `cubeplan-cli
// replay` does) from the plan's first state.
cp::State replay(const cp::PlanningProblem& p, const cp::Plan& plan) {
  const cp::CommandSequence seq = cp::parseCommandsCsv(cp::commandsCsv(*plan.timeline, 10.0));
  const cp::Integrator integrator(p.vehicle, p.environment);
  cp::State s = plan.timeline->at(0.0).state;
  for (std::size_t k = 0; k + 1 < seq.t.size(); ++k) {
    const cp::Wrench w = seq.wrench[k];
    s = integrator.integrate(s, seq.t[k], seq.t[k + 1], 0.05,
                             [&w](double, const cp::State&) { return w; });
  }
  return s;
}

}  // namespace

TEST(BurnCoast, VaccoCapabilitiesFollowFromItsMatrix) {
  std::string why;
  const auto caps = cp::burnCapabilities(cp::ThrusterLayout::vacco(), &why);
  ASSERT_TRUE(caps.has_value()) << why;
  EXPECT_EQ(caps->burnAxis, 2);  // body z: the main valve (+z) and the four canted ones (−z)
  EXPECT_EQ(caps->slewAxis, 0);  // body x: torque about y is tied to force along x
  const double s = std::sin(15.0 * std::numbers::pi / 180.0);
  const double c = std::cos(15.0 * std::numbers::pi / 180.0);
  EXPECT_NEAR(caps->maxForce[1], 0.01, 1e-8);          // valve 5 alone
  EXPECT_NEAR(caps->maxForce[0], 4 * s * 0.01, 1e-8);  // all four canted valves
  EXPECT_NEAR(caps->fuelPerForce[1], 1.0, 1e-6);
  EXPECT_NEAR(caps->fuelPerForce[0], 1.0 / s, 1e-6);           // 3.9× dearer backwards
  EXPECT_NEAR(caps->maxTorque[0], 2 * 0.04 * c * 0.01, 1e-8);  // about z: valves 1+3 or 2+4
  EXPECT_NEAR(caps->maxTorque[1], 2 * 0.04 * s * 0.01, 1e-8);  // about x: 1+2 or 3+4, + valve 5
}

TEST(BurnCoast, LayoutsItCannotPlanAreRefusedWithTheReason) {
  std::string why;
  EXPECT_FALSE(cp::burnCapabilities(cp::ThrusterLayout::acsPlusZ(), &why).has_value());
  EXPECT_NE(why.find("attitude control"), std::string::npos);
  const cp::ThrusterLayout single("single", {{"t", {0, 0, -0.15}, {0, 0, 1}, 0.05, 0.0}},
                                  std::nullopt, 0.5);
  EXPECT_FALSE(cp::burnCapabilities(single, &why).has_value());
  EXPECT_NE(why.find("both senses"), std::string::npos);
  cp::PlanningProblem p = vaccoProblem();
  p.layout = single;
  try {
    (void)cp::plan(p);
    FAIL() << "expected InvalidInput";
  } catch (const cp::InvalidInput& e) {
    EXPECT_EQ(e.field(), "vehicle.thrusters");
  }
}

TEST(BurnCoast, StartMustBeAtRestInAttitude) {
  cp::PlanningProblem p = vaccoProblem();
  p.boundary.start.w = Vector3d(0.0, 0.0, 0.01);
  try {
    (void)cp::plan(p);
    FAIL() << "expected InvalidInput";
  } catch (const cp::InvalidInput& e) {
    EXPECT_EQ(e.field(), "start.angular_velocity");
  }
}

TEST(BurnCoast, VaccoPlanExecutedOpenLoopReachesTheGoal) {
  const cp::PlanningProblem p = vaccoProblem();
  const cp::Plan plan = cp::plan(p);
  ASSERT_EQ(plan.status, cp::PlanStatus::Planned) << "violation " << plan.violation;
  EXPECT_EQ(plan.method, cp::PlanMethod::BurnCoast);
  ASSERT_TRUE(plan.timeline);
  // The plan itself ends at the goal at rest (the Newton iteration's tolerances).
  const cp::TrajectoryPoint end = plan.timeline->at(300.0);
  EXPECT_LT((end.state.x - p.boundary.goalPosition).norm(), 1e-5);
  EXPECT_LT(end.state.v.norm(), 1e-6);
  // The exported commands, executed open loop, reproduce it (the issue asks 1 cm, 1 mm/s;
  // the 12-digit export is far better).
  const cp::State s = replay(p, plan);
  EXPECT_LT((s.x - p.boundary.goalPosition).norm(), 1e-4);
  EXPECT_LT(s.v.norm(), 1e-6);
  // Within the valves' bounds, the rate bound and the speed bound.
  const auto& thr = p.layout.thrusters();
  for (Eigen::Index k = 0; k < plan.trajectory.commands.cols(); ++k) {
    for (std::size_t i = 0; i < thr.size(); ++i) {
      const double u = plan.trajectory.commands(static_cast<Eigen::Index>(i), k);
      EXPECT_GE(u, -1e-12);
      EXPECT_LE(u, thr[i].maxThrust * (1 + 1e-9));
    }
  }
  EXPECT_LE(plan.metrics.peakRate, p.layout.maxRate());
  EXPECT_LE(plan.metrics.peakSpeed, p.constraints.maxSpeed);
  EXPECT_TRUE(plan.metrics.withinBounds());
  // Every applied wrench lies in the range of B: no force along body y.
  for (const cp::TrajectoryPoint& q : plan.trajectory.points) {
    EXPECT_LT(std::abs(q.wrench.force.y()), 1e-12);
  }
  // Cost model Fuel: the total impulse of the valves.
  EXPECT_NEAR(plan.cost, plan.metrics.fuel, 1e-12);
  EXPECT_GT(plan.metrics.deltaV, 0.0);
}

TEST(BurnCoast, AvoidsAnObstacleAndIsDeterministicAcrossThreads) {
  cp::PlanningProblem p = vaccoProblem();
  p.collision = std::make_shared<Ball>(Vector3d(0.5, 0.0, 0.0), 0.15, 0.17);
  p.optimizer.samples = 200;
  p.optimizer.maxIterations = 5;
  p.optimizer.threads = 1;
  const cp::Plan one = cp::plan(p);
  p.optimizer.threads = 2;
  const cp::Plan two = cp::plan(p);
  ASSERT_EQ(one.status, cp::PlanStatus::Planned) << "violation " << one.violation;
  EXPECT_EQ(one.cost, two.cost);
  EXPECT_GT(one.minClearance, 0.0);
  for (const cp::TrajectoryPoint& q : one.trajectory.points) {
    EXPECT_GT((q.state.x - Vector3d(0.5, 0.0, 0.0)).norm(), 0.15 + 0.17);
  }
}

TEST(BurnCoast, PlansUnderConstantGravity) {
  cp::PlanningProblem p = vaccoProblem();
  p.environment = cp::Environment::constantGravity(Vector3d(0.0, 0.0, -1e-4));
  p.boundary.start.x = Vector3d(0.0, 0.0, 3.0);
  p.boundary.goalPosition = Vector3d(0.5, 0.0, 0.0);
  p.constraints.maxSpeed = 0.1;
  const cp::Plan plan = cp::plan(p);
  ASSERT_EQ(plan.status, cp::PlanStatus::Planned) << "violation " << plan.violation;
  const cp::State s = replay(p, plan);
  EXPECT_LT((s.x - p.boundary.goalPosition).norm(), 1e-4);
  EXPECT_LT(s.v.norm(), 1e-6);
}

TEST(BurnCoast, FreeHorizonIsRefusedNamingTheField) {
  cp::PlanningProblem p = vaccoProblem();
  p.freeHorizon = cp::HorizonRange{100.0, 400.0};
  try {
    (void)cp::plan(p);
    FAIL() << "expected InvalidInput";
  } catch (const cp::InvalidInput& e) {
    EXPECT_EQ(e.field(), "horizon.free");
  }
}
