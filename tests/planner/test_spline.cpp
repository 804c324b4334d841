#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "planner/errors.hpp"
#include "planner/spline.hpp"

using cubeplan::planner::Continuity;
using cubeplan::planner::InvalidInput;
using cubeplan::planner::PositionCurve;
using cubeplan::planner::PositionSplineModel;
using Eigen::Matrix3Xd;
using Eigen::Vector3d;

namespace {

struct Data {
  Vector3d x0, v0, xg, vg;
  Matrix3Xd waypoints;
};

Data randomData(int m, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  auto vec = [&] { return Vector3d(u(rng), u(rng), u(rng)); };
  Data d;
  d.x0 = vec();
  d.v0 = 0.1 * vec();
  d.xg = vec();
  d.vg = 0.1 * vec();
  d.waypoints.resize(3, m);
  for (int i = 0; i < m; ++i) {
    d.waypoints.col(i) = vec();
  }
  return d;
}

int order(Continuity c) {
  return static_cast<int>(c);
}

// ‖a − b‖ ≤ tol · max(‖a‖, ‖b‖, scale).
::testing::AssertionResult near(const Vector3d& a, const Vector3d& b, double tol, double scale) {
  const double err = (a - b).norm();
  const double ref = std::max({a.norm(), b.norm(), scale});
  if (err <= tol * ref) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "a = " << a.transpose() << ", b = " << b.transpose()
                                       << ", |a−b| = " << err << " > " << tol * ref;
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

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

class SplineAllCases : public ::testing::TestWithParam<std::tuple<int, Continuity>> {};

}  // namespace

TEST_P(SplineAllCases, InterpolatesMeetsBoundaryAndIsSmoothToTheRequiredOrder) {
  const auto [m, continuity] = GetParam();
  std::mt19937_64 rng(100 + m + 17 * order(continuity));
  const double T = 120.0;
  const PositionSplineModel model(m, T, continuity);
  ASSERT_EQ(model.waypointCount(), m);
  ASSERT_EQ(model.segmentCount(), m + 1);
  ASSERT_DOUBLE_EQ(model.segmentDuration(), T / (m + 1));
  const double delta = model.segmentDuration();

  for (int trial = 0; trial < 5; ++trial) {
    const Data d = randomData(m, rng);
    const PositionCurve c = model.fit(d.x0, d.v0, d.waypoints, d.xg, d.vg);
    ASSERT_EQ(c.segmentCount(), m + 1);
    EXPECT_DOUBLE_EQ(c.horizon(), T);
    const double xs = 10.0;        // position scale
    const double vs = xs / delta;  // derivative scale per order

    EXPECT_TRUE(near(c.eval(0.0), d.x0, 1e-12, xs));
    EXPECT_TRUE(near(c.eval(0.0, 1), d.v0, 1e-10, vs));
    EXPECT_TRUE(near(c.eval(T), d.xg, 1e-12, xs));
    EXPECT_TRUE(near(c.eval(T, 1), d.vg, 1e-10, vs));

    // Cubic segments have no h⁴ term.
    EXPECT_EQ(c.coefficients(0).col(4), Vector3d::Zero());
    if (continuity == Continuity::C2) {
      for (int k = 0; k <= m; ++k) {
        EXPECT_EQ(c.coefficients(k).col(4), Vector3d::Zero());
      }
    }

    const int p = order(continuity);
    for (int i = 1; i <= m; ++i) {
      Vector3d left[5], right[5];
      c.evalInSegment(i - 1, delta, left, 4);
      c.evalInSegment(i, 0.0, right, 4);
      EXPECT_TRUE(near(left[0], d.waypoints.col(i - 1), 1e-9, xs)) << "knot " << i;
      EXPECT_TRUE(near(right[0], d.waypoints.col(i - 1), 1e-9, xs)) << "knot " << i;
      EXPECT_TRUE(near(c.eval(i * delta), d.waypoints.col(i - 1), 1e-9, xs)) << "knot " << i;
      double scale = xs;
      for (int n = 1; n <= p; ++n) {
        scale /= delta;
        EXPECT_TRUE(near(left[n], right[n], 1e-8, scale)) << "knot " << i << ", order " << n;
      }
      // The next derivative jumps: a lower degree could not meet the conditions.
      scale /= delta;
      EXPECT_GT((left[p + 1] - right[p + 1]).norm(), 1e-6 * scale)
          << "knot " << i << ", order " << p + 1;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Spline, SplineAllCases,
                         ::testing::Combine(::testing::Range(0, 9),
                                            ::testing::Values(Continuity::C2, Continuity::C3)),
                         [](const auto& info) {
                           return "m" + std::to_string(std::get<0>(info.param)) +
                                  (std::get<1>(info.param) == Continuity::C2 ? "_C2" : "_C3");
                         });

TEST(Spline, ManyWaypointsStayAccurate) {
  // The global solve keeps its accuracy where sequential shooting would not.
  std::mt19937_64 rng(5);
  for (Continuity cont : {Continuity::C2, Continuity::C3}) {
    for (int m : {16, 32, 64}) {
      const PositionSplineModel model(m, 1000.0, cont);
      const Data d = randomData(m, rng);
      const PositionCurve c = model.fit(d.x0, d.v0, d.waypoints, d.xg, d.vg);
      const double delta = model.segmentDuration();
      EXPECT_TRUE(near(c.eval(1000.0), d.xg, 1e-9, 10.0)) << m;
      EXPECT_TRUE(near(c.eval(1000.0, 1), d.vg, 1e-9, 10.0 / delta)) << m;
      EXPECT_TRUE(near(c.eval(0.0, 1), d.v0, 1e-9, 10.0 / delta)) << m;
      for (int i = 1; i <= m; ++i) {
        Vector3d left[4], right[4];
        c.evalInSegment(i - 1, delta, left, 3);
        c.evalInSegment(i, 0.0, right, 3);
        EXPECT_TRUE(near(left[0], d.waypoints.col(i - 1), 1e-9, 10.0)) << m << " knot " << i;
        EXPECT_TRUE(near(right[0], d.waypoints.col(i - 1), 1e-9, 10.0)) << m << " knot " << i;
        double scale = 10.0;
        for (int n = 1; n <= order(cont); ++n) {
          scale /= delta;
          EXPECT_TRUE(near(left[n], right[n], 1e-8, scale)) << m << " knot " << i;
        }
      }
    }
  }
}

TEST(Spline, RestToRestSingleSegmentIsTheSmoothstepCubic) {
  const Vector3d a(1.0, -2.0, 3.0), b(4.0, 2.0, -1.0);
  const double T = 50.0;
  for (Continuity cont : {Continuity::C2, Continuity::C3}) {
    const PositionSplineModel model(0, T, cont);
    const PositionCurve c = model.fit(a, Vector3d::Zero(), Matrix3Xd(3, 0), b, Vector3d::Zero());
    for (int i = 0; i <= 20; ++i) {
      const double t = T * i / 20.0;
      const double s = t / T;
      const Vector3d x = a + (b - a) * (3 * s * s - 2 * s * s * s);
      const Vector3d v = (b - a) * (6 * s - 6 * s * s) / T;
      const Vector3d acc = (b - a) * (6 - 12 * s) / (T * T);
      const Vector3d jerk = (b - a) * (-12.0) / (T * T * T);
      EXPECT_TRUE(near(c.eval(t), x, 1e-13, 1.0));
      EXPECT_TRUE(near(c.eval(t, 1), v, 1e-12, 1.0 / T));
      EXPECT_TRUE(near(c.eval(t, 2), acc, 1e-12, 1.0 / (T * T)));
      EXPECT_TRUE(near(c.eval(t, 3), jerk, 1e-12, 1.0 / (T * T * T)));
      EXPECT_EQ(c.eval(t, 4), Vector3d::Zero());
    }
  }
}

TEST(Spline, DerivativesMatchFiniteDifferences) {
  std::mt19937_64 rng(9);
  const PositionSplineModel model(4, 60.0, Continuity::C3);
  const Data d = randomData(4, rng);
  const PositionCurve c = model.fit(d.x0, d.v0, d.waypoints, d.xg, d.vg);
  const double eps = 1e-4;
  for (double t : {3.0, 17.5, 31.0, 44.2, 58.0}) {
    for (int n = 0; n < 4; ++n) {
      const Vector3d fd = (c.eval(t + eps, n) - c.eval(t - eps, n)) / (2 * eps);
      EXPECT_TRUE(near(c.eval(t, n + 1), fd, 1e-6, 1e-3)) << "t = " << t << ", n = " << n;
    }
  }
}

TEST(Spline, SegmentAtFollowsTheKnotConvention) {
  const PositionSplineModel model(4, 10.0, Continuity::C2);  // Δ = 2
  std::mt19937_64 rng(1);
  const Data d = randomData(4, rng);
  const PositionCurve c = model.fit(d.x0, d.v0, d.waypoints, d.xg, d.vg);
  EXPECT_EQ(c.segmentAt(0.0), 0);
  EXPECT_EQ(c.segmentAt(-3.0), 0);
  EXPECT_EQ(c.segmentAt(kNan), 0);
  EXPECT_EQ(c.segmentAt(1.999), 0);
  for (int i = 1; i <= 4; ++i) {
    EXPECT_EQ(c.segmentAt(i * model.segmentDuration()), i);
  }
  EXPECT_EQ(c.segmentAt(9.999), 4);
  EXPECT_EQ(c.segmentAt(10.0), 4);
  EXPECT_EQ(c.segmentAt(11.0), 4);

  // Knots that are not exactly representable (Δ = 0.7/7 = 0.1).
  const PositionSplineModel odd(6, 0.7, Continuity::C3);
  const Data e = randomData(6, rng);
  const PositionCurve co = odd.fit(e.x0, e.v0, e.waypoints, e.xg, e.vg);
  for (int i = 0; i <= 6; ++i) {
    EXPECT_EQ(co.segmentAt(i * odd.segmentDuration()), i);
  }
  EXPECT_EQ(co.segmentAt(0.7), 6);
}

TEST(Spline, RefitReusesStorageAndOverwritesTheCurve) {
  std::mt19937_64 rng(3);
  const PositionSplineModel model(5, 30.0, Continuity::C3);
  PositionCurve c;
  const Data a = randomData(5, rng);
  const Data b = randomData(5, rng);
  model.fit(a.x0, a.v0, a.waypoints, a.xg, a.vg, c);
  const double* storage = c.coefficients(0).data();
  model.fit(b.x0, b.v0, b.waypoints, b.xg, b.vg, c);
  EXPECT_EQ(c.coefficients(0).data(), storage);
  const PositionCurve fresh = model.fit(b.x0, b.v0, b.waypoints, b.xg, b.vg);
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(c.coefficients(k), fresh.coefficients(k));
  }
}

TEST(Spline, BadInputThrowsNamingTheField) {
  expectInvalid([] { PositionSplineModel(-1, 10.0, Continuity::C2); }, "m");
  expectInvalid([] { PositionSplineModel(100000, 10.0, Continuity::C2); }, "m");
  expectInvalid([] { PositionSplineModel(2, 0.0, Continuity::C2); }, "horizon");
  expectInvalid([] { PositionSplineModel(2, -1.0, Continuity::C3); }, "horizon");
  expectInvalid([] { PositionSplineModel(2, kNan, Continuity::C3); }, "horizon");
  expectInvalid(
      [] { PositionSplineModel(2, std::numeric_limits<double>::infinity(), Continuity::C3); },
      "horizon");
  expectInvalid([] { PositionSplineModel(2, 1.0, static_cast<Continuity>(4)); }, "continuity");

  const PositionSplineModel model(2, 10.0, Continuity::C3);
  std::mt19937_64 rng(2);
  const Data d = randomData(2, rng);
  const Vector3d bad(0.0, kNan, 0.0);
  expectInvalid([&] { model.fit(bad, d.v0, d.waypoints, d.xg, d.vg); }, "x0");
  expectInvalid([&] { model.fit(d.x0, bad, d.waypoints, d.xg, d.vg); }, "v0");
  expectInvalid([&] { model.fit(d.x0, d.v0, d.waypoints, bad, d.vg); }, "xg");
  expectInvalid([&] { model.fit(d.x0, d.v0, d.waypoints, d.xg, bad); }, "vg");
  Matrix3Xd w = d.waypoints;
  w(2, 1) = kNan;
  expectInvalid([&] { model.fit(d.x0, d.v0, w, d.xg, d.vg); }, "waypoints");
  expectInvalid([&] { model.fit(d.x0, d.v0, Matrix3Xd(3, 3), d.xg, d.vg); }, "waypoints");
  expectInvalid([&] { model.fit(d.x0, d.v0, Matrix3Xd(3, 0), d.xg, d.vg); }, "waypoints");

  const PositionCurve c = model.fit(d.x0, d.v0, d.waypoints, d.xg, d.vg);
  expectInvalid([&] { c.eval(1.0, 5); }, "derivative");
  expectInvalid([&] { c.eval(1.0, -1); }, "derivative");
  expectInvalid([&] { c.coefficients(3); }, "segment");
  Vector3d out[5];
  expectInvalid([&] { c.evalInSegment(-1, 0.0, out, 2); }, "segment");
  expectInvalid([&] { PositionCurve().eval(0.0); }, "segment");
}

TEST(PositionSplineModel, SetHorizonIsTheModelConstructedForThatHorizon) {
  // A free horizon moves one model from T to T sample by sample: the rescaled map must be
  // the constructed one exactly, whatever horizons it went through before.
  std::mt19937_64 rng(11);
  for (const Continuity cont : {Continuity::C2, Continuity::C3}) {
    for (const int m : {0, 1, 4, 9}) {
      const Data d = randomData(m, rng);
      PositionSplineModel moved(m, 300.0, cont);
      for (const double T : {47.5, 600.0, 0.5, 123.25}) {
        moved.setHorizon(T);
        const PositionSplineModel built(m, T, cont);
        EXPECT_EQ(moved.horizon(), T);
        EXPECT_EQ(moved.segmentDuration(), built.segmentDuration());
        const PositionCurve a = moved.fit(d.x0, d.v0, d.waypoints, d.xg, d.vg);
        const PositionCurve b = built.fit(d.x0, d.v0, d.waypoints, d.xg, d.vg);
        for (int k = 0; k <= m; ++k) {
          EXPECT_EQ(a.coefficients(k), b.coefficients(k)) << "m = " << m << ", T = " << T;
        }
      }
      EXPECT_THROW(moved.setHorizon(0.0), InvalidInput);
      EXPECT_THROW(moved.setHorizon(std::numeric_limits<double>::quiet_NaN()), InvalidInput);
      EXPECT_EQ(moved.horizon(), 123.25);  // a rejected horizon changes nothing
    }
  }
}
