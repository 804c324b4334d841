#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <thread>

#include "planner/environment.hpp"
#include "planner/errors.hpp"
#include "planner/inversion.hpp"
#include "planner/polyhedron_gravity.hpp"
#include "planner/verification.hpp"
#include "polyhedra.hpp"

namespace cp = cubeplan::planner;
namespace ct = cubeplan::testing;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

constexpr double kG = cp::PolyhedronGravity::kGravitationalConstant;
constexpr double kDensity = 2000.0;

cp::PolyhedronGravity make(const ct::Polyhedron& p, double density = kDensity, double gm = 0.0,
                           double spacing = 0.25) {
  return cp::PolyhedronGravity(p.vertices, p.triangles, density, gm, spacing);
}

// Nagy's closed form for the attraction of the homogeneous prism [lo, hi] at p
// (a = ∇U, U = Gρ∫dV/r): a_z = −Gρ Σ s_i s_j s_k F(ξ_i, η_j, ζ_k) with
// F(a, b, c) = a ln(b + r) + b ln(a + r) − c atan(ab/(cr)), s = −1 at the lower bound and
// +1 at the upper, ξ = X − p_x …; a_x and a_y by permuting the axes.
Vector3d nagy(const Vector3d& lo, const Vector3d& hi, const Vector3d& p, double gRho) {
  auto F = [](double a, double b, double c) {
    const double r = std::sqrt(a * a + b * b + c * c);
    double v = 0.0;
    if (a != 0.0)
      v += a * std::log(b + r);
    if (b != 0.0)
      v += b * std::log(a + r);
    if (c != 0.0)
      v -= c * std::atan(a * b / (c * r));
    return v;
  };
  Vector3d a = Vector3d::Zero();
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) {
      for (int k = 0; k < 2; ++k) {
        const double s = (i ? 1.0 : -1.0) * (j ? 1.0 : -1.0) * (k ? 1.0 : -1.0);
        const double x = (i ? hi.x() : lo.x()) - p.x();
        const double y = (j ? hi.y() : lo.y()) - p.y();
        const double z = (k ? hi.z() : lo.z()) - p.z();
        a.x() -= s * F(y, z, x);
        a.y() -= s * F(x, z, y);
        a.z() -= s * F(x, y, z);
      }
    }
  }
  return gRho * a;
}

Vector3d randomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> n;
  return Vector3d(n(rng), n(rng), n(rng)).normalized();
}

}  // namespace

// A fine polyhedral sphere (5120 faces) is a point mass far away: its lowest non-zero
// harmonic beyond the monopole is of degree 6 (icosahedral symmetry), ~ (R/r)⁶ ≈ 1e-6 of
// a tiny coefficient at 10 radii. The mass is the polyhedron's own (ρ × its volume).
TEST(PolyhedronGravity, FineSphereIsAPointMassAtTenRadii) {
  const cp::PolyhedronGravity g = make(ct::icosphere(4, 1.0));
  EXPECT_EQ(g.faceCount(), 5120U);
  EXPECT_NEAR(g.volume(), 4.0 / 3.0 * std::numbers::pi, 0.01 * 4.0);
  EXPECT_LT(g.centerOfMass().norm(), 1e-12);
  std::mt19937_64 rng(3);
  for (int k = 0; k < 20; ++k) {
    const Vector3d x = 10.0 * randomUnit(rng);
    const Vector3d pointMass = -g.gm() * x / std::pow(x.norm(), 3);
    const cp::GravitySample s = g.evaluate(x);
    EXPECT_LT((s.acceleration - pointMass).norm() / pointMass.norm(), 1e-6) << x.transpose();
    EXPECT_NEAR(s.potential, g.gm() / x.norm(), 1e-6 * g.gm() / x.norm());
    EXPECT_LT((g.acceleration(x) - s.acceleration).norm(), 1e-15 * pointMass.norm());
  }
}

// gm instead of the density: the same field scaled.
TEST(PolyhedronGravity, GmGivesTheDensity) {
  const ct::Polyhedron p = ct::box(Vector3d(-1, -2, -3), Vector3d(1, 2, 3));
  const cp::PolyhedronGravity g = make(p, 0.0, 1e-3);
  EXPECT_NEAR(g.volume(), 48.0, 1e-12);
  EXPECT_NEAR(g.gm(), 1e-3, 1e-18);
  EXPECT_NEAR(g.density(), 1e-3 / 48.0 / kG, 1e-6);
}

// The box is a homogeneous rectangular prism: Werner–Scheeres and Nagy's closed form agree
// on its surface (face interiors), inside and outside, to rounding.
TEST(PolyhedronGravity, BoxMatchesNagysPrismAtItsSurface) {
  const Vector3d lo(-0.7, -1.1, 0.2), hi(1.3, 0.4, 0.9);
  const cp::PolyhedronGravity g = make(ct::box(lo, hi));
  const double gRho = kG * kDensity;
  // The Nagy implementation itself: a point mass far away.
  const Vector3d far(40.0, -30.0, 55.0), c = 0.5 * (lo + hi);
  const Vector3d pm = -g.gm() * (far - c) / std::pow((far - c).norm(), 3);
  EXPECT_LT((nagy(lo, hi, far, gRho) - pm).norm() / pm.norm(), 1e-3);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.05, 0.95);
  int checked = 0;
  for (int face = 0; face < 6; ++face) {
    for (int k = 0; k < 10; ++k) {
      const int axis = face / 2;
      Vector3d p = lo + Vector3d(u(rng), u(rng), u(rng)).cwiseProduct(hi - lo);
      p[axis] = face % 2 ? hi[axis] : lo[axis];
      const Vector3d ref = nagy(lo, hi, p, gRho);
      const Vector3d a = g.evaluate(p).acceleration;
      EXPECT_LT((a - ref).norm(), 1e-10 * ref.norm()) << "face " << face << " at " << p.transpose();
      ++checked;
    }
  }
  for (const Vector3d& p :
       {Vector3d(0.1, -0.3, 0.5), Vector3d(2.0, 1.0, -1.0), Vector3d(0.3, 0.0, 1.5)}) {
    const Vector3d ref = nagy(lo, hi, p, gRho);
    EXPECT_LT((g.evaluate(p).acceleration - ref).norm(), 1e-10 * ref.norm()) << p.transpose();
  }
  EXPECT_EQ(checked, 60);
}

// ∇²U = −4πGρ inside, 0 outside: the solid-angle sum, the trace of the analytic gradient
// and the divergence of the acceleration by central differences all agree.
TEST(PolyhedronGravity, LaplacianIsMinusFourPiGRhoInsideAndZeroOutside) {
  const cp::PolyhedronGravity g = make(ct::icosphere(2, 2.0, Vector3d(0.3, -0.2, 0.1)));
  const double inside = -4.0 * std::numbers::pi * kG * kDensity;
  std::mt19937_64 rng(5);
  for (int k = 0; k < 40; ++k) {
    const bool in = k % 2 == 0;
    const Vector3d x = Vector3d(0.3, -0.2, 0.1) + (in ? 1.5 : 2.6 + k * 0.1) * randomUnit(rng);
    const cp::GravitySample s = g.evaluate(x);
    const double expect = in ? inside : 0.0;
    EXPECT_NEAR(s.laplacian, expect, 1e-9 * std::abs(inside)) << x.transpose();
    EXPECT_NEAR(s.gradient.trace(), expect, 1e-9 * std::abs(inside)) << x.transpose();
    const double h = 1e-4;
    double div = 0.0;
    Matrix3d fd;
    for (int i = 0; i < 3; ++i) {
      const Vector3d d = h * Vector3d::Unit(i);
      fd.col(i) = (g.acceleration(x + d) - g.acceleration(x - d)) / (2.0 * h);
      div += fd(i, i);
    }
    EXPECT_NEAR(div, expect, 1e-6 * std::abs(inside));
    EXPECT_LT((fd - s.gradient).norm(), 1e-6 * std::abs(inside));
    EXPECT_LT((s.gradient - s.gradient.transpose()).norm(), 1e-12 * std::abs(inside));
  }
}

// Across a face the acceleration is continuous and its gradient jumps by 4πGρ n nᵀ.
TEST(PolyhedronGravity, ContinuousAcrossAFace) {
  const ct::Polyhedron p = ct::icosphere(2, 1.0);
  const cp::PolyhedronGravity g = make(p);
  const double scale = 4.0 * std::numbers::pi * kG * kDensity;
  for (std::size_t f = 0; f < p.triangles.size(); f += 37) {
    const Vector3d a = p.vertices[p.triangles[f][0]], b = p.vertices[p.triangles[f][1]],
                   c = p.vertices[p.triangles[f][2]];
    const Vector3d n = (b - a).cross(c - a).normalized();
    const Vector3d centre = (0.2 * a + 0.3 * b + 0.5 * c);
    for (double eps : {1e-3, 1e-6, 1e-9}) {
      const cp::GravitySample out = g.evaluate(centre + eps * n);
      const cp::GravitySample in = g.evaluate(centre - eps * n);
      // |Δa| ≤ ‖∇a‖ · 2ε on either side.
      EXPECT_LT((out.acceleration - in.acceleration).norm(), 4.0 * scale * eps + 1e-14)
          << "face " << f << " eps " << eps;
      EXPECT_NEAR(out.potential, in.potential, 1e-12 + scale * eps);
      if (eps <= 1e-6) {
        EXPECT_LT((out.gradient - in.gradient - scale * n * n.transpose()).norm(),
                  1e-3 * scale + 20.0 * scale * eps);
      }
    }
  }
}

// The cached field: within a stated error of the exact one near a body's surface and
// consistent with its own derivatives (the flatness map differentiates it).
TEST(PolyhedronGravity, CachedFieldIsCloseAndSelfConsistent) {
  const ct::Polyhedron p = ct::icosphere(3, 50.0);
  const cp::PolyhedronGravity g = make(p, kDensity, 0.0, 0.25);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0.05, 5.0);
  // Points from 5 cm to 5 m above the surface (the sphere's faces are ~5 m across; its
  // surface lies within 0.1 m of radius 50). Cells that straddle the surface see the
  // gradient's jump there, 4πGρ n nᵀ: their error is larger.
  double worstNear = 0.0, worstFar = 0.0, scale = 0.0;
  for (int k = 0; k < 1000; ++k) {
    const double height = u(rng);
    const Vector3d x = (50.0 + height) * randomUnit(rng);
    const Vector3d exact = g.acceleration(x);
    const Vector3d cached = g.smoothAcceleration(x);
    double& worst = height < 0.6 ? worstNear : worstFar;
    worst = std::max(worst, (exact - cached).norm());
    scale = std::max(scale, exact.norm());
    const cp::SmoothGravity s = g.smooth(x);
    EXPECT_EQ(s.acceleration, cached);
    if (k % 5 != 0) {
      continue;  // the derivatives on every fifth point
    }
    const double h = 1e-5;
    for (int j = 0; j < 3; ++j) {
      const Vector3d d = h * Vector3d::Unit(j);
      const cp::SmoothGravity sp = g.smooth(x + d), sm = g.smooth(x - d);
      const Vector3d fdA = (sp.acceleration - sm.acceleration) / (2.0 * h);
      EXPECT_LT((fdA - s.jacobian.col(j)).norm(), 1e-9 * scale);
      for (int i = 0; i < 3; ++i) {
        const Vector3d fdJ = (sp.jacobian.row(i) - sm.jacobian.row(i)).transpose() / (2.0 * h);
        EXPECT_LT((fdJ - s.hessian[static_cast<std::size_t>(i)].col(j)).norm(), 1e-6 * scale);
      }
    }
  }
  EXPECT_LT(worstNear, 5e-4 * scale) << "worst " << worstNear << " of " << scale;
  EXPECT_LT(worstFar, 1e-5 * scale) << "worst " << worstFar << " of " << scale;
  std::printf(
      "cached field error: %.3g (within 0.6 m of the surface), %.3g (0.6 to 5 m) of %.3g "
      "m/s^2\n",
      worstNear, worstFar, scale);
  EXPECT_GT(g.cachedNodes(), 0U);
}

// A mesh with vertices on round coordinates puts lattice nodes on its edges and vertices,
// where ∇a is unbounded (a planning sample near such a body used to get NaN gravity and
// stop the optimizer). The exact field there is its limit (a finite, ∇a NaN); the cached
// field, whose nodes there hold secant slopes, stays finite and close to it.
TEST(PolyhedronGravity, EdgesAndVerticesOnTheLattice) {
  const cp::PolyhedronGravity g = make(ct::box(Vector3d(-1, -1, -1), Vector3d(1, 1, 1)));
  const double gRho = kG * kDensity;
  for (const Vector3d& p : {Vector3d(1, 1, 1), Vector3d(1, 1, 0.5), Vector3d(-1, 0.25, 1)}) {
    const cp::GravitySample s = g.evaluate(p);
    ASSERT_TRUE(s.acceleration.allFinite()) << p.transpose();
    EXPECT_TRUE(std::isfinite(s.potential));
    EXPECT_FALSE(s.gradient.allFinite());
    // Continuous: 1e-9 m away, a moves by at most ‖∇a‖ 1e-9 m, and ‖∇a‖ is at most about
    // Gρ Σ ‖E_e‖ ln(2 e/1e-9) over the three edges at a corner (< 100 Gρ) there.
    const Vector3d off = p + 1e-9 * Vector3d(0.3, 0.5, 0.8).normalized();
    EXPECT_LT((s.acceleration - g.acceleration(off)).norm(), 100.0 * gRho * 1e-9) << p.transpose();
  }
  // Points from 2 to 20 cm outside the box next to its edges and corners: every cell
  // there has nodes on an edge.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> along(-1.0, 1.0), out(0.02, 0.2);
  double worst = 0.0, scale = 0.0;
  for (int k = 0; k < 300; ++k) {
    Vector3d x(along(rng), along(rng), along(rng));
    const int free = k % 3;  // the edge runs along this axis
    for (int d = 0; d < 3; ++d) {
      if (d != free || k % 7 == 0) {  // every 7th point near a corner
        x[d] = (x[d] < 0 ? -1.0 : 1.0) * (1.0 + out(rng));
      }
    }
    const cp::SmoothGravity s = g.smooth(x);
    ASSERT_TRUE(s.acceleration.allFinite() && s.jacobian.allFinite()) << x.transpose();
    const Vector3d exact = g.acceleration(x);
    worst = std::max(worst, (s.acceleration - exact).norm());
    scale = std::max(scale, exact.norm());
  }
  std::printf("cached field next to edges: worst error %.3g of %.3g m/s^2\n", worst, scale);
  // Cells that straddle an edge interpolate a field whose gradient is unbounded there:
  // the same box moved off the lattice (no node on an edge) gives 1.7 % here, these 3.8 %.
  EXPECT_LT(worst, 5e-2 * scale);
}

// The cache filled from several threads gives the values one thread gives.
TEST(PolyhedronGravity, CacheIsThreadSafeAndDeterministic) {
  const ct::Polyhedron p = ct::icosphere(2, 5.0);
  const cp::PolyhedronGravity a = make(p), b = make(p);
  std::vector<Vector3d> points;
  std::mt19937_64 rng(1);
  for (int k = 0; k < 400; ++k) {
    points.push_back((5.2 + 0.01 * k) * randomUnit(rng));
  }
  std::vector<Vector3d> serial(points.size());
  for (std::size_t k = 0; k < points.size(); ++k) {
    serial[k] = a.smoothAcceleration(points[k]);
  }
  // Threads t and t + 2 ask for the same points at once; each keeps its own results
  // (one vector per thread: the test itself must not race, ThreadSanitizer runs it).
  constexpr int kThreads = 4;
  std::vector<std::vector<Vector3d>> parallel(kThreads, std::vector<Vector3d>(points.size()));
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (std::size_t k = static_cast<std::size_t>(t % 2); k < points.size(); k += 2) {
        parallel[static_cast<std::size_t>(t)][k] = b.smoothAcceleration(points[k]);
      }
    });
  }
  for (auto& th : threads) {
    th.join();
  }
  for (int t = 0; t < kThreads; ++t) {
    for (std::size_t k = static_cast<std::size_t>(t % 2); k < points.size(); k += 2) {
      EXPECT_EQ(serial[k], parallel[static_cast<std::size_t>(t)][k]) << "thread " << t;
    }
  }
}

TEST(PolyhedronGravity, InwardWindingIsReversed) {
  ct::Polyhedron p = ct::icosphere(1, 1.0);
  const cp::PolyhedronGravity out = make(p);
  for (auto& t : p.triangles) {
    std::swap(t[1], t[2]);
  }
  const cp::PolyhedronGravity in = make(p);
  const Vector3d x(0.3, 2.0, -0.4);
  EXPECT_LT((in.acceleration(x) - out.acceleration(x)).norm(), 1e-15);
  EXPECT_NEAR(in.volume(), out.volume(), 1e-12);
}

TEST(PolyhedronGravity, RejectsWhatWernerScheeresCannotUse) {
  const ct::Polyhedron p = ct::icosphere(1, 1.0);
  auto expectMessage = [](const ct::Polyhedron& q, double density, double gm, const char* field,
                          const char* words) {
    try {
      cp::PolyhedronGravity g(q.vertices, q.triangles, density, gm, 0.25);
      ADD_FAILURE() << "accepted; expected " << words;
    } catch (const cp::InvalidInput& e) {
      EXPECT_EQ(e.field(), field);
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  ct::Polyhedron open = p;
  open.triangles.pop_back();
  expectMessage(open, kDensity, 0.0, "environment.body", "not a closed surface (3 boundary edges)");
  ct::Polyhedron flipped = p;
  std::swap(flipped.triangles[3][1], flipped.triangles[3][2]);
  expectMessage(flipped, kDensity, 0.0, "environment.body", "not a consistently oriented");
  expectMessage(p, -1.0, 0.0, "environment.density", "positive");
  expectMessage(p, 0.0, -2.0, "environment.gm", "positive");
  ct::Polyhedron degenerate = p;
  degenerate.vertices[degenerate.triangles[0][1]] = degenerate.vertices[degenerate.triangles[0][0]];
  expectMessage(degenerate, kDensity, 0.0, "environment.body", "degenerate triangle");
}

// The environment's force and its derivatives along a curve: finite differences of
// force() along x(t) = x₀ + v t + a t²/2 + j t³/6 reproduce forceDerivatives(), spin
// included.
TEST(PolyhedronEnvironment, ForceDerivativesAreThoseOfTheForceAlongACurve) {
  auto field = std::make_shared<const cp::PolyhedronGravity>(
      ct::icosphere(3, 30.0).vertices, ct::icosphere(3, 30.0).triangles, kDensity, 0.0, 0.25);
  const cp::Environment env = cp::Environment::polyhedronGravity(field, Vector3d(1e-4, 2e-4, 4e-4));
  env.validate();
  const double m = 3.0;
  const Vector3d x0(3.0, -2.0, 31.0), v0(0.02, 0.01, -0.03), a0(1e-3, -2e-3, 5e-4),
      j0(1e-4, 3e-4, -2e-4);
  auto state = [&](double t, Vector3d& x, Vector3d& v) {
    x = x0 + v0 * t + 0.5 * a0 * t * t + j0 * t * t * t / 6.0;
    v = v0 + a0 * t + 0.5 * j0 * t * t;
  };
  auto f = [&](double t) {
    Vector3d x, v;
    state(t, x, v);
    return env.force(x, v, m);
  };
  const Vector3d xs[4] = {x0, v0, a0, j0};
  Vector3d out[3];
  env.forceDerivatives(xs, m, out);
  EXPECT_LT((out[0] - f(0.0)).norm(), 1e-18);
  const double h = 1e-2;
  const Vector3d d1 = (f(h) - f(-h)) / (2.0 * h);
  const Vector3d d2 = (f(h) - 2.0 * f(0.0) + f(-h)) / (h * h);
  EXPECT_LT((d1 - out[1]).norm(), 1e-6 * out[1].norm() + 1e-15);
  EXPECT_LT((d2 - out[2]).norm(), 1e-4 * out[2].norm() + 1e-15);
  EXPECT_EQ(std::string(env.modelName()), "polyhedron");
  EXPECT_FALSE(env.affine());
}

TEST(PolyhedronEnvironment, ValidationNamesTheField) {
  auto expectField = [](const cp::Environment& e, const char* field) {
    try {
      e.validate();
      ADD_FAILURE() << "accepted; expected " << field;
    } catch (const cp::InvalidInput& ex) {
      EXPECT_EQ(ex.field(), field) << ex.what();
    }
  };
  cp::Environment e;
  e.model = cp::Environment::Model::Polyhedron;
  expectField(e, "environment.body");
  e.body = "rock";
  expectField(e, "environment.density");
  e.density = -3.0;
  expectField(e, "environment.density");
  e.density = 2000.0;
  e.gm = 1.0;
  expectField(e, "environment.gm");
  e.gm = 0.0;
  e.spin = Vector3d(0.0, std::nan(""), 0.0);
  expectField(e, "environment.spin[1]");
  cp::Environment g = cp::Environment::constantGravity(Vector3d(0, 0, -1e-4));
  g.density = 2000.0;
  expectField(g, "environment.density");
  g.density = 0.0;
  g.spin = Vector3d(0, 0, 1e-4);
  expectField(g, "environment.spin");
}

// The flatness (ACS+Z) and inversion (T10) maps in the polyhedron's field, with the body's
// spin: the computed controls, executed open loop (RK4 at 0.02 s, the same field),
// follow the plan as they do under HCW (test_inversion.cpp's bounds).
TEST(PolyhedronEnvironment, OpenLoopExecutionFollowsThePlan) {
  const ct::Polyhedron p = ct::icosphere(3, 30.0);
  auto field =
      std::make_shared<const cp::PolyhedronGravity>(p.vertices, p.triangles, kDensity, 0.0, 0.25);
  for (const Vector3d& spin : {Vector3d::Zero().eval(), Vector3d(0.0, 1e-4, 4e-4)}) {
    const cp::Environment env = cp::Environment::polyhedronGravity(field, spin);
    for (const cp::ThrusterLayout& layout :
         {cp::ThrusterLayout::acsPlusZ(), cp::ThrusterLayout::t10()}) {
      cp::BoundaryConditions bc;
      bc.start.x = Vector3d(-2.0, 0.5, 33.0);
      bc.goalPosition = Vector3d(0.5, 0.0, 30.4);
      cp::GeneratorOptions opt;
      opt.horizon = 300.0;
      opt.waypoints = 3;
      const cp::TrajectoryGenerator gen(cp::Vehicle{}, env, layout, bc, opt);
      Eigen::Matrix3Xd positions;
      std::vector<Matrix3d> attitudes;
      gen.straightLineWaypoints(positions, attitudes);
      positions.col(1) += Vector3d(0.4, -0.3, 0.5);
      cp::Motion motion;
      cp::SampledTrajectory traj;
      gen.generate(positions, attitudes, motion, traj);
      ASSERT_FALSE(traj.singular) << layout.name();
      const cp::OpenLoopCheck rt = cp::checkOpenLoop(gen, motion, 0.02);
      EXPECT_LT(rt.maxPositionError, 1e-3) << layout.name() << " spin " << spin.transpose();
      EXPECT_LT(rt.maxAttitudeError, 0.1 * std::numbers::pi / 180.0) << layout.name();
      EXPECT_LT((rt.final.x - bc.goalPosition).norm(), 1e-3) << layout.name();
      std::printf("%s, spin %.0e rad/s: open loop %.3g m, %.3g rad, %.3g rad/s\n",
                  layout.name().c_str(), spin.norm(), rt.maxPositionError, rt.maxAttitudeError,
                  rt.maxRateError);
    }
  }
}
