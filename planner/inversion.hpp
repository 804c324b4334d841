#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "planner/dynamics.hpp"
#include "planner/environment.hpp"
#include "planner/rotation_curve.hpp"
#include "planner/spline.hpp"
#include "planner/thrusters.hpp"
#include "planner/vehicle.hpp"

/// Trajectory generation (§III–IV): waypoints → splines → exact controls.
///
/// Two inversions, chosen from the thruster layout's actuation mode:
/// - SingleAxis (ACS+Z, ACS±X, any ACS + thrusters along one body axis e through the
///   centre of mass): Proposition 1. The position curve is C³ (cubic + quartics). With
///   α = m ẍ − f_ext and n = α/‖α‖, the attitude is R = Q R_d, where R_d is the desired
///   attitude curve through the waypoint rotations and Q is the smallest rotation that
///   takes the body axis R_d e onto s·n (s = +1, or −1 on the flipped branch, which
///   needs a negative thrust and so is admissible only for bidirectional layouts).
///   R_d exp(ρ) with ρ = β R_dᵀb/‖b‖, β = arccos(...) is the same rotation written in the
///   paper's form. The branch never changes where it would make the attitude jump. A
///   single-sense layout (ACS+Z) always uses s = +1. A bidirectional layout (ACS±X)
///   starts on `GeneratorOptions::branch` (Auto: the branch with the smaller ∫‖τ‖dt, the
///   paper's pointwise argmin made continuous) and switches branch exactly where the
///   thrust direction reverses (‖α‖ through its minimum between two samples), which keeps
///   s·n, and so the attitude, continuous while the thrust changes sign. When ‖α‖ falls
///   below `coastThreshold` the thrust axis is held at its last value.
///   ω and ω̇ are exact: Q's angular velocity and acceleration are differentiated
///   analytically (in quaternion form) from α, α̇, α̈ (which need x up to its 4th
///   derivative) and R_d, ω_d, ω̇_d.
/// - FullyActuated (T10, generic layouts that positively span R⁶): the C² cubic position
///   curve and the attitude curve are followed exactly; the body wrench
///   [ω×Jω + Jω̇ − τ_ext ; Rᵀ(mẍ − f_ext)] (eq. 23 with the mass restored) is allocated
///   to the actuators within their bounds by ThrusterLayout::allocate.
///
/// Attitude boundary conditions: the fully actuated plan starts at the start attitude
/// and rate and ends at the goal attitude and rate. For SingleAxis layouts the attitude
/// is dictated by the thrust direction: the desired curve R_d runs from the start to the
/// goal attitude, and the plan's own R(0), ω(0) (reported in the first sample) is the
/// attitude the ACS must hold when the plan starts.
namespace cubeplan::planner {

/// Start and goal of a motion.
struct BoundaryConditions {
  State start;  ///< pose, velocity, body rate
  Eigen::Vector3d goalPosition = Eigen::Vector3d::Zero();
  Eigen::Vector3d goalVelocity = Eigen::Vector3d::Zero();
  Eigen::Matrix3d goalAttitude = Eigen::Matrix3d::Identity();
  Eigen::Vector3d goalRate = Eigen::Vector3d::Zero();

  void validate() const;  ///< InvalidInput naming "start.*" / "goal.*"
};

enum class Branch { Auto, Positive, Negative };

struct GeneratorOptions {
  double horizon = 300.0;    ///< T, s
  int waypoints = 4;         ///< m ≥ 0
  double controlStep = 0.5;  ///< h, s: spacing of the sampled controls
  Branch branch = Branch::Auto;
  double coastThreshold = 1e-9;  ///< N: below this ‖α‖ the thrust axis is held

  void validate() const;  ///< InvalidInput naming "horizon", "waypoints", "control_step"
};

/// One instant of a planned motion.
struct TrajectoryPoint {
  double t = 0.0;
  State state;
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  ///< ẍ, frame axes
  Eigen::Vector3d omegaDot = Eigen::Vector3d::Zero();      ///< ω̇, body axes
  Wrench wrench;                                           ///< control torque/force, body
  Eigen::Vector3d thrustAxis = Eigen::Vector3d::UnitZ();   ///< frame direction n (SingleAxis)
  /// The thrust axis is half a turn from the desired body axis (within 1.5 mrad): there is
  /// no smallest rotation between them, and the attitude is the half turn about an axis
  /// perpendicular to both (a rotation, with the thrust axis within 1.5 mrad of n), and the
  /// body rate not meaningful. A plan with such a sample is infeasible.
  bool singular = false;
};

/// A sampled plan: states, controls, and each actuator's command, at t_k = k h
/// (the last sample is at T exactly).
struct SampledTrajectory {
  std::vector<TrajectoryPoint> points;
  Eigen::MatrixXd commands;        ///< actuators × samples (ThrusterLayout order)
  std::vector<char> allocationOk;  ///< per sample: the wrench was allocated within bounds
  int branch = +1;                 ///< SingleAxis initial branch (+1 or −1)
  bool singular = false;           ///< some sample was singular
  bool allOk() const;
};

class TrajectoryGenerator;

/// The position curve's continuity for a layout's actuation mode: C3 for a single thrust
/// axis (the attitude follows the thrust, which needs x up to its 4th derivative), else
/// C2. What TrajectoryGenerator fits; also for drawing sample paths without a generator.
Continuity positionContinuity(ActuationMode mode);

/// The curves fitted through one waypoint set: evaluates the exact motion and controls at
/// any time. Reusable: fit() does not allocate once sized.
class Motion {
 public:
  const PositionCurve& position() const { return position_; }
  const RotationCurve& rotation() const { return rotation_; }
  int initialBranch() const { return branch_; }
  /// Branch in force at time t (the initial branch flipped at every switch time ≤ t).
  int branchAt(double t) const;
  /// Times where a bidirectional layout reverses its thrust (found by sampling).
  const std::vector<double>& branchSwitches() const { return switches_; }
  int segmentCount() const { return position_.segmentCount(); }
  double segmentDuration() const { return position_.segmentDuration(); }

  /// Motion and controls at local time h of `segment`. `heldAxis` is the thrust
  /// direction to hold if ‖α‖ is below the coast threshold (nullptr: use R_d's axis).
  TrajectoryPoint atSegment(int segment, double h, const Eigen::Vector3d* heldAxis = nullptr) const;
  TrajectoryPoint at(double t, const Eigen::Vector3d* heldAxis = nullptr) const;

 private:
  friend class TrajectoryGenerator;
  const TrajectoryGenerator* generator_ = nullptr;
  PositionCurve position_;
  RotationCurve rotation_;
  int branch_ = +1;
  std::vector<double> switches_;
};

/// Model of the trajectory generation problem. Its const member functions are safe to call
/// concurrently, so one instance can be shared between threads; setHorizon() changes it.
class TrajectoryGenerator {
 public:
  TrajectoryGenerator(Vehicle vehicle, Environment environment, ThrusterLayout layout,
                      BoundaryConditions boundary, GeneratorOptions options);

  const Vehicle& vehicle() const { return vehicle_; }
  const Environment& environment() const { return environment_; }
  const ThrusterLayout& layout() const { return layout_; }
  const BoundaryConditions& boundary() const { return boundary_; }
  const GeneratorOptions& options() const { return options_; }
  bool flat() const { return flat_; }
  /// The position spline the waypoints are fitted with (affine in them).
  const PositionSplineModel& positionModel() const { return spline_; }
  int sampleCount() const { return sampleCount_; }
  double sampleTime(int k) const;

  /// Changes the horizon T (options().horizon) in place: the spline map is rescaled, not
  /// refactorised, and nothing allocates, so a model owned by one thread can follow a
  /// free horizon sample by sample. The generator is then exactly the one constructed
  /// with that horizon. Motions fitted before must be refitted. Throws InvalidInput
  /// naming "horizon" or "control_step" (GeneratorOptions::validate) and leaves the
  /// generator unchanged. Not safe while another thread uses this generator.
  void setHorizon(double horizon);

  /// Fits the curves through the waypoints. `attitudes` holds `waypoints` rotations.
  void fit(const Eigen::Ref<const Eigen::Matrix3Xd>& positions,
           const std::vector<Eigen::Matrix3d>& attitudes, Motion& motion, Branch branch) const;

  /// fit() and sample the controls at the control step into `out` (reused storage).
  /// For Branch::Auto on a bidirectional layout both branches are sampled and the one
  /// with the smaller ∫‖τ‖dt is kept. `stride` > 1 samples only every stride-th control
  /// sample t_0, t_s, t_2s, … and the last one, t_{n−1} = T (a subset of the full grid,
  /// used to screen samples; see sample()).
  void generate(const Eigen::Ref<const Eigen::Matrix3Xd>& positions,
                const std::vector<Eigen::Matrix3d>& attitudes, Motion& motion,
                SampledTrajectory& out, int stride = 1) const;

  /// Samples a fitted motion (no search of the initial branch); records the branch
  /// switches of a bidirectional layout in `motion`. With `stride` > 1 only the samples
  /// k = 0, s, 2s, … and n − 1 are taken; each is the full grid's sample at that time
  /// except where the full grid's history differs: a held thrust axis (‖α‖ below the
  /// coast threshold) is the one of the previous sample taken, and a thrust reversal is
  /// located between the samples taken (the same switch when ‖α‖ has one minimum there).
  void sample(Motion& motion, SampledTrajectory& out, int stride = 1) const;

  /// Equally spaced waypoints on the straight line from start to goal, with attitudes
  /// interpolated along the geodesic (the optimizer's initial mean, Algorithm 1 step 1).
  void straightLineWaypoints(Eigen::Matrix3Xd& positions,
                             std::vector<Eigen::Matrix3d>& attitudes) const;

 private:
  friend class Motion;
  TrajectoryPoint invertFlat(const Eigen::Vector3d* x, const RotationCurve::Sample& rd, int branch,
                             const Eigen::Vector3d* heldAxis) const;
  TrajectoryPoint invertFull(const Eigen::Vector3d* x, const RotationCurve::Sample& rd) const;
  double thrustDemand(const Motion& motion, double t) const;  // ‖α(t)‖

  Vehicle vehicle_;
  Environment environment_;
  ThrusterLayout layout_;
  BoundaryConditions boundary_;
  GeneratorOptions options_;
  PositionSplineModel spline_;
  bool flat_ = false;
  Eigen::Vector3d axis_ = Eigen::Vector3d::UnitZ();
  int sampleCount_ = 0;
};

}  // namespace cubeplan::planner
