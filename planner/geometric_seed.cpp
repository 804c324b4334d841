#include "planner/geometric_seed.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <mutex>
#include <random>
#include <string>

#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/SE3StateSpace.h>
#include <ompl/datastructures/NearestNeighborsGNATNoThreadSafety.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>

#include "planner/errors.hpp"
#include "planner/gaussian_mixture.hpp"

namespace cubeplan::planner {

namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;
using Eigen::Matrix3d;
using Eigen::Vector3d;

/// Spacing of the validity checks along an edge, in the planner's metric (m of point
/// travel); poses are checked with the vehicle grown by half of it.
constexpr double kCheckSpacing = 0.01;

void silenceOmpl() {
  static std::once_flag once;
  std::call_once(once, [] { ompl::msg::noOutputHandler(); });
}

using SE3State = ob::SE3StateSpace::StateType;

Vector3d positionOf(const ob::State* s) {
  const auto* t = s->as<SE3State>();
  return {t->getX(), t->getY(), t->getZ()};
}

Eigen::Quaterniond rotationOf(const ob::State* s) {
  const auto& q = s->as<SE3State>()->rotation();
  return Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized();
}

void setState(ob::State* s, const Vector3d& x, const Eigen::Quaterniond& q) {
  auto* t = s->as<SE3State>();
  t->setXYZ(x.x(), x.y(), x.z());
  t->rotation().w = q.w();
  t->rotation().x = q.x();
  t->rotation().y = q.y();
  t->rotation().z = q.z();
}

/// Every state RRT* draws: uniform in the box (and uniform on SO(3), Shoemake's method),
/// or the goal with probability goalBias, from one generator seeded by the caller.
class SeededSampler final : public ob::StateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, const GeometricSeedOptions& o, const Vector3d& goalX,
                const Eigen::Quaterniond& goalQ)
      : ob::StateSampler(space),
        lower_(o.lower),
        upper_(o.upper),
        goalBias_(o.goalBias),
        goalX_(goalX),
        goalQ_(goalQ),
        rng_(o.seed) {}

  void sampleUniform(ob::State* state) override {
    if (variates::uniform01(rng_) < goalBias_) {
      setState(state, goalX_, goalQ_);
      return;
    }
    Vector3d x;
    for (int i = 0; i < 3; ++i) {
      x[i] = lower_[i] + (upper_[i] - lower_[i]) * variates::uniform01(rng_);
    }
    const double u1 = variates::uniform01(rng_), u2 = variates::uniform01(rng_),
                 u3 = variates::uniform01(rng_);
    const double twoPi = 2.0 * std::acos(-1.0);
    const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
    setState(state, x,
             Eigen::Quaterniond(b * std::cos(twoPi * u3), a * std::sin(twoPi * u2),
                                a * std::cos(twoPi * u2), b * std::sin(twoPi * u3)));
  }
  // RRT* draws only uniform samples; the others are part of the interface.
  void sampleUniformNear(ob::State* state, const ob::State* near, double distance) override {
    Eigen::Vector3d d;
    variates::standardNormal(rng_, d);
    const Vector3d x = positionOf(near) + distance * variates::uniform01(rng_) * d.normalized();
    setState(state, x.cwiseMax(lower_).cwiseMin(upper_), rotationOf(near));
  }
  void sampleGaussian(ob::State* state, const ob::State* mean, double stdDev) override {
    Eigen::Vector3d d;
    variates::standardNormal(rng_, d);
    const Vector3d x = positionOf(mean) + stdDev * d;
    setState(state, x.cwiseMax(lower_).cwiseMin(upper_), rotationOf(mean));
  }

 private:
  Vector3d lower_, upper_;
  double goalBias_;
  Vector3d goalX_;
  Eigen::Quaterniond goalQ_;
  std::mt19937_64 rng_;
};

}  // namespace

std::optional<GeometricPath> planGeometricPath(const CollisionQuery& world, const Matrix3d& startR,
                                               const Vector3d& startX, const Matrix3d& goalR,
                                               const Vector3d& goalX, const GeometricSeedOptions& o,
                                               std::stop_token stop) {
  if (o.iterations < 1) {
    throw InvalidInput("planner.seeding_iterations",
                       "must be at least 1, got " + std::to_string(o.iterations));
  }
  requireNonNegative(o.clearance, "constraints.clearance");
  requireNonNegative(o.margin, "planner.seeding");
  if (!(o.lower.array() < o.upper.array()).all() || !o.lower.allFinite() || !o.upper.allFinite()) {
    throw InvalidInput("planner.seeding", "the sampled workspace box is empty");
  }
  if (!(o.goalBias >= 0.0 && o.goalBias < 1.0)) {
    throw InvalidInput("planner.seeding", "the goal bias must lie in [0, 1)");
  }
  silenceOmpl();
  const double r = world.boundingRadius();
  const double base = o.clearance + 0.5 * kCheckSpacing;
  // What the start and the goal leave to spare.
  const double spare =
      std::min(world.clearance(startR, startX), world.clearance(goalR, goalX)) - base;
  if (!(spare > 0.0)) {
    return std::nullopt;
  }
  const double grow = base + std::min(o.margin, 0.9 * spare);

  ob::RealVectorBounds bounds(3);
  for (int i = 0; i < 3; ++i) {
    bounds.setLow(static_cast<unsigned>(i), o.lower[i]);
    bounds.setHigh(static_cast<unsigned>(i), o.upper[i]);
  }
  auto space = std::make_shared<ob::SE3StateSpace>();
  space->setBounds(bounds);
  // SO(3)'s distance is half the rotation angle θ; a point at most r from the body origin
  // moves at most rθ when the body turns by θ: weight 2r, so the metric bounds the travel
  // of every vehicle point (with ‖Δx‖ for the translation).
  space->setSubspaceWeight(1, 2.0 * r);
  const Eigen::Quaterniond goalQ(goalR);
  const Eigen::Quaterniond startQ(startR);
  space->setStateSamplerAllocator([o, goalX, goalQ](const ob::StateSpace* sp) {
    return std::make_shared<SeededSampler>(sp, o, goalX, goalQ);
  });
  space->setup();
  space->setLongestValidSegmentFraction(kCheckSpacing / space->getMaximumExtent());

  auto si = std::make_shared<ob::SpaceInformation>(space);
  const CollisionQuery* w = &world;
  si->setStateValidityChecker([w, grow](const ob::State* s) {
    return !w->intersects(rotationOf(s).toRotationMatrix(), positionOf(s), grow);
  });
  si->setup();

  ob::ScopedState<> start(space), goal(space);
  setState(start.get(), startX, startQ);
  setState(goal.get(), goalX, goalQ);
  if (!si->isValid(start.get()) || !si->isValid(goal.get())) {
    return std::nullopt;
  }
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  pdef->setStartAndGoalStates(start, goal, 1e-9);
  pdef->setOptimizationObjective(std::make_shared<ob::PathLengthOptimizationObjective>(si));

  auto rrt = std::make_shared<og::RRTstar>(si);
  rrt->setGoalBias(0.0);  // done by SeededSampler (RRT*'s own draw uses OMPL's generator)
  rrt->setNearestNeighbors<ompl::NearestNeighborsGNATNoThreadSafety>();
  rrt->setProblemDefinition(pdef);
  rrt->setup();
  int calls = 0;
  const int budget = o.iterations;
  // RRT* evaluates the condition once per iteration, on this thread.
  const ob::PlannerTerminationCondition ptc(
      [&calls, budget, &stop] { return ++calls > budget || stop.stop_requested(); });
  rrt->solve(ptc);
  if (stop.stop_requested() || !pdef->hasExactSolution()) {
    return std::nullopt;
  }
  auto& path = *pdef->getSolutionPath()->as<og::PathGeometric>();
  // Greedy shortcuts, deterministic (OMPL's PathSimplifier draws from its own generator):
  // from each kept vertex, straight on to the farthest later vertex it sees.
  const std::vector<ob::State*>& states = path.getStates();
  std::vector<const ob::State*> kept{states.front()};
  for (std::size_t i = 0; i + 1 < states.size();) {
    std::size_t j = states.size() - 1;
    while (j > i + 1 && !si->checkMotion(states[i], states[j])) {
      --j;
    }
    kept.push_back(states[j]);
    i = j;
  }
  GeometricPath out;
  for (std::size_t i = 0; i < kept.size(); ++i) {
    const ob::State* s = kept[i];
    out.positions.push_back(positionOf(s));
    out.attitudes.push_back(rotationOf(s).toRotationMatrix());
    if (i > 0) {
      out.length += space->distance(kept[i - 1], s);
    }
  }
  return out;
}

}  // namespace cubeplan::planner
