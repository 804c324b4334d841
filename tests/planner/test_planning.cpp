#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <random>

#include "planner/constraints.hpp"
#include "planner/errors.hpp"
#include "planner/planning.hpp"
#include "planner/so3.hpp"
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

// The trajectory of p's straight-line waypoints, sampled on the full grid.
cp::SampledTrajectory straightLine(const cp::PlanningProblem& p) {
  const cp::TrajectoryGenerator gen(p.vehicle, p.environment, p.layout, p.boundary, p.generator);
  Eigen::Matrix3Xd wp;
  std::vector<Matrix3d> att;
  gen.straightLineWaypoints(wp, att);
  cp::Motion motion;
  cp::SampledTrajectory traj;
  gen.generate(wp, att, motion, traj);
  return traj;
}

}  // namespace

TEST(WaypointChart, TangentCoordinatesRoundTripAndEveryVectorIsARotation) {
  // z = (x_i, δ_i) with R_i = R̄_i exp(δ_i): decode(encode(R)) = R for attitudes within π
  // of their references, and any δ (also beyond π, as a Gaussian may draw) decodes to a
  // rotation: samples need no repair.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01;
  auto randomVector = [&] { return Eigen::Vector3d(n01(rng), n01(rng), n01(rng)); };
  std::vector<Eigen::Matrix3d> refs, attitudes;
  Eigen::Matrix3Xd x(3, 4);
  for (int i = 0; i < 4; ++i) {
    refs.push_back(cp::so3::exp(randomVector()));
    Eigen::Vector3d d = randomVector();
    d *= 2.5 * (i + 1) / 4.0 / d.norm();  // up to 2.5 rad from the reference
    attitudes.push_back(refs.back() * cp::so3::exp(d));
    x.col(i) = randomVector();
  }
  const cp::WaypointChart chart(refs);
  EXPECT_EQ(chart.dimension(), 24);
  const Eigen::VectorXd z = chart.encode(x, attitudes);
  Eigen::Matrix3Xd x2;
  std::vector<Eigen::Matrix3d> back;
  chart.decode(z, x2, back);
  EXPECT_EQ(x2, x);
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT(cp::so3::angleBetween(back[static_cast<std::size_t>(i)],
                                    attitudes[static_cast<std::size_t>(i)]),
              1e-12);
  }
  const Eigen::VectorXd zero = chart.encode(x, refs);
  EXPECT_LT(zero.segment<3>(9).norm(), 1e-12);  // the references are δ = 0
  Eigen::VectorXd wild = z;
  wild.segment<3>(3) = Eigen::Vector3d(4.0, -7.0, 2.0);  // |δ| > 2π
  chart.decode(wild, x2, back);
  EXPECT_TRUE(cp::so3::isRotation(back[0]));
  EXPECT_THROW(chart.decode(Eigen::VectorXd::Zero(28), x2, back), cp::InvalidInput);
  EXPECT_THROW(cp::WaypointChart({2.0 * Eigen::Matrix3d::Identity()}), cp::InvalidInput);
}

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

TEST(Planning, TheLocalDescentOnlyImprovesTheOptimizersBestAndKeepsItFeasible) {
  // The descent runs after the optimizer: off, the plan is the optimizer's best; on, the
  // same optimizer run ends lower, and the plan stays feasible (bounds, clearance).
  cp::PlanningProblem p = reconfiguration(cp::ThrusterLayout::acsPlusZ());
  p.descent.maxSteps = 0;
  const cp::Plan off = cp::plan(p);
  ASSERT_EQ(off.status, cp::PlanStatus::Planned);
  EXPECT_EQ(off.descentSteps, 0);
  p.descent.maxSteps = 14;
  const cp::Plan on = cp::plan(p);
  ASSERT_EQ(on.status, cp::PlanStatus::Planned);
  EXPECT_GT(on.descentSteps, 0);
  EXPECT_LE(on.descentSteps, 14);
  EXPECT_EQ(on.descentCostBefore, off.cost);
  EXPECT_EQ(on.iterations.back().bestCost, off.iterations.back().bestCost);
  EXPECT_LT(on.cost, 0.99 * off.cost) << on.cost << " vs " << off.cost;
  EXPECT_TRUE(on.metrics.withinBounds());
  EXPECT_GE(on.minClearance, p.constraints.clearance);
  EXPECT_LE(on.metrics.peakSpeed, p.constraints.maxSpeed);
  p.descent.maxSteps = -1;
  EXPECT_THROW(p.validate(), cp::InvalidInput);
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
  const cp::SampledTrajectory traj = straightLine(p);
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

TEST(Planning, ASampleTheScreenFindsInCollisionIsAHitOfTheSweptCheck) {
  // The screen rejects a sample when a screened pose (an even index of the control grid)
  // fails the swept check's own test of that pose (ConstraintScorer::sampleCollides, half
  // a control step of sweep): the full check must then count a hit, also where the pose is
  // clear of the obstacle by more than the clearance (inside the sweep's band).
  cp::PlanningProblem p = reconfiguration(cp::ThrusterLayout::t10());
  const cp::SampledTrajectory traj = straightLine(p);
  double peak = 0.0;
  for (const auto& pt : traj.points)
    peak = std::max(peak, pt.state.v.norm());
  const double halfStep = 0.5 * p.generator.controlStep;
  int inBand = 0;
  for (std::size_t k = 16; k + 16 < traj.points.size(); k += 96) {
    const cp::TrajectoryPoint& pt = traj.points[k];
    const Vector3d side = pt.state.v.unitOrthogonal();
    for (double d = 0.05; d < 0.2; d += 0.0025) {
      auto world = std::make_shared<Spheres>(
          p.vehicle.size, std::vector<std::pair<Vector3d, double>>{{pt.state.x + d * side, 0.005}});
      p.collision = world;
      const cp::ConstraintScorer scorer(p);
      const double aMax = scorer.sweepAcceleration(traj.points.front().state, peak);
      if (!scorer.sampleCollides(pt, halfStep, aMax))
        continue;
      EXPECT_GT(scorer.collisions(traj, aMax), 0) << "sample " << k << ", obstacle at " << d;
      inBand += world->intersects(pt.state.R, pt.state.x, p.constraints.clearance) ? 0 : 1;
    }
  }
  EXPECT_GT(inBand, 0);  // the test reached poses only the sweep makes collide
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

// ---------------------------------------------------------------------------------------
// Free horizon

namespace {

// T10 from rest at the origin to rest 1 m along x, no obstacles, no external force, T
// free in [30, 400] s with the guess at 150 s. Moving d = 1 m in T costs fuel ≈ c/T
// (a cubic needs ∫‖m ẍ‖dt = 3md/T), so T + λ·fuel is least near T = √(cλ): long for a
// large λ (fuel expensive), at the shortest feasible T for a tiny one.
cp::PlanningProblem freeHorizon(double lambda) {
  cp::PlanningProblem p;
  p.layout = cp::ThrusterLayout::t10();
  p.environment = cp::Environment{};
  p.boundary.goalPosition = Vector3d(1.0, 0.0, 0.0);
  p.generator.horizon = 150.0;
  p.generator.waypoints = 2;
  p.freeHorizon = cp::HorizonRange{30.0, 400.0};
  p.cost = cp::CostModel::TimeFuel;
  p.lambda = lambda;
  p.optimizer.samples = 200;
  p.optimizer.maxIterations = 10;
  p.optimizer.minElite = 5;
  p.optimizer.seed = 3;
  p.optimizer.threads = 2;
  return p;
}

double chosenHorizon(const cp::Plan& plan) {
  return plan.generator->options().horizon;
}

// The plan is feasible, ends at its own horizon and its controls reach the goal open loop.
void expectExecutablePlan(const cp::PlanningProblem& p, const cp::Plan& plan) {
  ASSERT_EQ(plan.status, cp::PlanStatus::Planned) << cp::toString(plan.optimizerStatus);
  const double T = chosenHorizon(plan);
  EXPECT_GE(T, p.freeHorizon->min);
  EXPECT_LE(T, p.freeHorizon->max);
  EXPECT_EQ(plan.metrics.duration, T);
  EXPECT_EQ(plan.trajectory.points.back().t, T);
  EXPECT_EQ(plan.motion.position().horizon(), T);
  EXPECT_TRUE(plan.metrics.withinBounds());
  for (const cp::Thruster& t : p.layout.thrusters())
    EXPECT_LE(plan.metrics.peakThrust, t.maxThrust * (1.0 + 1e-9));
  const cp::OpenLoopCheck check = cp::checkOpenLoop(*plan.generator, plan.motion, 0.05);
  EXPECT_LT(check.maxPositionError, 1e-3);
  EXPECT_LT((check.final.x - p.boundary.goalPosition).norm(), 1e-3);
  EXPECT_LT(check.final.v.norm(), 1e-5);
}

}  // namespace

TEST(PlanningFreeHorizon, TimeFuelPicksAHorizonInRangeWhoseControlsReachTheGoal) {
  const cp::PlanningProblem p = freeHorizon(100.0);
  const cp::Plan plan = cp::plan(p);
  expectExecutablePlan(p, plan);
  const double T = chosenHorizon(plan);
  // The cost is the chosen T plus λ·fuel, and T is a whole number of control steps.
  EXPECT_NEAR(plan.cost, T + p.lambda * plan.metrics.fuel, 1e-9);
  EXPECT_NEAR(T / p.generator.controlStep, std::round(T / p.generator.controlStep), 1e-9);
  // Without external forces, stretching the same waypoints in time scales every force by
  // T⁻², so fuel = F/T with F fixed by the waypoints and T + λF/T is least at √(λF), an
  // interior point here, where the cost is 2√(λF): the plan's T is that best horizon for
  // its waypoints, to within the sampled fuel's own ripple (the trapezoidal F moves by
  // about 0.3 % as the knots iT/(m+1) fall on or between control samples), which the
  // cost hardly feels near its flat minimum.
  const double F = plan.metrics.fuel * T;
  const double best = std::sqrt(p.lambda * F);
  ASSERT_GT(best, p.freeHorizon->min);
  ASSERT_LT(best, p.freeHorizon->max);
  EXPECT_NEAR(T, best, 0.1 * best);
  EXPECT_LE(plan.cost, 2.0 * best * (1.0 + 5e-3));
}

namespace {

// Whether the plan's waypoints stay within the layout's bounds over horizon T.
bool withinBoundsAt(const cp::PlanningProblem& p, const cp::Plan& plan, double T) {
  cp::GeneratorOptions o = plan.generator->options();
  o.horizon = T;
  const cp::TrajectoryGenerator g(p.vehicle, p.environment, p.layout, plan.generator->boundary(),
                                  o);
  cp::Motion motion;
  cp::SampledTrajectory traj;
  g.generate(plan.waypoints, plan.waypointAttitudes, motion, traj);
  return cp::computeMetrics(g, traj).withinBounds();
}

}  // namespace

TEST(PlanningFreeHorizon, ExpensiveFuelBuysALongerHorizonThanExpensiveTime) {
  const cp::PlanningProblem cheapTime = freeHorizon(1e4);  // √(λF) beyond max
  cp::PlanningProblem cheapFuel = freeHorizon(1e-2);       // as short as the thrust allows
  cheapFuel.freeHorizon->min = 10.0;                       // below what the thrust allows
  const cp::Plan slow = cp::plan(cheapTime);
  const cp::Plan fast = cp::plan(cheapFuel);
  expectExecutablePlan(cheapTime, slow);
  expectExecutablePlan(cheapFuel, fast);
  EXPECT_GT(chosenHorizon(slow), 2.0 * chosenHorizon(fast));
  EXPECT_LT(slow.metrics.fuel, fast.metrics.fuel);
  // Each choice beats the other's horizon on its own cost (T + λ·fuel).
  EXPECT_LT(slow.cost, chosenHorizon(fast) + cheapTime.lambda * fast.metrics.fuel);
  EXPECT_LT(fast.cost, chosenHorizon(slow) + cheapFuel.lambda * slow.metrics.fuel);
  // Fuel dominates: the longest horizon. Time dominates: the shortest one the thrust
  // bound allows for the plan's waypoints (one step less breaks a bound).
  EXPECT_EQ(chosenHorizon(slow), cheapTime.freeHorizon->max);
  const double T = chosenHorizon(fast);
  EXPECT_GT(T, cheapFuel.freeHorizon->min);
  EXPECT_FALSE(withinBoundsAt(cheapFuel, fast, T - cheapFuel.generator.controlStep));
  EXPECT_LT(T, 60.0);  // the thrust bound allows about 21 s for 1 m along a cubic
}

TEST(PlanningFreeHorizon, FuelCostTakesTheLongestHorizon) {
  cp::PlanningProblem p = freeHorizon(1.0);
  p.cost = cp::CostModel::Fuel;  // fuel = F/T without external forces
  const cp::Plan plan = cp::plan(p);
  expectExecutablePlan(p, plan);
  EXPECT_EQ(chosenHorizon(plan), p.freeHorizon->max);
}

TEST(PlanningFreeHorizon, TheHorizonStaysInRangeOnTheStepGrid) {
  struct Case {
    cp::HorizonRange range;
    double guess;
    double lowest, highest;  // the multiples of h = 0.5 s in the range
  };
  for (const Case& c : {Case{{40.2, 90.9}, 40.2, 40.5, 90.5},       // ends off the grid
                        Case{{40.2, 90.9}, 90.9, 40.5, 90.5},       // guess at either end
                        Case{{100.1, 100.6}, 100.3, 100.5, 100.5},  // one grid point
                        Case{{0.0, 60.0}, 60.0, 0.5, 60.0}}) {      // min 0: one step
    cp::PlanningProblem p = freeHorizon(100.0);
    p.freeHorizon = c.range;
    p.generator.horizon = c.guess;
    p.optimizer.maxIterations = 4;
    const cp::Plan plan = cp::plan(p);
    ASSERT_EQ(plan.status, cp::PlanStatus::Planned) << c.range.min << " " << c.range.max;
    const double T = chosenHorizon(plan);
    EXPECT_GE(T, c.lowest);
    EXPECT_LE(T, c.highest);
    EXPECT_NEAR(T / 0.5, std::round(T / 0.5), 1e-9);
    EXPECT_EQ(plan.trajectory.points.back().t, T);
    EXPECT_TRUE(plan.metrics.withinBounds());
  }
}

TEST(PlanningFreeHorizon, IterationsContinueAcrossTheStages) {
  // The observer and plan.iterations see one run: iterations numbered 0, 1, 2, … within
  // the iteration limit, time and best cost so far monotone, samples of 6m coordinates
  // (WaypointChart) that iterationPaths turns into polylines.
  const cp::PlanningProblem p = freeHorizon(100.0);
  const int m = p.generator.waypoints;
  std::vector<cp::CrossEntropyStatistics> seen;
  const cp::Plan plan = cp::plan(p, [&](const cp::CrossEntropyIteration& it) {
    seen.push_back(it.statistics);
    ASSERT_EQ(it.samples.size(), static_cast<std::size_t>(p.optimizer.samples));
    EXPECT_EQ(it.samples[0].size(), 6 * m);
    if (it.statistics.bestCost < std::numeric_limits<double>::infinity()) {
      EXPECT_EQ(it.best.cost, it.statistics.bestCost);
    }
    const cp::IterationPaths paths = cp::iterationPaths(p, it);
    ASSERT_EQ(paths.samples.size(), it.samples.size());
    for (int i = 0; i < m; ++i)
      EXPECT_EQ(paths.samples[0].col(i + 1), it.samples[0].segment<3>(6 * i));
  });
  ASSERT_EQ(plan.status, cp::PlanStatus::Planned);
  ASSERT_EQ(seen.size(), plan.iterations.size());
  ASSERT_LE(seen.size(), static_cast<std::size_t>(p.optimizer.maxIterations));
  for (std::size_t i = 0; i < seen.size(); ++i) {
    EXPECT_EQ(seen[i].iteration, static_cast<int>(i));
    EXPECT_EQ(plan.iterations[i].iteration, static_cast<int>(i));
    EXPECT_EQ(plan.iterations[i].bestCost, seen[i].bestCost);
    if (i > 0) {
      EXPECT_GE(seen[i].elapsedSeconds, seen[i - 1].elapsedSeconds);
      EXPECT_LE(seen[i].bestCost, seen[i - 1].bestCost);
    }
  }
  EXPECT_LE(plan.cost, plan.iterations.back().bestCost);  // the last line search only helps
}

TEST(PlanningFreeHorizon, AGuessTooShortForTheThrustStillPlans) {
  // 1 m in 5 s needs more than ten times the T10's thrust: the first stage finds nothing
  // feasible, and the line search over T for its least-violating waypoints moves on.
  cp::PlanningProblem p = freeHorizon(100.0);
  p.freeHorizon = cp::HorizonRange{5.0, 400.0};
  p.generator.horizon = 5.0;
  const cp::Plan plan = cp::plan(p);
  expectExecutablePlan(p, plan);
  EXPECT_TRUE(plan.iterations.front().infeasible);
  EXPECT_GT(chosenHorizon(plan), 20.0);
}

TEST(PlanningFreeHorizon, SameSeedSamePlanWhateverTheThreadCount) {
  cp::PlanningProblem p = freeHorizon(100.0);
  p.optimizer.maxIterations = 3;
  p.optimizer.threads = 1;
  const cp::Plan a = cp::plan(p);
  p.optimizer.threads = 2;
  const cp::Plan b = cp::plan(p);
  ASSERT_EQ(a.iterations.size(), b.iterations.size());
  EXPECT_EQ(a.cost, b.cost);
  EXPECT_EQ(a.waypoints, b.waypoints);
  EXPECT_EQ(chosenHorizon(a), chosenHorizon(b));
}

TEST(PlanningFreeHorizon, StopReturnsTheBestPlanSoFarAtItsOwnHorizon) {
  cp::PlanningProblem p = freeHorizon(100.0);
  p.optimizer.maxIterations = 50;
  std::stop_source stop;
  const cp::Plan plan = cp::plan(
      p,
      [&](const cp::CrossEntropyIteration& it) {
        if (it.best.feasible())
          stop.request_stop();
      },
      stop.get_token());
  EXPECT_EQ(plan.status, cp::PlanStatus::Cancelled);
  EXPECT_LT(plan.iterations.size(), 50u);
  ASSERT_EQ(plan.waypoints.cols(), 2);
  const double T = chosenHorizon(plan);
  EXPECT_GE(T, p.freeHorizon->min);
  EXPECT_LE(T, p.freeHorizon->max);
  EXPECT_EQ(plan.trajectory.points.back().t, T);
  EXPECT_TRUE(std::isfinite(plan.cost));
}

TEST(PlanningFreeHorizon, AConstraintNoHorizonMeetsIsReported) {
  // T10 holds its attitude, so a sun keep-out cone around its sensor's fixed direction
  // fails at every T: no plan, and the optimizer says none was feasible.
  cp::PlanningProblem p = freeHorizon(100.0);
  p.optimizer.maxIterations = 3;
  p.constraints.keepOut =
      cp::ConeConstraint{Vector3d::UnitZ(), 20.0 * std::numbers::pi / 180.0, Vector3d::UnitZ()};
  p.attitudeSpread = 1e-6;
  const cp::Plan plan = cp::plan(p);
  EXPECT_EQ(plan.status, cp::PlanStatus::NoFeasiblePlan);
  EXPECT_EQ(plan.optimizerStatus, cp::CrossEntropyStatus::NoFeasible);
  EXPECT_GT(plan.violation, 0.0);
  EXPECT_GE(chosenHorizon(plan), p.freeHorizon->min);
  EXPECT_LE(chosenHorizon(plan), p.freeHorizon->max);
}

TEST(PlanningFreeHorizon, BadRangesAreRejectedNamingTheField) {
  auto fieldOf = [](const cp::PlanningProblem& p) -> std::string {
    try {
      cp::plan(p);
    } catch (const cp::InvalidInput& e) {
      return e.field();
    }
    return "accepted";
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto with = [](cp::HorizonRange r, double guess) {
    cp::PlanningProblem p = freeHorizon(1.0);
    p.freeHorizon = r;
    p.generator.horizon = guess;
    return p;
  };
  EXPECT_EQ(fieldOf(with({-1.0, 400.0}, 150.0)), "horizon.min");
  EXPECT_EQ(fieldOf(with({nan, 400.0}, 150.0)), "horizon.min");
  EXPECT_EQ(fieldOf(with({500.0, 400.0}, 450.0)), "horizon.min");
  EXPECT_EQ(fieldOf(with({30.0, 0.0}, 150.0)), "horizon.max");
  EXPECT_EQ(fieldOf(with({30.0, std::numeric_limits<double>::infinity()}, 150.0)), "horizon.max");
  EXPECT_EQ(fieldOf(with({30.0, 400.0}, 500.0)), "horizon.duration");
  EXPECT_EQ(fieldOf(with({30.0, 400.0}, 20.0)), "horizon.duration");
  // No multiple of h = 0.5 s in [100.1, 100.4]: nothing the planner could choose.
  EXPECT_EQ(fieldOf(with({100.1, 100.4}, 100.2)), "horizon.max");
  try {
    cp::plan(with({100.1, 100.4}, 100.2));
  } catch (const cp::InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("control step"), std::string::npos) << e.what();
  }
}
