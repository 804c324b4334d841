#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <numbers>

#include "planner/errors.hpp"
#include "planner/planning.hpp"
#include "planner/verification.hpp"

namespace cp = cubeplan::planner;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

// Box vehicle against spherical obstacles, in closed form (the FCL world lives in scene/).
class Spheres final : public cp::CollisionQuery {
 public:
  Spheres(Vector3d vehicleSize, std::vector<std::pair<Vector3d, double>> spheres)
      : half_(0.5 * vehicleSize), spheres_(std::move(spheres)) {}
  double clearance(const Matrix3d& R, const Vector3d& x) const override {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& [c, radius] : spheres_) {
      const Vector3d local = R.transpose() * (c - x);
      const Vector3d outside = (local.cwiseAbs() - half_).cwiseMax(0.0);
      const double inside = (local.cwiseAbs() - half_).maxCoeff();
      const double d = outside.norm() > 0.0 ? outside.norm() : inside;
      best = std::min(best, d - radius);
    }
    return best;
  }
  bool intersects(const Matrix3d& R, const Vector3d& x, double margin) const override {
    ++queries;
    for (const auto& [c, radius] : spheres_) {
      const Vector3d local = R.transpose() * (c - x);
      const Vector3d outside = (local.cwiseAbs() - half_).cwiseMax(0.0);
      if (outside.norm() < radius + margin)
        return true;
    }
    return false;
  }
  double boundingRadius() const override { return half_.norm(); }
  mutable std::atomic<long> queries{0};

 private:
  Vector3d half_;
  std::vector<std::pair<Vector3d, double>> spheres_;
};

cp::PlanningProblem reconfiguration(const cp::ThrusterLayout& layout) {
  cp::PlanningProblem p;
  p.layout = layout;
  p.environment = cp::Environment::hcw();
  p.boundary.goalPosition = Vector3d(1.0, 0.0, 0.0);
  p.generator.horizon = 300.0;
  p.generator.waypoints = 3;
  p.constraints.maxSpeed = 0.05;
  p.constraints.clearance = 0.02;
  p.collision = std::make_shared<Spheres>(
      cp::Vehicle{}.size, std::vector<std::pair<Vector3d, double>>{{Vector3d(0.5, 0, 0), 0.2}});
  p.optimizer.samples = 200;
  p.optimizer.maxIterations = 8;
  p.optimizer.minElite = 5;
  p.optimizer.seed = 7;
  p.optimizer.threads = 2;
  return p;
}

}  // namespace

TEST(Planning, AcsPlusZGoesAroundTheObstacleAndTheControlsExecuteOpenLoop) {
  const cp::PlanningProblem p = reconfiguration(cp::ThrusterLayout::acsPlusZ());
  const cp::Plan plan = cp::plan(p);
  ASSERT_EQ(plan.status, cp::PlanStatus::Planned) << cp::toString(plan.optimizerStatus);
  EXPECT_TRUE(plan.metrics.withinBounds());
  EXPECT_GE(plan.minClearance, p.constraints.clearance);
  EXPECT_LE(plan.metrics.peakSpeed, 0.05);
  // The cost never gets worse from one iteration's best to the next (any-time).
  for (std::size_t i = 1; i < plan.iterations.size(); ++i) {
    EXPECT_LE(plan.iterations[i].bestCost, plan.iterations[i - 1].bestCost);
  }
  const cp::OpenLoopCheck check = cp::checkOpenLoop(*plan.generator, plan.motion, 0.05);
  EXPECT_LT(check.maxPositionError, 1e-3);
  EXPECT_LT((check.final.x - p.boundary.goalPosition).norm(), 1e-3);
  EXPECT_LT(check.final.v.norm(), 1e-5);
}

TEST(Planning, T10PlansWithFuelCost) {
  cp::PlanningProblem p = reconfiguration(cp::ThrusterLayout::t10());
  p.generator.horizon = 120.0;
  p.cost = cp::CostModel::Fuel;
  const cp::Plan plan = cp::plan(p);
  ASSERT_EQ(plan.status, cp::PlanStatus::Planned);
  EXPECT_GE(plan.minClearance, p.constraints.clearance);
  EXPECT_NEAR(plan.cost, plan.metrics.fuel, 1e-12);
}

TEST(Planning, SameSeedSamePlanWhateverTheThreadCount) {
  cp::PlanningProblem p = reconfiguration(cp::ThrusterLayout::acsPlusZ());
  p.optimizer.maxIterations = 3;
  p.optimizer.threads = 1;
  const cp::Plan a = cp::plan(p);
  p.optimizer.threads = 2;
  const cp::Plan b = cp::plan(p);
  ASSERT_EQ(a.iterations.size(), b.iterations.size());
  EXPECT_EQ(a.cost, b.cost);
  EXPECT_EQ(a.waypoints, b.waypoints);
}

TEST(Planning, ObstaclesAreNeverMissedBetweenSamples) {
  // A thin obstacle right on the path, smaller than the distance travelled between two
  // control samples at the sweep's conservative speed: the check must still see it.
  cp::PlanningProblem p = reconfiguration(cp::ThrusterLayout::t10());
  const Spheres tiny(cp::Vehicle{}.size, {{Vector3d(0.5, 0.0, 0.0), 0.001}});
  const cp::TrajectoryGenerator gen(p.vehicle, p.environment, p.layout, p.boundary, p.generator);
  Eigen::Matrix3Xd wp;
  std::vector<Matrix3d> att;
  gen.straightLineWaypoints(wp, att);
  cp::Motion motion;
  cp::SampledTrajectory traj;
  gen.generate(wp, att, motion, traj);
  // Keep only every 120th sample (60 s apart, none at mid-course): the straight path crosses the
  // obstacle between two of them.
  cp::SampledTrajectory sparse = traj;
  sparse.points.clear();
  for (std::size_t k = 0; k < traj.points.size(); k += 120)
    sparse.points.push_back(traj.points[k]);
  bool anySampleHits = false;
  for (const auto& pt : sparse.points)
    anySampleHits |= tiny.intersects(pt.state.R, pt.state.x, 0);
  ASSERT_FALSE(anySampleHits);
  EXPECT_GT(cp::countCollisions(tiny, sparse, 0.0, 1e-3, 1e-3), 0);
  // And a path well clear of it is reported clear with about one query per sample.
  const Spheres far(cp::Vehicle{}.size, {{Vector3d(0.5, 2.0, 0.0), 0.1}});
  EXPECT_EQ(cp::countCollisions(far, traj, 0.02, 1e-3, 1e-3), 0);
  EXPECT_LE(far.queries.load(), static_cast<long>(traj.points.size()));
}

TEST(Planning, StartOrGoalInsideAnObstacleIsRejectedWithTheField) {
  cp::PlanningProblem p = reconfiguration(cp::ThrusterLayout::acsPlusZ());
  p.collision = std::make_shared<Spheres>(
      cp::Vehicle{}.size, std::vector<std::pair<Vector3d, double>>{{Vector3d(0, 0, 0.1), 0.1}});
  try {
    cp::plan(p);
    FAIL();
  } catch (const cp::InvalidInput& e) {
    EXPECT_EQ(e.field(), "start.position");
  }
  p.collision = std::make_shared<Spheres>(
      cp::Vehicle{}.size, std::vector<std::pair<Vector3d, double>>{{Vector3d(1, 0, 0), 0.3}});
  try {
    cp::plan(p);
    FAIL();
  } catch (const cp::InvalidInput& e) {
    EXPECT_EQ(e.field(), "goal.position");
    EXPECT_NE(std::string(e.what()).find("unreachable"), std::string::npos);
  }
}

TEST(Planning, StopReturnsTheBestPlanSoFar) {
  cp::PlanningProblem p = reconfiguration(cp::ThrusterLayout::acsPlusZ());
  p.optimizer.maxIterations = 50;
  std::stop_source stop;
  int seen = 0;
  const cp::Plan plan = cp::plan(
      p,
      [&](const cp::CrossEntropyIteration& it) {
        ++seen;
        if (it.best.feasible())
          stop.request_stop();
      },
      stop.get_token());
  EXPECT_EQ(plan.status, cp::PlanStatus::Cancelled);
  EXPECT_LT(seen, 50);
  EXPECT_EQ(plan.waypoints.cols(), 3);
  EXPECT_TRUE(std::isfinite(plan.cost));
}

TEST(Planning, FieldOfViewHoldsAlongThePlanAndAnImpossibleConeIsReported) {
  // T10 with a camera on body +x that must stay within 10° of the frame +x axis: the
  // sampled waypoint attitudes (σ = 0.3 per quaternion component, tens of degrees) break
  // it often, so the constraint does work, and the plan must honour it at every sample.
  cp::PlanningProblem p = reconfiguration(cp::ThrusterLayout::t10());
  p.generator.horizon = 120.0;
  p.cost = cp::CostModel::Fuel;
  const double half = 10.0 * std::numbers::pi / 180.0;
  p.constraints.fieldOfView = cp::ConeConstraint{Vector3d::UnitX(), half, Vector3d::UnitX()};
  const cp::Plan plan = cp::plan(p, [&](const cp::CrossEntropyIteration& it) {
    if (it.statistics.iteration == 0) {
      int broken = 0;
      for (const cp::Evaluation& e : it.evaluations)
        broken += e.feasible() ? 0 : 1;
      EXPECT_GT(broken, 0);  // the cone rejects some samples
    }
  });
  ASSERT_EQ(plan.status, cp::PlanStatus::Planned);
  for (const cp::TrajectoryPoint& pt : plan.trajectory.points) {
    EXPECT_GE(Vector3d::UnitX().dot(pt.state.R * Vector3d::UnitX()), std::cos(half) - 1e-12);
  }
  // T10 holds its attitude: a sun keep-out cone around the sensor's fixed direction can
  // never be met, and the planner says so instead of returning a violating plan.
  cp::PlanningProblem q = reconfiguration(cp::ThrusterLayout::t10());
  q.generator.horizon = 120.0;
  q.optimizer.maxIterations = 3;
  q.constraints.keepOut =
      cp::ConeConstraint{Vector3d::UnitZ(), 20.0 * std::numbers::pi / 180.0, Vector3d::UnitZ()};
  q.attitudeSpread = 1e-6;  // sample (almost) no rotation
  const cp::Plan refused = cp::plan(q);
  EXPECT_EQ(refused.status, cp::PlanStatus::NoFeasiblePlan);
  EXPECT_GT(refused.violation, 0.0);
}
