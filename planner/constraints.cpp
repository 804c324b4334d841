#include "planner/constraints.hpp"

#include <algorithm>
#include <cmath>

namespace cubeplan::planner {

AccelerationBounds accelerationBounds(const Vehicle& v, const ThrusterLayout& layout,
                                      double maxRate) {
  AccelerationBounds b;
  double torque = 0.0;
  for (const Thruster& t : layout.thrusters()) {
    b.linear += t.maxThrust / v.mass;
    torque += t.position.cross(t.direction).norm() * t.maxThrust;
  }
  if (layout.acs()) {
    torque += std::sqrt(3.0) * layout.acs()->maxTorque;
  }
  const double jMin = v.inertia.minCoeff();
  const double jMax = v.inertia.maxCoeff();
  const double gyro = std::isfinite(maxRate) ? jMax * maxRate * maxRate : 0.0;
  b.angular = (torque + gyro) / jMin;
  return b;
}

ConstraintScorer::ConstraintScorer(const PlanningProblem& problem, Attitude attitude)
    : problem_(problem),
      attitude_(attitude),
      maxRate_(std::min(problem.constraints.maxRate, problem.layout.maxRate())),
      accel_(accelerationBounds(problem.vehicle, problem.layout, maxRate_)) {
  if (attitude_ == Attitude::Unknown) {
    sphereMargin_ = std::max(0.0, (problem.collision ? problem.collision->boundingRadius() : 0.0) -
                                      0.5 * problem.vehicle.size.minCoeff());
  }
}

void ConstraintScorer::add(const State& s, ConstraintTally& t) const {
  const PlanningConstraints& c = problem_.constraints;
  const double w = s.w.norm();
  if (w > maxRate_) {
    ++t.rate;
    t.rateExcess = std::max(t.rateExcess, w / maxRate_ - 1.0);
  }
  const double v = s.v.norm();
  if (v > c.maxSpeed) {
    ++t.speed;
    t.speedExcess = std::max(t.speedExcess, v / c.maxSpeed - 1.0);
  }
  if (attitude_ == Attitude::Unknown) {
    return;
  }
  if (c.fieldOfView) {
    const double g =
        c.fieldOfView->axis.dot(s.R * c.fieldOfView->sensor) - std::cos(c.fieldOfView->halfAngle);
    if (g < 0.0) {
      ++t.cone;
      t.coneExcess = std::max(t.coneExcess, -g);
    }
  }
  if (c.keepOut) {
    const double g = std::cos(c.keepOut->halfAngle) - c.keepOut->axis.dot(s.R * c.keepOut->sensor);
    if (g < 0.0) {
      ++t.cone;
      t.coneExcess = std::max(t.coneExcess, -g);
    }
  }
}

double ConstraintScorer::violation(const ConstraintTally& t, double n) {
  return (t.rate + t.speed + t.cone) / n + t.rateExcess + t.speedExcess + t.coneExcess;
}

double ConstraintScorer::violation(const Metrics& m, double n) {
  return (m.allocationFailures + m.thrustViolations + m.torqueViolations + m.singularSamples) / n;
}

double ConstraintScorer::sweepAcceleration(const State& front, double peakSpeed) const {
  const Environment& env = problem_.environment;
  const double mass = problem_.vehicle.mass;
  double external = 0.0;
  if (env.model == Environment::Model::None) {
    external = env.tilt.norm();
    if (env.viscousFriction != 0.0) {
      external += env.viscousFriction * peakSpeed;
    }
  } else {
    external = 2.0 * env.force(front.x, front.v, mass).norm() / mass;
  }
  return accel_.linear + external + 1e-6;
}

int ConstraintScorer::collisions(const SampledTrajectory& trajectory,
                                 double maxLinearAcceleration) const {
  if (!problem_.collision) {
    return 0;
  }
  return countCollisions(*problem_.collision, trajectory,
                         problem_.constraints.clearance + sphereMargin_, maxLinearAcceleration,
                         attitude_ == Attitude::Known ? accel_.angular : 0.0);
}

namespace {

// How far any vehicle point can move in time s from a state moving at (v, ω): s(‖v‖ +
// ‖ω‖r) + s²/2 (a_max + ω̇_max r), r the rotation radius.
double sweepRadius(const State& state, double s, double r, double aMax, double alphaMax) {
  return s * (state.v.norm() + state.w.norm() * r) + 0.5 * s * s * (aMax + alphaMax * r);
}

}  // namespace

double ConstraintScorer::sampleGrowth(const TrajectoryPoint& p, double halfGap,
                                      double maxLinearAcceleration) const {
  const double alphaMax = attitude_ == Attitude::Known ? accel_.angular : 0.0;
  return problem_.constraints.clearance + sphereMargin_ +
         sweepRadius(p.state, halfGap, problem_.collision->rotationRadius(), maxLinearAcceleration,
                     alphaMax);
}

bool ConstraintScorer::sampleCollides(const TrajectoryPoint& p, double halfGap,
                                      double maxLinearAcceleration) const {
  return problem_.collision->intersects(p.state.R, p.state.x,
                                        sampleGrowth(p, halfGap, maxLinearAcceleration));
}

double ConstraintScorer::sampleMargin(const TrajectoryPoint& p, double halfGap,
                                      double maxLinearAcceleration, double cap) const {
  const double growth = sampleGrowth(p, halfGap, maxLinearAcceleration);
  return problem_.collision->contactMargin(p.state.R, p.state.x, growth + cap) - growth;
}

int countCollisions(const CollisionQuery& world, const SampledTrajectory& traj, double clearance,
                    double aMax, double alphaMax) {
  const double r = world.rotationRadius();
  const auto n = static_cast<int>(traj.points.size());
  int hits = 0;
  // Sweep radius of a block [k0, k1] tested at its middle sample c: every vehicle point
  // stays within s(‖v_c‖ + ‖ω_c‖r) + s²/2 (a_max + ω̇_max r) of its place at t_c, with
  // s = the longest time from t_c to the block's ends (plus half a sample gap at either
  // end, which the neighbouring blocks do not cover).
  auto test = [&](auto&& self, int k0, int k1) -> void {
    const int c = (k0 + k1) / 2;
    const TrajectoryPoint& p = traj.points[c];
    const double before = k0 > 0 ? 0.5 * (traj.points[k0].t - traj.points[k0 - 1].t) : 0.0;
    const double after = k1 < n - 1 ? 0.5 * (traj.points[k1 + 1].t - traj.points[k1].t) : 0.0;
    const double s = std::max(p.t - traj.points[k0].t + before, traj.points[k1].t - p.t + after);
    const double sweep = sweepRadius(p.state, s, r, aMax, alphaMax);
    if (!world.intersects(p.state.R, p.state.x, clearance + sweep)) {
      return;
    }
    if (k0 == k1) {
      ++hits;
      return;
    }
    self(self, k0, c);
    self(self, c + 1, k1);
  };
  // Pairs of samples first: the vehicle mostly flies within a sweep of the obstacles
  // (docking, crater floors), where a larger block's test fails and its halvings repeat
  // the work. The leaves, hence the hits, do not depend on it (docs/engine.md, "Collision
  // sweep", gives the instruction counts for blocks of 1, 2, 4 and 8), but the screen's
  // test (sampleCollides) relies on pairs.
  for (int k0 = 0; k0 < n; k0 += kCollisionBlock) {
    test(test, k0, std::min(n - 1, k0 + kCollisionBlock - 1));
  }
  return hits;
}
}  // namespace cubeplan::planner
