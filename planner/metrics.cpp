#include "planner/metrics.hpp"

#include <algorithm>
#include <cmath>

#include "planner/errors.hpp"

namespace cubeplan::planner {

Metrics computeMetrics(const TrajectoryGenerator& generator, const SampledTrajectory& traj) {
  Metrics out;
  const ThrusterLayout& layout = generator.layout();
  const auto& thrusters = layout.thrusters();
  const int nThr = static_cast<int>(thrusters.size());
  const double mass = generator.vehicle().mass;
  const double maxRate = layout.maxRate();
  const double maxTorque = layout.acs() ? layout.acs()->maxTorque : 0.0;
  const double tol = 1e-9;
  const auto n = static_cast<int>(traj.points.size());
  if (n == 0) {
    return out;
  }
  out.duration = traj.points.back().t - traj.points.front().t;
  // The previous sample's norms and thrust sum, for the trapezoidal rule.
  double forcePrev = 0.0, torquePrev = 0.0, thrustPrev = 0.0;
  for (int k = 0; k < n; ++k) {
    const TrajectoryPoint& p = traj.points[k];
    const double thrustSum = traj.commands.col(k).head(nThr).sum();
    const double force = p.wrench.force.norm(), torque = p.wrench.torque.norm();
    if (k > 0) {
      const double dt = p.t - traj.points[k - 1].t;
      out.deltaV += 0.5 * dt * (force + forcePrev) / mass;
      out.angularMomentumChange += 0.5 * dt * (torque + torquePrev);
      out.fuel += 0.5 * dt * (thrustSum + thrustPrev);
    }
    forcePrev = force;
    torquePrev = torque;
    thrustPrev = thrustSum;
    const double rate = p.state.w.norm();
    out.peakTorque = std::max(out.peakTorque, p.wrench.torque.cwiseAbs().maxCoeff());
    out.peakRate = std::max(out.peakRate, rate);
    out.peakSpeed = std::max(out.peakSpeed, p.state.v.norm());
    bool thrustBad = false;
    for (int i = 0; i < nThr; ++i) {
      const double u = traj.commands(i, k);
      out.peakThrust = std::max(out.peakThrust, u);
      if (u > thrusters[i].maxThrust * (1.0 + tol) ||
          (u > tol * thrusters[i].maxThrust && u < thrusters[i].minThrust * (1.0 - tol))) {
        thrustBad = true;
      }
    }
    out.thrustViolations += thrustBad ? 1 : 0;
    if (layout.acs() &&
        traj.commands.col(k).tail(3).cwiseAbs().maxCoeff() > maxTorque * (1.0 + tol)) {
      ++out.torqueViolations;
    }
    if (rate > maxRate * (1.0 + tol)) {
      ++out.rateViolations;
    }
    out.allocationFailures += traj.allocationOk[k] ? 0 : 1;
    out.singularSamples += p.singular ? 1 : 0;
  }
  return out;
}

void accumulate(Metrics& total, const Metrics& piece) {
  total.deltaV += piece.deltaV;
  total.angularMomentumChange += piece.angularMomentumChange;
  total.fuel += piece.fuel;
  total.duration += piece.duration;
  total.peakThrust = std::max(total.peakThrust, piece.peakThrust);
  total.peakTorque = std::max(total.peakTorque, piece.peakTorque);
  total.peakRate = std::max(total.peakRate, piece.peakRate);
  total.peakSpeed = std::max(total.peakSpeed, piece.peakSpeed);
  total.allocationFailures += piece.allocationFailures;
  total.thrustViolations += piece.thrustViolations;
  total.torqueViolations += piece.torqueViolations;
  total.rateViolations += piece.rateViolations;
  total.singularSamples += piece.singularSamples;
}

}  // namespace cubeplan::planner
