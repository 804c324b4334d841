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

/// Result of time rescaling.
struct RescaleResult {
  double horizon = 0.0;   ///< the smallest horizon found for which every bound holds
  bool feasible = false;  ///< false: no horizon in [minHorizon, maxHorizon] satisfies them
  int evaluations = 0;
  Metrics metrics;  ///< at `horizon`
};

/// Time rescaling (§III): the smallest horizon T in [minHorizon, maxHorizon] for which
/// thrust, torque and rate bounds hold along the trajectory through the given waypoints
/// (same waypoints, knots at iT/(m+1)). Brackets from `options.horizon` (growing by ×1.5
/// until feasible, or shrinking while feasible) and then bisects to a relative tolerance
/// `tolerance`. Assumes feasibility is monotone in T near the boundary, which holds for
/// the bounds' scaling (thrust ∝ T⁻², rate ∝ T⁻¹) whenever the external forces are small.
RescaleResult smallestFeasibleHorizon(const Vehicle& vehicle, const Environment& environment,
                                      const ThrusterLayout& layout,
                                      const BoundaryConditions& boundary, GeneratorOptions options,
                                      const Eigen::Ref<const Eigen::Matrix3Xd>& positions,
                                      const std::vector<Eigen::Matrix3d>& attitudes,
                                      double minHorizon, double maxHorizon,
                                      double tolerance = 1e-3);

}  // namespace cubeplan::planner
