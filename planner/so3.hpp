#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

/// Rotation-group math used throughout the engine.
///
/// Conventions (as in the paper, §III–IV):
/// - `hat(w)` is the skew matrix with hat(w) v = w × v; `vee` is its inverse.
/// - `exp(r)` is Rodrigues' formula (14); `log(R)` is (35), returning ‖r‖ ∈ [0, π].
/// - `dexp(r)` is the right-trivialised tangent (16), i.e. the left Jacobian J_l(r):
///   d/dt exp(r(t)) = hat(dexp(r) ṙ) exp(r). The body angular velocity of
///   R(t) = R0 exp(r(t)) is ω = dexp(−r) ṙ.
/// - `dexpInv(r)` is (36), the inverse matrix of dexp(r).
/// Each function switches to a Taylor series for ‖r‖ below a small threshold so
/// that it stays accurate to machine precision near zero; `log` has a dedicated
/// branch near ‖r‖ = π.
namespace cubeplan::planner::so3 {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

Matrix3d hat(const Vector3d& w);
Vector3d vee(const Matrix3d& W);
/// I + a [r]× + b [r]×² (exp, dexp and their kin are of this form), entry by entry with
/// [r]×² = r rᵀ − r2 I, r2 = ‖r‖²: no matrix product, for the per-sample paths.
inline Matrix3d identityPlusHat(const Vector3d& r, double a, double b, double r2) {
  const double d = 1.0 - b * r2;
  const Vector3d ar = a * r, br = b * r;
  Matrix3d E;
  E(0, 0) = d + br.x() * r.x();
  E(1, 1) = d + br.y() * r.y();
  E(2, 2) = d + br.z() * r.z();
  const double xy = br.x() * r.y(), xz = br.x() * r.z(), yz = br.y() * r.z();
  E(0, 1) = xy - ar.z();
  E(1, 0) = xy + ar.z();
  E(0, 2) = xz + ar.y();
  E(2, 0) = xz - ar.y();
  E(1, 2) = yz - ar.x();
  E(2, 1) = yz + ar.x();
  return E;
}
inline Matrix3d identityPlusHat(const Vector3d& r, double a, double b) {
  return identityPlusHat(r, a, b, r.squaredNorm());
}

Matrix3d exp(const Vector3d& r);
Vector3d log(const Matrix3d& R);
Matrix3d dexp(const Vector3d& r);
Matrix3d dexpInv(const Vector3d& r);

/// Body angular velocity ω = dexp(−r) ṙ and its derivative ω̇ along a curve
/// R(t) = R0 exp(r(t)) with given r, ṙ, r̈ (exact, no finite differences).
struct BodyRate {
  Vector3d omega;
  Vector3d omegaDot;
};
/// When `expOut` is given, exp(r) is written there too (one sine/cosine evaluation for
/// both).
BodyRate bodyRate(const Vector3d& r, const Vector3d& rDot, const Vector3d& rDdot,
                  Matrix3d* expOut = nullptr);

/// Unit quaternion (w, x, y, z) of a rotation matrix, with w ≥ 0.
Quaterniond toQuaternion(const Matrix3d& R);
/// Rotation matrix of a quaternion; the quaternion is normalised first.
/// Throws InvalidInput(field) when it is zero or not finite.
Matrix3d fromQuaternion(const Quaterniond& q, const char* field = "quaternion");

/// Angle of the rotation R1ᵀ R2, in radians, in [0, π].
double angleBetween(const Matrix3d& R1, const Matrix3d& R2);

/// Re-orthonormalises a matrix that has drifted slightly from SO(3).
Matrix3d orthonormalize(const Matrix3d& R);

/// The one tolerance on "is this a rotation" for inputs: ‖RᵀR − I‖_F ≤ 1e-6 (which bounds
/// |det R − 1| by about the same). Rotations read from files with 7 significant digits or
/// composed in double precision pass; anything that would distort the body by more than
/// a micrometre per metre does not. Accepted inputs are re-orthonormalised where kept.
inline constexpr double kRotationTolerance = 1e-6;

/// True when R is finite, ‖RᵀR − I‖_F ≤ kRotationTolerance and det R > 0.
bool isRotation(const Matrix3d& R);

}  // namespace cubeplan::planner::so3
