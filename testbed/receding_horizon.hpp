#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "planner/planar.hpp"
#include "planner/planning.hpp"
#include "scene/scenario.hpp"
#include "testbed/minimum_thrust_modulator.hpp"
#include "testbed/puck_sim.hpp"

/// Real-time re-planning on the air table (paper §VII: a new plan every 50 ms, flown with no
/// tracking controller) and the closed loop against the simulated puck.
namespace cubeplan::testbed {

/// The open-loop plan the closed loop starts from is infeasible.
class NoFeasiblePlan : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RecedingHorizonSettings {
  double period = 0.05;  ///< s: one re-plan and one fan command per period (20 Hz)
  int samples = 24;      ///< cross-entropy samples per cycle
  int iterations = 2;    ///< cross-entropy iterations per cycle
  /// Wall-time budget per cycle, s (anytime: the best feasible plan found by then). Used only
  /// when `lockStep` is false; in lock step the budget is samples × iterations, so a run is a
  /// function of its inputs alone.
  double deadline = 0.008;
  bool lockStep = true;
  /// s: the remaining horizon never falls below this; once there, the goal time slides with
  /// the clock (the last approach is re-planned like the rest instead of shrinking to 0).
  double minimumHorizon = 2.0;
  double controlStep = 0.5;     ///< s: sample spacing of the per-cycle feasibility checks
  double positionSigma = 0.01;  ///< m: spread of the warm start's waypoints
  double angleSigma = 0.03;     ///< rad
  /// InvalidInput naming "testbed.period", "testbed.samples", "testbed.iterations",
  /// "testbed.deadline", "testbed.minimum_horizon", "testbed.control_step",
  /// "testbed.position_sigma", "testbed.angle_sigma".
  void validate() const;
};

/// What one cycle did.
struct CycleReport {
  double t = 0.0;              ///< clock time of the cycle, s
  bool feasible = false;       ///< a feasible plan from the estimate was found this cycle
  double replanSeconds = 0.0;  ///< wall time of the re-plan
};

/// Receding-horizon planner: every cycle, re-plans the planar problem from the estimated
/// state over the remaining horizon (never below minimumHorizon), warm-started from the
/// previous plan shifted in time (its waypoints at the new knot times, a tight Gaussian
/// around them), with a small cross-entropy budget on one thread; the warm start itself
/// competes, so a cycle never returns a plan worse than the shifted old one. When no
/// feasible plan is found (or the estimate is rejected, e.g. touching an obstacle), the
/// previous plan is kept. The command for the next period is the exact mean body wrench of
/// the plan over that period, allocated to the fans (zero-order hold at 20 Hz), then
/// modulated for the fans' minimum thrust (MinimumThrustModulator): a command below a fan's
/// minimum is accumulated as impulse and fired as one period at the minimum once half a
/// period's worth has built up (first order sigma–delta), so every fan delivers its
/// commanded impulse to within one minimum impulse bit instead of dropping it (the
/// simulator, like the hardware, gives no thrust below the minimum).
///
/// Final approach: once less than minimumHorizon remains, the horizon stays at
/// minimumHorizon and the goal moves on with the goal velocity (goal + v_g (t + H − T)):
/// a docking approach keeps its contact speed instead of creeping towards the contact.
///
/// Not thread safe: one owner drives it (the deadline timer is internal).
class RecedingHorizonPlanner {
 public:
  /// `problem` must be planar (planner::validatePlanar); its optimizer settings make the
  /// first, open-loop plan (planned here); the cycles use `settings`. Throws InvalidInput,
  /// or NoFeasiblePlan when the open-loop plan is infeasible.
  RecedingHorizonPlanner(planner::PlanningProblem problem, RecedingHorizonSettings settings);

  const planner::Plan& openLoopPlan() const { return openLoop_; }
  /// The plan in force and the clock time it starts at.
  const planner::PlannedMotion& current() const { return *current_; }
  double currentStart() const { return currentStart_; }

  /// One cycle at clock time t (s since the open-loop plan's start) from the estimated
  /// state: re-plans and returns the fan commands (N, one per thruster) for [t, t + period].
  std::vector<double> cycle(double t, const planner::State& estimate,
                            CycleReport* report = nullptr);

  /// The fan commands of the plan in force for [t, t + period] (no re-plan).
  std::vector<double> commandAt(double t) const;

 private:
  planner::PlanningProblem problem_;
  RecedingHorizonSettings settings_;
  planner::Plan openLoop_;
  std::shared_ptr<const planner::PlannedMotion> current_;
  double currentStart_ = 0.0;
  std::uint64_t cycles_ = 0;
  MinimumThrustModulator modulator_{{}, {}, 1.0};  // the fans' minimum thrust
};

/// Velocity and pose estimate from noisy pose samples: a Kalman filter per axis (x, y, θ)
/// on (position, rate), driven by the acceleration the commanded fans produce (the same fan
/// model as the simulator: setpoint rules and first-order lag, no noise).
class PlanarEstimator {
 public:
  /// accelerationSigma: m/s² (and the angular one rad/s²) of the white process noise that
  /// covers thrust noise and model error.
  PlanarEstimator(const PuckConfig& model, double positionSigma, double angleSigma,
                  double accelerationSigma = 1e-4, double angularSigma = 1e-3);
  /// Starts at a measured pose, at rest.
  void reset(const PoseSample& first);
  /// Propagates by dt under `command` (held).
  void predict(double dt, std::span<const double> command);
  void update(const PoseSample& z);
  const PuckState& state() const { return x_; }

 private:
  PuckConfig model_;
  PuckState x_;
  std::vector<double> fans_;  // modelled applied thrust
  Eigen::Matrix2d P_[3];
  double sigmaZ_[3];
  double sigmaA_[3];
};

/// The engine state of a planar pose (table frame ↔ engine frame, see puck_sim.hpp).
planner::State engineState(const PuckState& s, double z);

/// One telemetry row: the simulator's true state and each fan's applied thrust.
struct TelemetryRow {
  double t = 0.0;
  PuckState state;
  std::vector<double> thrusts;
};

struct ClosedLoopOptions {
  std::uint64_t seed = 1;       ///< offsets, thrust and pose noise, planner seeds
  double offsetPosition = 0.0;  ///< m: start x and y offset drawn uniformly in ±this
  double offsetDegrees = 0.0;   ///< deg: start θ offset drawn uniformly in ±this
  RecedingHorizonSettings settings;
  double positionNoise = 0.001;  ///< σ of the reported x, y, m
  double attitudeNoise = 0.005;  ///< σ of the reported θ, rad
  double thrustNoise = 1e-4;     ///< σ of a running fan's thrust, N
  double settleTime = 15.0;      ///< s after the horizon to keep flying (no dock target)
};

struct ClosedLoopResult {
  std::vector<std::string> fanNames;
  std::vector<TelemetryRow> telemetry;  ///< at every command (20 Hz) and at the end
  bool docked = false;                  ///< contact with the dock target
  double finalPositionError = 0.0;      ///< m, at contact or at the end
  double finalAttitudeError = 0.0;      ///< rad
  double contactSpeed = 0.0;            ///< m/s: at contact (dock), else at the end
  int collisions = 0;                   ///< contacts with a wall or a non-dock obstacle
  int cycles = 0;
  double feasibleFraction = 0.0;
  std::vector<double> replanSeconds;  ///< per cycle (wall time)
  double deltaV = 0.0;                ///< ∫‖applied force‖/m dt, m/s
  double openLoopDeltaV = 0.0;        ///< of the open-loop plan from the measured start
};

/// Runs the scenario (which must have "air_table") in closed loop: the puck starts at the
/// scenario's start plus the seeded offsets, at rest; every period the estimator takes a
/// pose sample, the re-planner a cycle, the simulator the fan commands (checked for contact
/// every 5 ms). Ends at contact with the dock target, or at T + settleTime. Throws
/// planner::InvalidInput for bad options or scenario, NoFeasiblePlan when the open-loop
/// plan fails. Deterministic in lock step: the same options give the same telemetry.
ClosedLoopResult runClosedLoop(const scene::Scenario& scenario, const ClosedLoopOptions& options);

/// telemetry.csv: `t,x,y,theta,vx,vy,omega,<fan names…>` (N), one row per TelemetryRow.
std::string telemetryCsv(const ClosedLoopResult& result);
/// summary.json: final_position_error_m, final_attitude_error_deg, contact_speed_mps,
/// collisions, cycles, feasible_fraction, replan_ms_p50, replan_ms_p99, replan_ms_max, plus
/// docked, delta_v_mps, open_loop_delta_v_mps.
std::string summaryJson(const ClosedLoopResult& result);

}  // namespace cubeplan::testbed
