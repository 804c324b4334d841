#pragma once

#include <Eigen/Core>
#include <array>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace cubeplan::planner {

/// One one-way thruster (or cold-gas valve), body frame.
struct Thruster {
  std::string name;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();   ///< body frame, m (from the CoM)
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();  ///< the way the thrust pushes the body;
                                                        ///< ThrusterLayout normalises it
  double maxThrust = 0.0;                               ///< N, > 0
  double minThrust = 0.0;  ///< N, 0 ≤ min ≤ max: the smallest non-zero thrust when firing

  bool operator==(const Thruster&) const = default;
};

/// Three-axis attitude control (reaction wheels): a symmetric torque box and a rate bound.
struct AttitudeControl {
  double maxTorque = 0.0;  ///< N·m per body axis, > 0
  double maxRate = 0.0;    ///< rad/s, > 0

  bool operator==(const AttitudeControl&) const = default;
};

/// How a layout can be planned for (paper §III):
/// - SingleAxis: ACS plus thrusters that all act along one body axis through the CoM
///   (Proposition 1: point the axis, then thrust);
/// - FullyActuated: the actuators positively span R⁶, every small wrench is producible (23);
/// - Underactuated: anything else (e.g. VACCO); needs a planner of its own.
enum class ActuationMode { SingleAxis, FullyActuated, Underactuated };

/// "single_axis", "fully_actuated" or "underactuated".
const char* toString(ActuationMode mode);

/// A set of thrusters and optional attitude control, with its control-allocation matrix.
///
/// Actuator vector u: the thrusters in order (u_i ∈ [0, maxThrust_i], N), then, with ACS,
/// the three torque channels (u ∈ [−maxTorque, maxTorque], N·m). The body wrench is
/// [τ; f] = B u, thruster column [p × d; d], ACS column k = [e_k; 0] (paper §II; with the
/// attitude R the frame force is R f).
///
/// Built-in layouts (0.1 × 0.1 × 0.3 m body, long axis z, CoM at the origin):
/// - acsPlusZ(): ACS (1e-3 N·m, 0.5 rad/s) + "thruster_z" at (0, 0, −0.15) pushing +z,
///   max 0.05 N: f = u₄ e_z, u₄ ≥ 0. rank B = 4.
/// - acsPlusMinusX(): ACS + "thruster_px" at (−0.05, 0, 0) pushing +x and "thruster_mx" at
///   (0.05, 0, 0) pushing −x, max 0.05 N each; one signed axial input. rank B = 4.
/// - vacco(): 5 valves, no ACS, max 0.01 N each, maxRate 0.5 rad/s, α = 15°, r_x = r_y =
///   0.04, r_z = 0.15, all on the bottom face z = −r_z: valve1 (r_x, r_y) pushing
///   (−cα, 0, −sα), valve2 (−r_x, r_y) pushing (cα, 0, −sα), valve3 (−r_x, −r_y) pushing
///   (cα, 0, −sα), valve4 (r_x, −r_y) pushing (−cα, 0, −sα), valve5 (0, 0) pushing +z.
///   This reproduces the paper's B (row 4 column 4 is −cα, the OCR prints "−r_α"):
///   rank 4, row 5 (f_y) zero, rows 2 (τ_y) and 4 (f_x) proportional.
/// - t10(): the paper's T10, whose matrix (8) is missing from the text; our design:
///     t1 at (0, 0, −0.15) pushing +z, t2 at (0, 0, +0.15) pushing −z (axial, torque-free);
///     t3…t10, two per side face, faces in the order n = +x, +y, −x, −y: with tangent
///     t = e_z × n, both push −n (towards the body), located at
///         0.05 n + a t + h e_z  and  0.05 n − a t − h e_z,   a = 0.04 m, h = 0.1 m.
///   Max 0.02 N each, no ACS, maxRate 0.5 rad/s.
///   Torques: (0.05 n ± (a t + h e_z)) × (−n) = ±(a e_z − h t), since t × n = −e_z and
///   e_z × n = t. So each face pair gives force −2n and opposite torques ±(a e_z − h t).
///   Positive null vector: the sum of every column is 0 (the axial pair cancels; each face
///   pair has zero net torque and the faces ±n cancel their forces), so B·1 = 0.
///   Rank 6: the axial pair, the +x/−x and the +y/−y faces give the forces ±e_z, ±e_x,
///   ±e_y; the within-face differences give the torques 2(a e_z − h t) with t = e_y, −e_x,
///   −e_y, e_x, which span e_x, e_y, e_z (a, h ≠ 0).
///   Positive spanning: for any wrench w, u = B⁺w + c·1 satisfies B u = w and is ≥ 0 for
///   c ≥ max_i(−(B⁺w)_i); scaling w down makes u ≤ u_max too. Hence the thrust polytope
///   {B u | 0 ≤ u ≤ u_max} contains a neighbourhood of 0 in R⁶.
/// - airTable(): the six-fan engineering model of the air-table testbed (paper §VII), for
///   planar planning (planner/planar.hpp). Body frame: x, y in the table plane, z up, origin
///   at the centre of mass (puck and cubesat together, about 1 kg); every fan at z = 0
///   pushing in the plane, so B has rows τ_z, f_x, f_y only (in-plane rank 3, full rank 3
///   of the 6-D B, mode Underactuated):
///     fan_px_l at (−0.05, +0.06) and fan_px_r at (−0.05, −0.06) pushing +x,
///     fan_mx_l at (+0.05, +0.06) and fan_mx_r at (+0.05, −0.06) pushing −x,
///     fan_py at (0, −0.05) pushing +y, fan_my at (0, +0.05) pushing −y.
///   f_x = u1 + u2 − u3 − u4, f_y = u5 − u6, τ_z = 0.06 (−u1 + u2 + u3 − u4): the pairs
///   (px_l, mx_l), (px_r, mx_r), (py, my) have opposite columns, so each pair fires one fan
///   at a time. Minimum thrust 1.0 mN (the paper's figure: below it a fan does not run),
///   maximum 10 mN (our assumption for the ducted micro-fans; identify it on hardware),
///   rate bound 0.5 rad/s. Peak accelerations at 1 kg: 0.02 m/s² along x (two fans),
///   0.01 m/s² along y, 1.2 mN·m of torque.
class ThrusterLayout {
 public:
  using WrenchVector = Eigen::Matrix<double, 6, 1>;  ///< [torque; force], body axes

  /// Validates and analyses the layout (rank, spanning, mode, limitations, allocation
  /// data). Throws InvalidInput naming "thrusters" (empty list without ACS),
  /// "thrusters[i].name" (empty or duplicate), "thrusters[i].position" (not finite),
  /// "thrusters[i].direction" (zero or not finite), "thrusters[i].max_thrust" (≤ 0 or not
  /// finite), "thrusters[i].min_thrust" (negative, not finite or above max_thrust),
  /// "acs.max_torque", "acs.max_rate" (≤ 0 or not finite) and "max_rate" (NaN or ≤ 0;
  /// +infinity is allowed). maxRate is the rate bound used when there is no ACS.
  ThrusterLayout(std::string name, std::vector<Thruster> thrusters,
                 std::optional<AttitudeControl> acs,
                 double maxRate = std::numeric_limits<double>::infinity());

  static ThrusterLayout acsPlusZ();
  static ThrusterLayout acsPlusMinusX();
  static ThrusterLayout vacco();
  static ThrusterLayout t10();
  static ThrusterLayout airTable();

  const std::string& name() const { return name_; }
  /// The thrusters, with unit directions.
  const std::vector<Thruster>& thrusters() const { return thrusters_; }
  const std::optional<AttitudeControl>& acs() const { return acs_; }

  /// Thrusters, then the 3 ACS torque channels when present.
  int actuatorCount() const { return static_cast<int>(B_.cols()); }
  /// Thruster names, then "acs_x", "acs_y", "acs_z".
  std::vector<std::string> actuatorNames() const;
  /// 6 × actuatorCount(): [torque; force] in body axes per unit actuator command.
  const Eigen::Matrix<double, 6, Eigen::Dynamic>& B() const { return B_; }
  /// Thrusters [0, maxThrust]; ACS [−maxTorque, maxTorque]. The minimum thrust of a firing
  /// thruster is not part of the box (it makes the set non-convex).
  Eigen::VectorXd lowerBounds() const { return lower_; }
  Eigen::VectorXd upperBounds() const { return upper_; }

  /// Numerical rank of B (singular values above 1e-9 × the largest).
  int rank() const { return rank_; }
  /// True iff {B u | lower ≤ u ≤ upper} contains a neighbourhood of 0 in R⁶. Since the box
  /// contains 0, this holds iff the cone {B u | thrusters ≥ 0, ACS free} contains ±e_1…±e_6,
  /// which is checked with solveBoxLeastSquares (unbounded above).
  bool positivelySpans() const { return spans_; }
  /// SingleAxis: has ACS and every thruster acts along one common body axis through the
  /// CoM (p × d = 0); FullyActuated: positivelySpans(); otherwise Underactuated.
  ActuationMode mode() const { return mode_; }

  /// SingleAxis data; these throw std::logic_error for other modes.
  /// Unit body axis along which the first thruster pushes (the positive input).
  Eigen::Vector3d thrustAxis() const;
  /// Thrusters act on both senses of the axis (ACS±X).
  bool bidirectional() const;
  /// Sum of the max thrusts / smallest min thrust of the thrusters pushing along
  /// sense · thrustAxis() (0 when there is none). sense must be +1 or −1 (InvalidInput
  /// "sense").
  double maxAxialThrust(int sense) const;
  double minAxialThrust(int sense) const;

  /// Angular-rate bound: the ACS's, or the constructor's maxRate without ACS.
  double maxRate() const { return maxRate_; }

  /// Plain-English list of what the layout cannot do, derived from B: rank deficiency,
  /// zero rows ("no force along body y"), proportional row groups ("torque about body y
  /// and force along body x are coupled (rows 2 and 4 of B are dependent)") and
  /// wrench directions producible in one sense only ("force only along +z"). Empty when
  /// the layout positively spans.
  const std::vector<std::string>& limitations() const { return limitations_; }

  struct Allocation {
    Eigen::VectorXd u;      ///< actuator commands, within [lower, upper]
    bool feasible = false;  ///< B u reproduces the wrench (residual ≤ 1e-9 (1 + ‖w‖))
    double residual = 0.0;  ///< ‖B u − w‖
  };

  /// Actuator commands for a body wrench [torque; force] (InvalidInput "wrench" when not
  /// finite).
  ///
  /// Fast path (a few hundred flops, no iteration): u = B⁺ w with the pseudo-inverse
  /// precomputed in the constructor; then, when B has a null vector n0 whose thruster
  /// entries are all ≥ 1 (found once by solveBoxLeastSquares; n0 = 1 for T10, (1, 1) for
  /// the ACS±X pair), u += c n0 with the smallest c ≥ 0 that makes every thruster entry
  /// ≥ 0, as Basilisk's force/torque mapping does. This keeps B u = w and zeroes at least
  /// one thruster. If u is within bounds and reproduces w, it is returned.
  /// Fallback: solveBoxLeastSquares(B, w, lower, upper), the bounded allocation closest to
  /// w; infeasible when its residual exceeds the tolerance (too large a wrench, or one
  /// outside the range of B).
  /// For SingleAxis layouts with thrusters on both senses, equal thrust on the two senses
  /// is removed afterwards (it cancels), so only one sense fires at a time. For an in-plane
  /// layout (no ACS, every thruster at z = 0 pushing in the plane, e.g. airTable()) the
  /// fast path also removes the common thrust of every pair of opposite columns (b_i = −b_j),
  /// so at most one fan of such a pair fires; B u is unchanged.
  Allocation allocate(const WrenchVector& wrench) const;

  /// The same allocation written into `u` (actuatorCount() entries), without heap
  /// allocation when the fast path succeeds; returns feasible and sets *residual when
  /// given. For a SingleAxis layout with one thruster per sense the channels are
  /// decoupled, so a fast-path result outside the bounds is already proof that no
  /// allocation exists and the box solver is skipped.
  bool allocateInto(const WrenchVector& wrench, Eigen::Ref<Eigen::VectorXd> u,
                    double* residual = nullptr) const;

 private:
  std::string name_;
  std::vector<Thruster> thrusters_;
  std::optional<AttitudeControl> acs_;
  double maxRate_;
  Eigen::Matrix<double, 6, Eigen::Dynamic> B_;
  Eigen::VectorXd lower_;
  Eigen::VectorXd upper_;
  Eigen::Matrix<double, 6, Eigen::Dynamic> pinvT_;     // B⁺ transposed: row i of B⁺ contiguous
  Eigen::Matrix<double, 6, Eigen::Dynamic> leftNull_;  // orthonormal basis of range(B)⊥
  Eigen::VectorXd n0_;
  bool hasN0_ = false;
  int rank_ = 0;
  bool spans_ = false;
  std::array<bool, 12> reachable_{};  // ±e_k in the cone: index 2k (+), 2k + 1 (−)
  ActuationMode mode_ = ActuationMode::Underactuated;
  Eigen::Vector3d axis_ = Eigen::Vector3d::Zero();
  bool bidirectional_ = false;
  bool decoupled_ = false;                     // SingleAxis with at most one thruster per sense
  std::vector<std::pair<int, int>> opposite_;  // in-plane layouts: columns b_i = −b_j
  std::vector<std::string> limitations_;

  void analyse();
  void computeLimitations();
  void requireSingleAxis(const char* what) const;
  void keepOneSense(Eigen::Ref<Eigen::VectorXd> u) const;
};

/// The body wrench [torque; force] = B u of actuator commands u (InvalidInput "u" when
/// its size is not layout.actuatorCount()).
Eigen::Matrix<double, 6, 1> wrenchOf(const ThrusterLayout& layout, const Eigen::VectorXd& u);

}  // namespace cubeplan::planner
