#include "planner/so3.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "planner/errors.hpp"

namespace cubeplan::planner::so3 {

namespace {

// Below this angle the closed forms lose digits to cancellation; the Taylor
// series used instead is exact to double precision there.
constexpr double kSmall = 1e-3;
constexpr double kSmallDerivative = 5e-2;

// Coefficients of exp/dexp: sin θ/θ, (1 − cos θ)/θ², (θ − sin θ)/θ³.
struct Coefficients {
  double a;  // sin θ / θ
  double b;  // (1 − cos θ) / θ²
  double c;  // (θ − sin θ) / θ³
};

Coefficients coefficients(double theta) {
  const double t2 = theta * theta;
  if (theta < kSmall) {
    return {1.0 - t2 / 6.0 + t2 * t2 / 120.0, 0.5 - t2 / 24.0 + t2 * t2 / 720.0,
            1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0};
  }
  const double s = std::sin(theta);
  const double half = std::sin(0.5 * theta);
  return {s / theta, 2.0 * half * half / t2, (theta - s) / (t2 * theta)};
}

}  // namespace

Matrix3d hat(const Vector3d& w) {
  Matrix3d W;
  W << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return W;
}

Vector3d vee(const Matrix3d& W) {
  return {W(2, 1), W(0, 2), W(1, 0)};
}

Matrix3d exp(const Vector3d& r) {
  const Coefficients k = coefficients(r.norm());
  return identityPlusHat(r, k.a, k.b);
}

Vector3d log(const Matrix3d& R) {
  const Vector3d v = vee(R - R.transpose());  // = 2 sin θ · axis
  const double s = 0.5 * v.norm();
  const double c = std::clamp(0.5 * (R.trace() - 1.0), -1.0, 1.0);
  const double theta = std::atan2(s, c);
  if (theta < kSmall) {
    const double t2 = theta * theta;
    // θ / (2 sin θ) = 1/2 + θ²/12 + 7θ⁴/720
    return (0.5 + t2 / 12.0 + 7.0 * t2 * t2 / 720.0) * v;
  }
  if (theta < 0.75 * std::numbers::pi) {
    return theta / (2.0 * std::sin(theta)) * v;
  }
  // Near π, sin θ is small and v carries little information on the axis. Use the
  // symmetric part instead: (R + Rᵀ)/2 − cos θ I = (1 − cos θ) a aᵀ.
  const Matrix3d S = 0.5 * (R + R.transpose()) - c * Matrix3d::Identity();
  int k = 0;
  S.diagonal().maxCoeff(&k);
  Vector3d axis = S.col(k) / std::sqrt(std::max(S(k, k), 0.0) * (1.0 - c));
  axis.normalize();
  if (axis.dot(v) < 0.0) {
    axis = -axis;
  }
  return theta * axis;
}

Matrix3d dexp(const Vector3d& r) {
  const Coefficients k = coefficients(r.norm());
  return identityPlusHat(r, k.b, k.c);
}

Matrix3d dexpInv(const Vector3d& r) {
  const double theta = r.norm();
  const double t2 = theta * theta;
  double d;
  if (theta < kSmallDerivative) {
    d = 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0;
  } else {
    // (2 − θ cot(θ/2)) / (2θ²)
    d = (2.0 - theta / std::tan(0.5 * theta)) / (2.0 * t2);
  }
  return identityPlusHat(r, -0.5, d);
}

BodyRate bodyRate(const Vector3d& r, const Vector3d& rDot, const Vector3d& rDdot,
                  Matrix3d* expOut) {
  // ω = dexp(−r) ṙ = ṙ − B r×ṙ + C r×(r×ṙ), B = (1−cos θ)/θ², C = (θ−sin θ)/θ³.
  // ω̇ = dexp(−r) r̈ − Ḃ r×ṙ + Ċ r×(r×ṙ) + C ṙ×(r×ṙ), with Ḃ = (B'/θ)(r·ṙ).
  const double theta = r.norm();
  double dB;  // B'(θ)/θ
  double dC;  // C'(θ)/θ
  const double t2 = theta * theta;
  Coefficients k;
  if (theta < kSmallDerivative) {
    k = coefficients(theta);
    dB = -1.0 / 12.0 + t2 / 180.0 - t2 * t2 / 6720.0;
    dC = -1.0 / 60.0 + t2 / 1260.0 - t2 * t2 / 60480.0;
  } else {
    // One sine and cosine of θ/2 give everything: sin θ = 2 s c, 1 − cos θ = 2 s².
    const double sh = std::sin(0.5 * theta), ch = std::cos(0.5 * theta);
    const double s = 2.0 * sh * ch;
    const double oneMinusCos = 2.0 * sh * sh;
    const double t4 = t2 * t2;
    k = {s / theta, oneMinusCos / t2, (theta - s) / (t2 * theta)};
    dB = (theta * s - 2.0 * oneMinusCos) / t4;
    dC = oneMinusCos / t4 - 3.0 * (theta - s) / (t4 * theta);
  }
  if (expOut != nullptr) {
    *expOut = identityPlusHat(r, k.a, k.b, t2);
  }
  const Vector3d rxv = r.cross(rDot);
  const Vector3d rxa = r.cross(rDdot);
  const double rv = r.dot(rDot);
  BodyRate out;
  out.omega = rDot - k.b * rxv + k.c * r.cross(rxv);
  out.omegaDot = rDdot - k.b * rxa + k.c * r.cross(rxa) - dB * rv * rxv + dC * rv * r.cross(rxv) +
                 k.c * rDot.cross(rxv);
  return out;
}

Quaterniond toQuaternion(const Matrix3d& R) {
  Quaterniond q(R);
  q.normalize();
  if (q.w() < 0.0) {
    q.coeffs() = -q.coeffs();
  }
  return q;
}

Matrix3d fromQuaternion(const Quaterniond& q, const char* field) {
  const double n = q.norm();
  if (!std::isfinite(n) || n < 1e-12) {
    throw InvalidInput(field, "quaternion must be finite and non-zero");
  }
  return Quaterniond(q.coeffs() / n).toRotationMatrix();
}

double angleBetween(const Matrix3d& R1, const Matrix3d& R2) {
  return log(R1.transpose() * R2).norm();
}

bool isRotation(const Matrix3d& R) {
  // ‖RᵀR − I‖²_F from the six distinct entries of the symmetric RᵀR (the collision
  // queries check every pose they are given, so this runs per query). A non-finite
  // entry makes the sum NaN or +∞, and the comparison false.
  const auto c0 = R.col(0), c1 = R.col(1), c2 = R.col(2);
  const double d0 = c0.squaredNorm() - 1.0, d1 = c1.squaredNorm() - 1.0,
               d2 = c2.squaredNorm() - 1.0;
  const double o01 = c0.dot(c1), o02 = c0.dot(c2), o12 = c1.dot(c2);
  const double e2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * (o01 * o01 + o02 * o02 + o12 * o12);
  return e2 <= kRotationTolerance * kRotationTolerance && c0.cross(c1).dot(c2) > 0.0;
}

Matrix3d orthonormalize(const Matrix3d& R) {
  Quaterniond q(R);
  q.normalize();
  return q.toRotationMatrix();
}

}  // namespace cubeplan::planner::so3
