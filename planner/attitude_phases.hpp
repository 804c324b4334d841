#pragma once

#include <Eigen/Core>
#include <memory>

#include "planner/inversion.hpp"
#include "planner/planned_motion.hpp"
#include "planner/rotation_curve.hpp"

/// Attitude phases of a single-axis plan (docs/engine.md, "Attitude at the boundaries").
///
/// With one thrust axis the attitude during the thrust phase is dictated by the thrust
/// direction (Proposition 1), so the trajectory generator's own R(0), ω(0) and R(T), ω(T)
/// are not the start and goal attitude and rate. A single-axis plan is therefore three
/// phases, one after the other:
///  1. start slew, [0, t_s]: no thrust; the ACS turns the vehicle from the start attitude
///     and rate onto the thrust phase's first attitude and rate while it coasts under the
///     external force from the start position and velocity;
///  2. thrust phase, [t_s, t_s + T]: the spline motion of TrajectoryGenerator, whose
///     boundary conditions are the coasted start state and the goal state coasted back
///     over t_e (thrustBoundary());
///  3. end slew, [t_s + T, t_s + T + t_e]: no thrust; the ACS turns the vehicle onto the
///     goal attitude (when the goal gives one; otherwise onto the attitude where a
///     uniform deceleration from the arrival rate ends) and the goal rate while it coasts
///     onto the goal position and velocity.
/// Each slew is the attitude curve (34) without waypoints (one cubic in exponential
/// coordinates matching attitude and rate at both ends), so attitude and rate are
/// continuous over the whole plan and the torque is exact: J ω̇ + ω × Jω − τ_ext.
/// The translation of a coast is exact where the external force is affine in (x, ẋ) (HCW,
/// constant gravity, none): the coast is the matrix exponential of the linear system. In
/// the polyhedron's field the coast is integrated by RK4 at an eighth of the control step.
/// t_s = t_e = the smallest whole number of control steps at least as long as a
/// rest-to-rest half turn about the axis of largest inertia by that cubic at half the
/// ACS torque bound, √(6π J_max / (τ_max / 2)) (34 s for the Table 1 vehicle and ACS);
/// t_e is shortened where the external force at the goal would make the end coast come
/// from more than 5 mm away (under constant gravity g: t_e ≤ √(2 · 5 mm / g), 10 s at
/// 1e-4 m/s²), so that a goal close above a surface stays reachable.
/// Fully actuated layouts follow the start and goal attitudes themselves: no phases.
namespace cubeplan::planner {

/// The two slews of one plan (fitted per sample; storage reused).
struct PhaseCurves {
  RotationCurve start;  ///< over [0, t_s]
  RotationCurve end;    ///< over [0, t_e], local time
};

/// Model of the phases of one problem. Immutable after construction; its const member
/// functions are safe to call concurrently.
class AttitudePhases {
 public:
  /// `boundary` is the problem's own (start state, goal); `goalAttitudeFree`: the goal
  /// gives no attitude. InvalidInput as TrajectoryGenerator's constructor.
  AttitudePhases(const Vehicle& vehicle, const Environment& environment,
                 const ThrusterLayout& layout, const BoundaryConditions& boundary,
                 bool goalAttitudeFree, double controlStep);

  bool active() const { return startDuration_ > 0.0; }
  double startDuration() const { return startDuration_; }
  double endDuration() const { return endDuration_; }
  const BoundaryConditions& boundary() const { return boundary_; }
  bool goalAttitudeFree() const { return goalAttitudeFree_; }
  /// Boundary conditions of the thrust phase (equal to boundary() without phases).
  const BoundaryConditions& thrustBoundary() const { return thrust_; }

  /// Fits both slews to the thrust phase's first and last points (its R, ω at 0 and T).
  void fit(const TrajectoryPoint& first, const TrajectoryPoint& last, PhaseCurves& out) const;

  /// State and control at time t ∈ [0, t_s] of the start slew, or at local time
  /// τ ∈ [0, t_e] of the end slew (p.t is set to t or τ).
  TrajectoryPoint startAt(const PhaseCurves& curves, double t) const;
  TrajectoryPoint endAt(const PhaseCurves& curves, double tau) const;
  /// The control torque alone at local time τ of a slew (no translation needed).
  Eigen::Vector3d slewTorque(const RotationCurve& curve, double tau) const;

  /// The slews sampled at the control step, both ends included (start: t = 0 … t_s,
  /// end: τ = 0 … t_e, local times), with their commands. Reuses storage. `stride` > 1
  /// takes every stride-th sample and the last one (a subset of the full grid, the same
  /// values).
  void sampleStart(const PhaseCurves& curves, SampledTrajectory& out, int stride = 1) const;
  void sampleEnd(const PhaseCurves& curves, SampledTrajectory& out, int stride = 1) const;

 private:
  TrajectoryPoint slewPoint(const RotationCurve& curve, double tau, const Eigen::Vector3d& x,
                            const Eigen::Vector3d& v, const Eigen::Vector3d& a) const;
  void coastAt(double t, bool end, Eigen::Vector3d& x, Eigen::Vector3d& v,
               Eigen::Vector3d& a) const;
  Eigen::Vector3d coastAcceleration(const Eigen::Matrix<double, 7, 1>& s) const;
  Eigen::Matrix<double, 7, 1> integrateCoast(const Eigen::Matrix<double, 7, 1>& s, double dt) const;
  void sampleSlew(const RotationCurve& curve, bool end, SampledTrajectory& out, int stride) const;

  Vehicle vehicle_;
  Environment environment_;
  ThrusterLayout layout_;
  BoundaryConditions boundary_;
  BoundaryConditions thrust_;
  bool goalAttitudeFree_ = true;
  double step_ = 0.5;
  double startDuration_ = 0.0;
  double endDuration_ = 0.0;
  Eigen::Vector3d axis_ = Eigen::Vector3d::UnitZ();
  Eigen::Matrix<double, 7, 7> generator_ = Eigen::Matrix<double, 7, 7>::Zero();  // ṡ = M s
  // Coast states (x, v, 1) at the sample times of either phase (t_k = k h).
  std::vector<Eigen::Matrix<double, 7, 1>> startCoast_, endCoast_;
};

/// The plan as one motion over [0, t_s + T + t_e]: start slew, the spline motion of
/// `generator` shifted by t_s, end slew (PlannedMotion's contract).
std::shared_ptr<const PlannedMotion> makePhasedMotion(
    std::shared_ptr<const TrajectoryGenerator> generator, const Motion& motion,
    std::shared_ptr<const AttitudePhases> phases, const PhaseCurves& curves);

}  // namespace cubeplan::planner
