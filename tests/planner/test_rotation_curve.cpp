#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "planner/errors.hpp"
#include "planner/rotation_curve.hpp"
#include "planner/so3.hpp"

namespace so3 = cubeplan::planner::so3;
using cubeplan::planner::InvalidInput;
using cubeplan::planner::RotationCurve;
using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = std::numbers::pi;

Vector3d randomAxis(std::mt19937_64& rng) {
  std::normal_distribution<double> n;
  return Vector3d(n(rng), n(rng), n(rng)).normalized();
}

struct Problem {
  Matrix3d R0, Rg;
  Vector3d w0, wg;
  std::vector<Matrix3d> waypoints;
};

// Consecutive rotations (R0, waypoints…, Rg) differ by angles in [minAngle, maxAngle].
Problem randomProblem(int m, double minAngle, double maxAngle, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> angle(minAngle, maxAngle);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  Problem p;
  p.R0 = so3::exp(randomAxis(rng) * angle(rng));
  p.w0 = Vector3d(u(rng), u(rng), u(rng));
  p.wg = Vector3d(u(rng), u(rng), u(rng));
  Matrix3d R = p.R0;
  for (int i = 0; i < m; ++i) {
    R = R * so3::exp(randomAxis(rng) * angle(rng));
    p.waypoints.push_back(R);
  }
  p.Rg = R * so3::exp(randomAxis(rng) * angle(rng));
  return p;
}

::testing::AssertionResult near(const Vector3d& a, const Vector3d& b, double tol, double scale) {
  const double err = (a - b).norm();
  const double ref = std::max({a.norm(), b.norm(), scale});
  if (err <= tol * ref) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "a = " << a.transpose() << ", b = " << b.transpose()
                                       << ", |a−b| = " << err << " > " << tol * ref;
}

::testing::AssertionResult nearRotation(const Matrix3d& A, const Matrix3d& B, double tol) {
  const double err = (A - B).norm();
  if (err <= tol) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "‖A − B‖ = " << err << " > " << tol;
}

template <class F>
void expectInvalid(F&& f, const std::string& field) {
  try {
    f();
    ADD_FAILURE() << "expected InvalidInput(" << field << ")";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), field) << e.what();
  }
}

// Checks every documented property of a fitted curve.
void checkCurve(const RotationCurve& c, const Problem& p, double T, std::mt19937_64& rng) {
  const int m = static_cast<int>(p.waypoints.size());
  ASSERT_EQ(c.segmentCount(), m + 1);
  const double delta = c.segmentDuration();
  EXPECT_DOUBLE_EQ(delta, T / (m + 1));

  const RotationCurve::Sample start = c.eval(0.0);
  const RotationCurve::Sample end = c.eval(T);
  EXPECT_TRUE(nearRotation(start.R, p.R0, 1e-12));
  EXPECT_TRUE(near(start.omega, p.w0, 1e-12, 1.0));
  EXPECT_TRUE(nearRotation(end.R, p.Rg, 1e-9));
  EXPECT_TRUE(near(end.omega, p.wg, 1e-9, 1.0));

  // Rate scale of the curve, for relative tolerances.
  double rateScale = 1.0;
  for (int k = 0; k <= m; ++k) {
    rateScale = std::max(rateScale, c.evalInSegment(k, 0.0).omega.norm());
  }

  for (int i = 1; i <= m; ++i) {
    const RotationCurve::Sample left = c.evalInSegment(i - 1, delta);
    const RotationCurve::Sample right = c.evalInSegment(i, 0.0);
    const RotationCurve::Sample at = c.eval(i * delta);
    const Matrix3d& Ri = p.waypoints[static_cast<std::size_t>(i - 1)];
    EXPECT_TRUE(nearRotation(left.R, Ri, 1e-9)) << "knot " << i;
    EXPECT_TRUE(nearRotation(right.R, Ri, 1e-9)) << "knot " << i;
    EXPECT_TRUE(nearRotation(at.R, Ri, 1e-9)) << "knot " << i;
    EXPECT_TRUE(near(left.omega, right.omega, 1e-9, rateScale)) << "knot " << i;
  }

  // ω and ω̇ against central differences of R(t) and ω(t) inside the segments.
  std::uniform_real_distribution<double> frac(0.05, 0.95);
  const double eps = 1e-5 * delta;
  for (int k = 0; k <= m; ++k) {
    for (int trial = 0; trial < 3; ++trial) {
      const double t = (k + frac(rng)) * delta;
      const RotationCurve::Sample s = c.eval(t);
      EXPECT_LT((s.R.transpose() * s.R - Matrix3d::Identity()).norm(), 1e-12);
      const RotationCurve::Sample a = c.eval(t + eps);
      const RotationCurve::Sample b = c.eval(t - eps);
      const Vector3d omegaFd = so3::vee(s.R.transpose() * (a.R - b.R) / (2 * eps));
      const Vector3d omegaDotFd = (a.omega - b.omega) / (2 * eps);
      EXPECT_TRUE(near(s.omega, omegaFd, 1e-6, rateScale)) << "segment " << k << ", t = " << t;
      EXPECT_TRUE(near(s.omegaDot, omegaDotFd, 1e-6, rateScale / delta))
          << "segment " << k << ", t = " << t;
    }
  }
}

}  // namespace

TEST(RotationCurve, PassesThroughWaypointsWithContinuousRateForRandomProblems) {
  std::mt19937_64 rng(21);
  for (int m = 0; m <= 8; ++m) {
    for (int trial = 0; trial < 10; ++trial) {
      const double T = 20.0 + 10.0 * trial;
      const Problem p = randomProblem(m, 0.0, 2.5, rng);
      RotationCurve c;
      c.fit(p.R0, p.w0, p.waypoints, p.Rg, p.wg, T);
      SCOPED_TRACE("m = " + std::to_string(m) + ", trial " + std::to_string(trial));
      checkCurve(c, p, T, rng);
    }
  }
}

TEST(RotationCurve, HandlesRotationsNearPiBetweenWaypoints) {
  std::mt19937_64 rng(22);
  for (int m = 0; m <= 8; ++m) {
    for (int trial = 0; trial < 10; ++trial) {
      const double T = 5.0 * (m + 1);
      const Problem p = randomProblem(m, kPi - 0.05, kPi - 1e-4, rng);
      RotationCurve c;
      c.fit(p.R0, p.w0, p.waypoints, p.Rg, p.wg, T);
      SCOPED_TRACE("m = " + std::to_string(m) + ", trial " + std::to_string(trial));
      checkCurve(c, p, T, rng);
    }
  }
}

TEST(RotationCurve, ReproducesAUniformSpinExactly) {
  // Waypoints sampled from R(t) = exp(w t): the scheme must return that curve.
  const Vector3d w = Vector3d(0.3, -0.2, 0.5).normalized() * 0.4;
  const double T = 12.0;
  const int m = 5;
  const double delta = T / (m + 1);
  std::vector<Matrix3d> waypoints;
  for (int i = 1; i <= m; ++i) {
    waypoints.push_back(so3::exp(w * (i * delta)));
  }
  RotationCurve c;
  c.fit(Matrix3d::Identity(), w, waypoints, so3::exp(w * T), w, T);
  for (int i = 0; i <= 60; ++i) {
    const double t = T * i / 60.0;
    const RotationCurve::Sample s = c.eval(t);
    EXPECT_TRUE(nearRotation(s.R, so3::exp(w * t), 1e-12)) << t;
    EXPECT_TRUE(near(s.omega, w, 1e-12, 1.0)) << t;
    EXPECT_LT(s.omegaDot.norm(), 1e-12) << t;
  }
}

TEST(RotationCurve, IdentityRestToRestStaysAtRest) {
  RotationCurve c;
  c.fit(Matrix3d::Identity(), Vector3d::Zero(), std::vector<Matrix3d>(3, Matrix3d::Identity()),
        Matrix3d::Identity(), Vector3d::Zero(), 8.0);
  for (double t : {0.0, 1.0, 2.0, 4.5, 8.0}) {
    const RotationCurve::Sample s = c.eval(t);
    EXPECT_TRUE(nearRotation(s.R, Matrix3d::Identity(), 1e-15));
    EXPECT_EQ(s.omega, Vector3d::Zero());
    EXPECT_EQ(s.omegaDot, Vector3d::Zero());
  }
}

TEST(RotationCurve, QuaternionOverloadMatchesMatrixOverload) {
  std::mt19937_64 rng(23);
  const Problem p = randomProblem(4, 0.2, 2.0, rng);
  std::vector<Quaterniond> q;
  for (const Matrix3d& R : p.waypoints) {
    Quaterniond qi = so3::toQuaternion(R);
    qi.coeffs() *= 2.5;  // not unit: normalised by fit
    q.push_back(qi);
  }
  RotationCurve a, b;
  a.fit(p.R0, p.w0, p.waypoints, p.Rg, p.wg, 25.0);
  b.fit(p.R0, p.w0, q.data(), static_cast<int>(q.size()), p.Rg, p.wg, 25.0);
  for (double t : {0.0, 3.0, 7.5, 12.0, 19.9, 25.0}) {
    const RotationCurve::Sample sa = a.eval(t);
    const RotationCurve::Sample sb = b.eval(t);
    EXPECT_TRUE(nearRotation(sa.R, sb.R, 1e-12));
    EXPECT_TRUE(near(sa.omega, sb.omega, 1e-11, 1.0));
    EXPECT_TRUE(near(sa.omegaDot, sb.omegaDot, 1e-10, 1.0));
  }
}

TEST(RotationCurve, RefitOverwritesPreviousCurve) {
  std::mt19937_64 rng(24);
  const Problem p1 = randomProblem(6, 0.2, 2.0, rng);
  const Problem p2 = randomProblem(2, 0.2, 2.0, rng);
  RotationCurve c;
  c.fit(p1.R0, p1.w0, p1.waypoints, p1.Rg, p1.wg, 30.0);
  c.fit(p2.R0, p2.w0, p2.waypoints, p2.Rg, p2.wg, 9.0);
  checkCurve(c, p2, 9.0, rng);
  c.fit(p1.R0, p1.w0, p1.waypoints, p1.Rg, p1.wg, 30.0);
  checkCurve(c, p1, 30.0, rng);
}

TEST(RotationCurve, SegmentAtFollowsTheKnotConvention) {
  RotationCurve c;
  c.fit(Matrix3d::Identity(), Vector3d::Zero(), std::vector<Matrix3d>(6, Matrix3d::Identity()),
        Matrix3d::Identity(), Vector3d::Zero(), 0.7);
  ASSERT_EQ(c.segmentCount(), 7);
  for (int i = 0; i <= 6; ++i) {
    EXPECT_EQ(c.segmentAt(i * c.segmentDuration()), i);
  }
  EXPECT_EQ(c.segmentAt(0.7), 6);
  EXPECT_EQ(c.segmentAt(5.0), 6);
  EXPECT_EQ(c.segmentAt(-1.0), 0);
  EXPECT_EQ(c.segmentAt(kNan), 0);
}

TEST(RotationCurve, InvalidInputThrowsNamingTheField) {
  const Matrix3d I = Matrix3d::Identity();
  const Vector3d z = Vector3d::Zero();
  const std::vector<Matrix3d> one{so3::exp(Vector3d(0.1, 0.2, 0.3))};
  RotationCurve c;
  expectInvalid([&] { c.fit(I, z, one, I, z, 0.0); }, "horizon");
  expectInvalid([&] { c.fit(I, z, one, I, z, -2.0); }, "horizon");
  expectInvalid([&] { c.fit(I, z, one, I, z, kNan); }, "horizon");
  expectInvalid([&] { c.fit(1.01 * I, z, one, I, z, 5.0); }, "R0");
  Matrix3d nan = I;
  nan(1, 2) = kNan;
  expectInvalid([&] { c.fit(nan, z, one, I, z, 5.0); }, "R0");
  expectInvalid([&] { c.fit(I, z, one, -I, z, 5.0); }, "Rg");  // det −1
  Matrix3d shear = I;
  shear(0, 1) = 1e-3;
  expectInvalid([&] { c.fit(I, z, {I, shear}, I, z, 5.0); }, "waypoints");
  expectInvalid([&] { c.fit(I, z, {nan}, I, z, 5.0); }, "waypoints");
  expectInvalid([&] { c.fit(I, Vector3d(kNan, 0, 0), one, I, z, 5.0); }, "w0");
  expectInvalid([&] { c.fit(I, z, one, I, Vector3d(0, 0, kNan), 5.0); }, "wg");

  const Quaterniond q[2] = {Quaterniond::Identity(), Quaterniond(0, 0, 0, 0)};
  expectInvalid([&] { c.fit(I, z, q, 2, I, z, 5.0); }, "waypoints");
  const Quaterniond qn(kNan, 0, 0, 1);
  expectInvalid([&] { c.fit(I, z, &qn, 1, I, z, 5.0); }, "waypoints");
  expectInvalid([&] { c.fit(I, z, q, -1, I, z, 5.0); }, "waypoints");
  expectInvalid([&] { c.fit(I, z, nullptr, 2, I, z, 5.0); }, "waypoints");
  EXPECT_NO_THROW(c.fit(I, z, nullptr, 0, I, z, 5.0));

  expectInvalid([] { RotationCurve().eval(0.0); }, "segment");
  c.fit(I, z, one, I, z, 5.0);
  expectInvalid([&] { c.evalInSegment(2, 0.0); }, "segment");
}
