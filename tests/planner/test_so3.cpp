#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "planner/errors.hpp"
#include "planner/so3.hpp"

namespace so3 = cubeplan::planner::so3;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

Vector3d randomAxis(std::mt19937_64& rng) {
  std::normal_distribution<double> n;
  Vector3d a(n(rng), n(rng), n(rng));
  return a.normalized();
}

// Angles spread over (0, π] plus clusters within 1e-6 of 0 and of π.
std::vector<Vector3d> testVectors() {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vector3d> out;
  for (int i = 0; i < 200; ++i) {
    out.push_back(randomAxis(rng) * (std::numbers::pi * u(rng)));
    out.push_back(randomAxis(rng) * (1e-6 * u(rng)));
    out.push_back(randomAxis(rng) * (std::numbers::pi - 1e-6 * u(rng)));
  }
  out.push_back(Vector3d::Zero());
  out.push_back(Vector3d(std::numbers::pi, 0, 0));
  out.push_back(Vector3d(0, 0, -std::numbers::pi));
  return out;
}

}  // namespace

TEST(So3, HatVeeAreInverseAndHatIsCrossProduct) {
  const Vector3d a(0.3, -1.2, 2.0), b(-0.7, 0.4, 0.9);
  EXPECT_TRUE((so3::hat(a) * b).isApprox(a.cross(b), 1e-15));
  EXPECT_TRUE(so3::vee(so3::hat(a)).isApprox(a, 1e-15));
}

TEST(So3, ExpIsARotation) {
  for (const Vector3d& r : testVectors()) {
    const Matrix3d R = so3::exp(r);
    EXPECT_LT((R.transpose() * R - Matrix3d::Identity()).norm(), 1e-14);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
  }
}

TEST(So3, ExpOfLogRecoversRotationIncludingNearZeroAndPi) {
  for (const Vector3d& r : testVectors()) {
    const Matrix3d R = so3::exp(r);
    const Vector3d l = so3::log(R);
    EXPECT_LE(l.norm(), std::numbers::pi + 1e-12);
    EXPECT_LT((so3::exp(l) - R).norm(), 1e-12) << "r = " << r.transpose();
    // Below π the logarithm is unique: it must return r itself.
    if (r.norm() < std::numbers::pi - 1e-3) {
      EXPECT_LT((l - r).norm(), 1e-12) << "r = " << r.transpose();
    }
  }
}

TEST(So3, LogNearZeroKeepsRelativePrecision) {
  const Vector3d r(3e-9, -1e-9, 2e-9);
  EXPECT_LT((so3::log(so3::exp(r)) - r).norm(), 1e-15 * 1e-8 + 1e-22);
}

TEST(So3, DexpIsTheDerivativeOfExp) {
  // d/dε exp(r + ε δ) exp(r)⁻¹ at ε = 0 equals hat(dexp(r) δ)  (15).
  std::mt19937_64 rng(11);
  for (const Vector3d& r : testVectors()) {
    if (r.norm() > std::numbers::pi - 1e-3)
      continue;  // the chart is fine there but keep
                 // the finite difference well inside
    const Vector3d delta = randomAxis(rng);
    const double eps = 1e-6;
    const Matrix3d dR = (so3::exp(r + eps * delta) - so3::exp(r - eps * delta)) / (2 * eps);
    const Vector3d numeric = so3::vee(dR * so3::exp(r).transpose());
    EXPECT_LT((numeric - so3::dexp(r) * delta).norm(), 1e-8) << "r = " << r.transpose();
  }
}

TEST(So3, DexpInvInvertsDexp) {
  for (const Vector3d& r : testVectors()) {
    const Matrix3d P = so3::dexpInv(r) * so3::dexp(r);
    EXPECT_LT((P - Matrix3d::Identity()).norm(), 1e-11) << "r = " << r.transpose();
  }
}

TEST(So3, BodyRateMatchesFiniteDifferences) {
  // R(t) = exp(r(t)), r(t) = a + b t + c t²: compare ω and ω̇ with differences of R.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n;
  for (int i = 0; i < 100; ++i) {
    const double scale = (i % 3 == 0) ? 1e-4 : 1.0;
    const Vector3d a = scale * Vector3d(n(rng), n(rng), n(rng));
    const Vector3d b(n(rng), n(rng), n(rng)), c(n(rng), n(rng), n(rng));
    auto r = [&](double t) -> Vector3d { return a + b * t + c * t * t; };
    auto omegaFd = [&](double t) {
      const double h = 1e-6;
      const Matrix3d R = so3::exp(r(t));
      const Matrix3d dR = (so3::exp(r(t + h)) - so3::exp(r(t - h))) / (2 * h);
      return so3::vee(R.transpose() * dR);
    };
    const so3::BodyRate br = so3::bodyRate(r(0), b, 2 * c);
    EXPECT_LT((br.omega - omegaFd(0)).norm(), 1e-7);
    const double h = 1e-4;
    const Vector3d wdot = (omegaFd(h) - omegaFd(-h)) / (2 * h);
    EXPECT_LT((br.omegaDot - wdot).norm(), 1e-5);
  }
}

TEST(So3, QuaternionRoundTrip) {
  for (const Vector3d& r : testVectors()) {
    const Matrix3d R = so3::exp(r);
    const Eigen::Quaterniond q = so3::toQuaternion(R);
    EXPECT_GE(q.w(), 0.0);
    EXPECT_LT((so3::fromQuaternion(q) - R).norm(), 1e-14);
  }
}

TEST(So3, ZeroQuaternionIsRejectedWithFieldName) {
  try {
    so3::fromQuaternion(Eigen::Quaterniond(0, 0, 0, 0), "start.orientation");
    FAIL() << "expected InvalidInput";
  } catch (const cubeplan::planner::InvalidInput& e) {
    EXPECT_EQ(e.field(), "start.orientation");
    EXPECT_NE(std::string(e.what()).find("start.orientation"), std::string::npos);
  }
}

// The one rotation test: rotations pass; a reflection, a matrix stretched past the
// tolerance, and non-finite entries do not. The tolerance is on ‖RᵀR − I‖_F: stretching
// one axis by 1 + ε gives ‖RᵀR − I‖_F = 2ε + ε², so ε = 0.4e-6 passes and ε = 0.6e-6 not.
TEST(So3, IsRotationAcceptsRotationsAndRejectsReflectionsStretchesAndNonFinite) {
  for (const Vector3d& v : testVectors()) {
    const Matrix3d R = so3::exp(v);
    ASSERT_TRUE(so3::isRotation(R)) << v.transpose();
    EXPECT_FALSE(so3::isRotation(-R)) << v.transpose();  // det −1
    Matrix3d inside = R, outside = R;
    inside.col(1) *= 1.0 + 0.4e-6;
    outside.col(1) *= 1.0 + 0.6e-6;
    EXPECT_TRUE(so3::isRotation(inside)) << v.transpose();
    EXPECT_FALSE(so3::isRotation(outside)) << v.transpose();
  }
  for (const double bad : {std::nan(""), std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity()}) {
    for (int i = 0; i < 9; ++i) {
      Matrix3d R = Matrix3d::Identity();
      R(i / 3, i % 3) = bad;
      EXPECT_FALSE(so3::isRotation(R)) << "entry " << i << " = " << bad;
    }
  }
}
