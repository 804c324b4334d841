#pragma once

#include <Eigen/Core>

namespace cubeplan::planner {

/// External forces and torques (§II): Hill–Clohessy–Wiltshire relative motion with
/// gravity-gradient torque, a constant gravity field (asteroid surface), or none
/// (air table, deep space).
struct Environment {
  enum class Model { None, Hcw, Gravity };

  Model model = Model::Hcw;
  double orbitRate = 0.00107154;             ///< ω_c, rad/s (650 km circular orbit)
  Eigen::Vector3d gravity{0.0, 0.0, -1e-4};  ///< m/s², frame axes (Gravity model only)
  /// Air table (Model::None only): viscous friction c ≥ 0, 1/s, the force −m c ẋ, and the
  /// in-plane gravity of a tilted table, m/s² (g sin α along the down-slope direction);
  /// f_ext = m (tilt − c ẋ). Both zero by default (free flight).
  double viscousFriction = 0.0;
  Eigen::Vector3d tilt = Eigen::Vector3d::Zero();

  static Environment hcw(double orbitRate = 0.00107154);
  static Environment constantGravity(const Eigen::Vector3d& g);
  static Environment none();

  /// Throws InvalidInput naming `prefix + ".orbit_rate"`, `".gravity"`,
  /// `".viscous_friction"` (negative, not finite, or non-zero with another model than None)
  /// or `".tilt"` (the same).
  void validate(const char* prefix = "environment") const;

  /// f_ext(x, ẋ) in the frame, N: HCW m[2ω_c ż, −ω_c² y, −2ω_c ẋ + 3ω_c² z], m g, or
  /// m (tilt − c ẋ) for None.
  Eigen::Vector3d force(const Eigen::Vector3d& x, const Eigen::Vector3d& v, double mass) const;
  /// k-th time derivative (k ≥ 1) of f_ext along a curve, given x^(k) and x^(k+1).
  Eigen::Vector3d forceDerivative(const Eigen::Vector3d& xk, const Eigen::Vector3d& xk1,
                                  double mass) const;
  /// Gravity-gradient torque in body axes, 3ω_c² (Rᵀe_z) × (J Rᵀe_z) (HCW only).
  Eigen::Vector3d torque(const Eigen::Matrix3d& R, const Eigen::Vector3d& inertia) const;

  const char* modelName() const;

  bool operator==(const Environment&) const = default;  ///< exact, member by member
};

}  // namespace cubeplan::planner
