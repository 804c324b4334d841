#include "planner/rotation_curve.hpp"

#include <cmath>
#include <cstddef>

#include "planner/errors.hpp"
#include "planner/so3.hpp"
#include "planner/spline.hpp"

namespace cubeplan::planner {

namespace {

void requireRotation(const Eigen::Matrix3d& R, const char* field) {
  if (!R.allFinite()) {
    throw InvalidInput(field, "must be finite");
  }
  if (!so3::isRotation(R)) {
    throw InvalidInput(field, "must be a rotation matrix (orthonormal, determinant +1)");
  }
}

void requireFiniteVector(const Eigen::Vector3d& v, const char* field) {
  if (!v.allFinite()) {
    throw InvalidInput(field, "must be finite");
  }
}

void requireHorizon(double T) {
  if (!std::isfinite(T) || !(T > 0.0)) {
    throw InvalidInput("horizon", "must be finite and positive");
  }
}

}  // namespace

void RotationCurve::fit(const Eigen::Matrix3d& R0, const Eigen::Vector3d& w0,
                        const std::vector<Eigen::Matrix3d>& waypoints, const Eigen::Matrix3d& Rg,
                        const Eigen::Vector3d& wg, double T) {
  requireHorizon(T);
  requireRotation(R0, "R0");
  requireFiniteVector(w0, "w0");
  for (const Eigen::Matrix3d& R : waypoints) {
    requireRotation(R, "waypoints");
  }
  requireRotation(Rg, "Rg");
  requireFiniteVector(wg, "wg");

  const std::size_t m = waypoints.size();
  segments_.resize(m + 1);
  horizon_ = T;
  delta_ = T / static_cast<double>(m + 1);
  segments_[0].R = so3::orthonormalize(R0);
  for (std::size_t i = 0; i < m; ++i) {
    segments_[i + 1].R = so3::orthonormalize(waypoints[i]);
  }
  build(w0, so3::orthonormalize(Rg), wg);
}

void RotationCurve::fit(const Eigen::Matrix3d& R0, const Eigen::Vector3d& w0,
                        const Eigen::Quaterniond* waypoints, int count, const Eigen::Matrix3d& Rg,
                        const Eigen::Vector3d& wg, double T) {
  requireHorizon(T);
  requireRotation(R0, "R0");
  requireFiniteVector(w0, "w0");
  if (count < 0) {
    throw InvalidInput("waypoints", "count must be non-negative");
  }
  if (count > 0 && waypoints == nullptr) {
    throw InvalidInput("waypoints", "null pointer with a non-zero count");
  }
  for (int i = 0; i < count; ++i) {
    const double n = waypoints[i].norm();
    if (!std::isfinite(n) || n < 1e-12) {
      throw InvalidInput("waypoints", "quaternion must be finite and non-zero");
    }
  }
  requireRotation(Rg, "Rg");
  requireFiniteVector(wg, "wg");

  const auto m = static_cast<std::size_t>(count);
  segments_.resize(m + 1);
  horizon_ = T;
  delta_ = T / static_cast<double>(m + 1);
  segments_[0].R = so3::orthonormalize(R0);
  for (std::size_t i = 0; i < m; ++i) {
    segments_[i + 1].R = so3::fromQuaternion(waypoints[i], "waypoints");
  }
  build(w0, so3::orthonormalize(Rg), wg);
}

void RotationCurve::build(const Eigen::Vector3d& w0, const Eigen::Matrix3d& Rg,
                          const Eigen::Vector3d& wg) {
  const std::size_t last = segments_.size() - 1;
  const double d = delta_;
  const double d2 = d * d;
  Eigen::Vector3d omega = w0;  // body rate at the start of the current segment
  for (std::size_t i = 0; i < last; ++i) {
    Segment& s = segments_[i];
    const Eigen::Vector3d L = so3::log(s.R.transpose() * segments_[i + 1].R);
    s.c1 = omega;
    s.c2 = (L - d * omega) / d2;
    s.c3.setZero();
    const Eigen::Vector3d rDotEnd = s.c1 + 2.0 * d * s.c2;  // = 2L/Δ − ω_i
    omega = so3::dexp(-L) * rDotEnd;
  }
  Segment& s = segments_[last];
  const Eigen::Vector3d L = so3::log(s.R.transpose() * Rg);
  s.c1 = omega;
  s.c3 = (so3::dexpInv(-L) * wg + omega) / d2 - 2.0 * L / (d2 * d);
  s.c2 = L / d2 - omega / d - d * s.c3;
}

int RotationCurve::segmentAt(double t) const {
  return segmentIndex(t, delta_, segmentCount(), horizon_);
}

RotationCurve::Sample RotationCurve::eval(double t) const {
  const int k = segmentAt(t);
  return evalInSegment(k, t - k * delta_);
}

RotationCurve::Sample RotationCurve::evalInSegment(int segment, double h) const {
  if (segment < 0 || segment >= segmentCount()) {
    throw InvalidInput("segment",
                       segments_.empty() ? "the curve has not been fitted" : "index out of range");
  }
  const Segment& s = segments_[static_cast<std::size_t>(segment)];
  const Eigen::Vector3d r = ((s.c3 * h + s.c2) * h + s.c1) * h;
  const Eigen::Vector3d rDot = (3.0 * h * s.c3 + 2.0 * s.c2) * h + s.c1;
  const Eigen::Vector3d rDdot = 6.0 * h * s.c3 + 2.0 * s.c2;
  Eigen::Matrix3d E;
  const so3::BodyRate rate = so3::bodyRate(r, rDot, rDdot, &E);
  return {s.R * E, rate.omega, rate.omegaDot};
}

}  // namespace cubeplan::planner
