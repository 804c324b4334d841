#include "planner/spline.hpp"

#include <Eigen/LU>
#include <array>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>

#include "planner/errors.hpp"

namespace cubeplan::planner {

namespace {

constexpr int kCoefficients = 5;  // powers h^0..h^4 stored per segment

// kFalling[j][n] = j! / (j − n)!: the factor of h^(j−n) in d^n/dh^n h^j (0 if n > j).
constexpr std::array<std::array<double, 5>, 5> kFalling = {{
    {1, 0, 0, 0, 0},
    {1, 1, 0, 0, 0},
    {1, 2, 2, 0, 0},
    {1, 3, 6, 6, 0},
    {1, 4, 12, 24, 24},
}};

// d^n/ds^n s^j at s ∈ {0, 1}.
double monomialDerivative(int j, int n, double s) {
  if (n > j) {
    return 0.0;
  }
  return s == 0.0 ? (j == n ? kFalling[j][n] : 0.0) : kFalling[j][n];
}

void requireFiniteVector(const Eigen::Vector3d& v, const char* field) {
  if (!v.allFinite()) {
    throw InvalidInput(field, "must be finite");
  }
}

}  // namespace

// ---------------------------------------------------------------------------------
// PositionCurve

int segmentIndex(double t, double delta, int count, double horizon) {
  if (count <= 1 || !(t > 0.0)) {  // also catches NaN
    return 0;
  }
  if (t >= horizon) {
    return count - 1;
  }
  int k = static_cast<int>(t / delta);
  if (k > count - 1) {
    k = count - 1;
  }
  // Make the result consistent with the knots t_i = i·Δ despite rounding in t/Δ.
  if (k + 1 <= count - 1 && t >= (k + 1) * delta) {
    ++k;
  } else if (k > 0 && t < k * delta) {
    --k;
  }
  return k;
}

int PositionCurve::segmentAt(double t) const {
  return segmentIndex(t, delta_, segmentCount(), horizon_);
}

void PositionCurve::requireSegment(int segment) const {
  if (segment < 0 || segment >= segmentCount()) {
    throw InvalidInput("segment",
                       segments_.empty() ? "the curve has not been fitted" : "index out of range");
  }
}

Eigen::Vector3d PositionCurve::eval(double t, int derivative) const {
  if (derivative < 0 || derivative > kMaxDerivative) {
    throw InvalidInput("derivative", "must be in [0, 4]");
  }
  const int k = segmentAt(t);
  requireSegment(k);
  const double h = t - k * delta_;
  const Coefficients& c = segments_[static_cast<std::size_t>(k)];
  Eigen::Vector3d v = kFalling[4][derivative] * c.col(4);
  for (int j = 3; j >= derivative; --j) {
    v = v * h + kFalling[j][derivative] * c.col(j);
  }
  return v;
}

void PositionCurve::evalInSegment(int segment, double h, Eigen::Vector3d* out,
                                  int upToDerivative) const {
  requireSegment(segment);
  if (upToDerivative < 0 || upToDerivative > kMaxDerivative) {
    throw InvalidInput("upToDerivative", "must be in [0, 4]");
  }
  const Coefficients& c = segments_[static_cast<std::size_t>(segment)];
  // Each derivative by Horner's rule in h with the falling factorials j!/(j − n)! folded in
  // (the arithmetic of eval(), written out for the trajectory generator's hot path).
  const auto c0 = c.col(0), c1 = c.col(1), c2 = c.col(2), c3 = c.col(3), c4 = c.col(4);
  out[0] = (((c4 * h + c3) * h + c2) * h + c1) * h + c0;
  if (upToDerivative >= 1) {
    out[1] = ((4.0 * c4 * h + 3.0 * c3) * h + 2.0 * c2) * h + c1;
  }
  if (upToDerivative >= 2) {
    out[2] = (12.0 * c4 * h + 6.0 * c3) * h + 2.0 * c2;
  }
  if (upToDerivative >= 3) {
    out[3] = 24.0 * c4 * h + 6.0 * c3;
  }
  if (upToDerivative == 4) {
    out[4] = 24.0 * c4;
  }
}

const PositionCurve::Coefficients& PositionCurve::coefficients(int segment) const {
  requireSegment(segment);
  return segments_[static_cast<std::size_t>(segment)];
}

// ---------------------------------------------------------------------------------
// PositionSplineModel

PositionSplineModel::PositionSplineModel(int m, double T, Continuity continuity)
    : m_(m), horizon_(T), delta_(0.0), continuity_(continuity) {
  if (m < 0) {
    throw InvalidInput("m", "must be non-negative");
  }
  if (m > kMaxWaypoints) {
    throw InvalidInput("m", "must be at most " + std::to_string(kMaxWaypoints));
  }
  if (!std::isfinite(T) || !(T > 0.0)) {
    throw InvalidInput("horizon", "must be finite and positive");
  }
  if (continuity != Continuity::C2 && continuity != Continuity::C3) {
    throw InvalidInput("continuity", "must be C2 or C3");
  }
  const int order = static_cast<int>(continuity);  // continuous derivatives at knots
  const int segments = m + 1;

  // Minimal degrees: a cubic first segment and degree order + 1 after it, so that the
  // 4 boundary conditions plus 2 + order conditions per interior knot match the
  // 4 + (order + 2) m unknowns (4 + 4m for C2, 4 + 5m for C3).
  auto degree = [&](int k) { return k == 0 ? 3 : order + 1; };
  std::vector<int> offset(static_cast<std::size_t>(segments) + 1, 0);
  for (int k = 0; k < segments; ++k) {
    offset[static_cast<std::size_t>(k) + 1] = offset[static_cast<std::size_t>(k)] + degree(k) + 1;
  }
  const int unknowns = offset.back();
  const int data = m + 4;  // x0, v0, x_1..x_m, xg, vg

  // Conditions in normalised time s = h/Δ: p_k(s) = Σ a_kj s^j. Derivatives in s of
  // order n equal Δ^n times those in t, so only the velocity data needs scaling.
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(unknowns, unknowns);
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(unknowns, data);
  int row = 0;
  auto addValue = [&](int k, int n, double s, double sign) {
    for (int j = 0; j <= degree(k); ++j) {
      A(row, offset[static_cast<std::size_t>(k)] + j) += sign * monomialDerivative(j, n, s);
    }
  };
  // Start: p_0(0) = x0, p_0'(0) = Δ v0.
  addValue(0, 0, 0.0, 1.0);
  B(row++, 0) = 1.0;
  addValue(0, 1, 0.0, 1.0);
  B(row++, 1) = 1.0;
  for (int i = 1; i <= m; ++i) {
    // Both neighbouring segments interpolate the waypoint x_i (data column 1 + i).
    addValue(i - 1, 0, 1.0, 1.0);
    B(row++, 1 + i) = 1.0;
    addValue(i, 0, 0.0, 1.0);
    B(row++, 1 + i) = 1.0;
    for (int n = 1; n <= order; ++n) {
      addValue(i - 1, n, 1.0, 1.0);
      addValue(i, n, 0.0, -1.0);
      ++row;
    }
  }
  // Goal: p_m(1) = xg, p_m'(1) = Δ vg.
  addValue(m, 0, 1.0, 1.0);
  B(row++, m + 2) = 1.0;
  addValue(m, 1, 1.0, 1.0);
  B(row++, m + 3) = 1.0;
  if (row != unknowns) {
    throw std::logic_error("PositionSplineModel: condition count does not match unknowns");
  }

  const Eigen::FullPivLU<Eigen::MatrixXd> lu(A);
  if (!lu.isInvertible()) {
    throw std::logic_error("PositionSplineModel: interpolation system is singular");
  }
  const Eigen::MatrixXd X = lu.solve(B);  // unknowns × data

  normalized_.setZero(data, kCoefficients * segments);
  for (int k = 0; k < segments; ++k) {
    for (int j = 0; j <= degree(k); ++j) {
      const int u = offset[static_cast<std::size_t>(k)] + j;
      for (int d = 0; d < data; ++d) {
        normalized_(d, kCoefficients * k + j) = X(u, d);
      }
    }
  }
  map_.setZero(data, kCoefficients * segments);
  setHorizon(T);
}

void PositionSplineModel::setHorizon(double T) {
  if (!std::isfinite(T) || !(T > 0.0)) {
    throw InvalidInput("horizon", "must be finite and positive");
  }
  horizon_ = T;
  delta_ = T / (m_ + 1);
  // Back to local time h: a coefficient of s^j is a coefficient of h^j times Δ^j, and the
  // velocity data enter as Δ v (powers above a segment's degree stay zero).
  const auto data = normalized_.rows();
  for (int k = 0; k <= m_; ++k) {
    const int degree = k == 0 ? 3 : static_cast<int>(continuity_) + 1;
    double scale = 1.0;  // Δ^−j
    for (int j = 0; j <= degree; ++j) {
      for (Eigen::Index d = 0; d < data; ++d) {
        const double velocityScale = (d == 1 || d == m_ + 3) ? delta_ : 1.0;
        map_(d, kCoefficients * k + j) =
            normalized_(d, kCoefficients * k + j) * velocityScale * scale;
      }
      scale /= delta_;
    }
  }
}

void PositionSplineModel::fit(const Eigen::Vector3d& x0, const Eigen::Vector3d& v0,
                              const Eigen::Ref<const Eigen::Matrix3Xd>& waypoints,
                              const Eigen::Vector3d& xg, const Eigen::Vector3d& vg,
                              PositionCurve& out) const {
  requireFiniteVector(x0, "x0");
  requireFiniteVector(v0, "v0");
  requireFiniteVector(xg, "xg");
  requireFiniteVector(vg, "vg");
  if (waypoints.cols() != m_) {
    throw InvalidInput("waypoints", "expected " + std::to_string(m_) + " columns, got " +
                                        std::to_string(waypoints.cols()));
  }
  if (!waypoints.allFinite()) {
    throw InvalidInput("waypoints", "must be finite");
  }

  out.segments_.resize(static_cast<std::size_t>(m_) + 1);
  out.delta_ = delta_;
  out.horizon_ = horizon_;
  for (int k = 0; k <= m_; ++k) {
    const int col = kCoefficients * k;
    PositionCurve::Coefficients& c = out.segments_[static_cast<std::size_t>(k)];
    c.noalias() = x0 * map_.block<1, kCoefficients>(0, col);
    c.noalias() += v0 * map_.block<1, kCoefficients>(1, col);
    for (int i = 0; i < m_; ++i) {
      c.noalias() += waypoints.col(i) * map_.block<1, kCoefficients>(2 + i, col);
    }
    c.noalias() += xg * map_.block<1, kCoefficients>(m_ + 2, col);
    c.noalias() += vg * map_.block<1, kCoefficients>(m_ + 3, col);
  }
}

PositionCurve PositionSplineModel::fit(const Eigen::Vector3d& x0, const Eigen::Vector3d& v0,
                                       const Eigen::Ref<const Eigen::Matrix3Xd>& waypoints,
                                       const Eigen::Vector3d& xg, const Eigen::Vector3d& vg) const {
  PositionCurve out;
  fit(x0, v0, waypoints, xg, vg, out);
  return out;
}

}  // namespace cubeplan::planner
