#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#include "planner/polyhedron_gravity.hpp"

namespace cubeplan::planner {

/// External forces and torques (§II): Hill–Clohessy–Wiltshire relative motion with
/// gravity-gradient torque, a constant gravity field (asteroid surface), the gravity of a
/// constant-density polyhedron (a small body's shape model, optionally spinning), or none
/// (air table, deep space).
struct Environment {
  enum class Model { None, Hcw, Gravity, Polyhedron };

  Model model = Model::Hcw;
  double orbitRate = 0.00107154;             ///< ω_c, rad/s (650 km circular orbit)
  Eigen::Vector3d gravity{0.0, 0.0, -1e-4};  ///< m/s², frame axes (Gravity model only)
  /// Air table (Model::None only): viscous friction c ≥ 0, 1/s, the force −m c ẋ, and the
  /// in-plane gravity of a tilted table, m/s² (g sin α along the down-slope direction);
  /// f_ext = m (tilt − c ẋ). Both zero by default (free flight).
  double viscousFriction = 0.0;
  Eigen::Vector3d tilt = Eigen::Vector3d::Zero();
  /// Polyhedron model: the mesh obstacle whose gravity acts (`body`, its scenario name),
  /// its density (kg/m³) or G M (m³/s²): exactly one of the two is positive; the body's
  /// angular velocity in frame axes (rad/s) when the frame is fixed to the spinning body
  /// (about the body's centre of mass); the field itself, built from the obstacle's mesh
  /// in frame axes by the scene (scene/problem.cpp) and shared read-only.
  std::string body;
  double density = 0.0;
  double gm = 0.0;
  Eigen::Vector3d spin = Eigen::Vector3d::Zero();
  std::shared_ptr<const PolyhedronGravity> polyhedron;

  static Environment hcw(double orbitRate = 0.00107154);
  static Environment constantGravity(const Eigen::Vector3d& g);
  static Environment none();
  /// The polyhedron model with its field (density/gm are taken from the field).
  static Environment polyhedronGravity(std::shared_ptr<const PolyhedronGravity> field,
                                       const Eigen::Vector3d& spin = Eigen::Vector3d::Zero(),
                                       std::string body = "body");

  /// True when f_ext is affine in (x, ẋ) (every model but the polyhedron).
  bool affine() const { return model != Model::Polyhedron; }

  /// Throws InvalidInput naming `prefix + ".orbit_rate"`, `".gravity"`,
  /// `".viscous_friction"` (negative, not finite, or non-zero with another model than None)
  /// or `".tilt"` (the same); for the polyhedron `".body"` (empty), `".density"` /
  /// `".gm"` (not positive, both or neither given) and `".spin"` (not finite); those
  /// fields with another model than "polyhedron" name themselves.
  void validate(const char* prefix = "environment") const;

  /// f_ext(x, ẋ) in the frame, N: HCW m[2ω_c ż, −ω_c² y, −2ω_c ẋ + 3ω_c² z], m g,
  /// m (tilt − c ẋ) for None, and for the polyhedron m[ã(x) − 2Ω × ẋ − Ω × (Ω × (x − c))]
  /// with ã the cached Werner–Scheeres field (PolyhedronGravity::smooth), Ω = spin and c
  /// the body's centre of mass. Throws InvalidInput naming "environment.body" when the
  /// polyhedron model has no field.
  Eigen::Vector3d force(const Eigen::Vector3d& x, const Eigen::Vector3d& v, double mass) const;
  /// The affine models' translational dynamics as one linear system: ṡ = M s for
  /// s = (x, ẋ, 1), M = [0 I 0; A_x A_v b] with f_ext/m = A_x x + A_v ẋ + b read off
  /// force(). Throws std::logic_error for the polyhedron (not affine).
  Eigen::Matrix<double, 7, 7> affineGenerator(double mass) const;
  /// k-th time derivative (k ≥ 1) of f_ext along a curve, given x^(k) and x^(k+1): exact
  /// for the affine models only (for the polyhedron use forceDerivatives()).
  Eigen::Vector3d forceDerivative(const Eigen::Vector3d& xk, const Eigen::Vector3d& xk1,
                                  double mass) const;
  /// f_ext and its first two time derivatives along a curve with x[0..3] = x, ẋ, ẍ, x⃛:
  /// out[0] = f, out[1] = ḟ, out[2] = f̈. For the polyhedron, with ã, its Jacobian Ã and
  /// Hessians H_i at x: ḟ = m[Ã ẋ − 2Ω × ẍ − Ω × (Ω × ẋ)] and
  /// f̈ = m[Ã ẍ + Σ_i e_i ẋᵀH_i ẋ − 2Ω × x⃛ − Ω × (Ω × ẍ)], the exact derivatives of the
  /// force that force() returns.
  void forceDerivatives(const Eigen::Vector3d* x, double mass, Eigen::Vector3d out[3]) const;
  /// Gravity-gradient torque in body axes, 3ω_c² (Rᵀe_z) × (J Rᵀe_z) (HCW only; the
  /// polyhedron's, ~3‖∇a‖ΔJ ≈ 1e-8 N·m near a 100 m body, is neglected).
  Eigen::Vector3d torque(const Eigen::Matrix3d& R, const Eigen::Vector3d& inertia) const;

  const char* modelName() const;

  bool operator==(const Environment&) const = default;  ///< exact, member by member
};

}  // namespace cubeplan::planner
