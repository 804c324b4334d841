#pragma once

#include "planner/inversion.hpp"

namespace cubeplan::planner {

/// Figures of merit and bound checks of a sampled control history (trapezoidal rule
/// over the samples).
struct Metrics {
  double deltaV = 0.0;                 ///< ∫‖f‖/m dt, m/s (control force only)
  double angularMomentumChange = 0.0;  ///< ∫‖τ‖ dt, N·m·s (control torque)
  double fuel = 0.0;                   ///< ∫ Σ thruster commands dt, N·s (total impulse)
  double duration = 0.0;               ///< s
  double peakThrust = 0.0;             ///< largest single-thruster command, N
  double peakTorque = 0.0;             ///< largest |τ_i| of the control torque, N·m
  double peakRate = 0.0;               ///< largest ‖ω‖, rad/s
  double peakSpeed = 0.0;              ///< largest ‖ẋ‖, m/s
  int allocationFailures = 0;          ///< samples whose wrench no command within bounds produces
  int thrustViolations = 0;            ///< samples with a thruster above its maximum, or firing
                                       ///< below its minimum thrust
  int torqueViolations = 0;            ///< samples with an ACS torque above its bound
  int rateViolations = 0;              ///< samples with ‖ω‖ above the rate bound
  int singularSamples = 0;             ///< samples where the thrust axis could not be aligned

  bool withinBounds() const {
    return allocationFailures == 0 && thrustViolations == 0 && torqueViolations == 0 &&
           rateViolations == 0 && singularSamples == 0;
  }
};

Metrics computeMetrics(const TrajectoryGenerator& generator, const SampledTrajectory& trajectory);

/// Adds the metrics of the next piece of a plan to `total`: integrals, durations and
/// counts add up, peaks are the larger.
void accumulate(Metrics& total, const Metrics& piece);

}  // namespace cubeplan::planner
