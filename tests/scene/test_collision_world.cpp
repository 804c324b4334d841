#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "planner/errors.hpp"
#include "scene/collision_world.hpp"
#include "scene/mesh.hpp"

using cubeplan::planner::InvalidInput;
using cubeplan::scene::checkSweep;
using cubeplan::scene::CollisionWorld;
using cubeplan::scene::PoseSample;
using cubeplan::scene::SweepOptions;
using cubeplan::scene::SweepResult;
using cubeplan::scene::TriangleMesh;
using Eigen::AngleAxisd;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

const std::string kData = CUBEPLAN_TEST_DATA;
const Matrix3d I3 = Matrix3d::Identity();
const Vector3d kVehicle(0.1, 0.2, 0.3);  // a 2U-ish cubesat, m

Matrix3d rot(double angle, const Vector3d& axis) {
  return AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

Matrix3d randomRotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n;
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

// Distance from world point p to the vehicle box (size, pose R, x); 0 inside.
double pointToVehicle(const Vector3d& p, const Vector3d& size, const Matrix3d& R,
                      const Vector3d& x) {
  const Vector3d q = R.transpose() * (p - x);
  const Vector3d h = 0.5 * size;
  return (q - q.cwiseMax(-h).cwiseMin(h)).norm();
}

TriangleMesh loadMesh(const std::string& name, double scale) {
  return cubeplan::scene::importMesh(kData + "/" + name, scale).mesh;
}

// Points on the surface: a barycentric grid with `n` steps per edge on every triangle.
// Every surface point lies within (longest edge)/n of one of them.
std::vector<Vector3d> surfaceSamples(const TriangleMesh& m, int n, double& spacing) {
  std::vector<Vector3d> pts;
  double longest = 0.0;
  for (const auto& t : m.triangles) {
    const Vector3d& a = m.vertices[static_cast<std::size_t>(t[0])];
    const Vector3d& b = m.vertices[static_cast<std::size_t>(t[1])];
    const Vector3d& c = m.vertices[static_cast<std::size_t>(t[2])];
    longest = std::max({longest, (b - a).norm(), (c - b).norm(), (a - c).norm()});
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; i + j <= n; ++j) {
        const double u = static_cast<double>(i) / n;
        const double v = static_cast<double>(j) / n;
        pts.push_back(a + u * (b - a) + v * (c - a));
      }
    }
  }
  spacing = longest / n;
  return pts;
}

PoseSample sample(double t, const Vector3d& x, const Vector3d& v, const Matrix3d& R = I3,
                  const Vector3d& w = Vector3d::Zero()) {
  return PoseSample{t, R, x, v, w};
}

// Straight constant-velocity motion x(t) = x0 + v t, fixed attitude.
std::vector<PoseSample> straightLine(const Vector3d& x0, const Vector3d& v, double t1, int n) {
  std::vector<PoseSample> s;
  for (int i = 0; i < n; ++i) {
    const double t = t1 * i / (n - 1);
    s.push_back(sample(t, x0 + v * t, v));
  }
  return s;
}

}  // namespace

// ---- clearance: analytic values -------------------------------------------------------

TEST(CollisionWorld, EmptyWorld) {
  const CollisionWorld w(kVehicle);
  EXPECT_EQ(w.clearance(I3, Vector3d::Zero()), std::numeric_limits<double>::infinity());
  EXPECT_FALSE(w.intersects(I3, Vector3d::Zero(), 10.0));
  EXPECT_TRUE(w.nearestObstacle(I3, Vector3d::Zero()).name.empty());
  EXPECT_DOUBLE_EQ(w.boundingRadius(), 0.5 * kVehicle.norm());
}

TEST(CollisionWorld, BoxBoxAxisAlignedAnalytic) {
  CollisionWorld w(kVehicle);
  w.addBox("wall", Vector3d(1.0, 2.0, 3.0), Vector3d(0, 0, 0));
  const Vector3d h = 0.5 * kVehicle;
  const Vector3d H(0.5, 1.0, 1.5);
  for (int axis = 0; axis < 3; ++axis) {
    for (double d : {2.0, 0.5, 0.1, 1e-3, 0.0, -1e-3, -0.02}) {
      Vector3d x = Vector3d::Zero();
      x[axis] = H[axis] + h[axis] + d;
      EXPECT_NEAR(w.clearance(I3, x), d, 1e-6) << "axis " << axis << " d " << d;
      x[axis] = -x[axis];
      EXPECT_NEAR(w.clearance(I3, x), d, 1e-6) << "axis " << axis << " d " << -d;
    }
  }
  // Diagonal separation: corner to corner.
  const Vector3d x = H + h + Vector3d(0.3, 0.4, 1.2);
  EXPECT_NEAR(w.clearance(I3, x), 1.3, 1e-6);
}

TEST(CollisionWorld, BoxSphereAnalyticRandomPoses) {
  CollisionWorld w(kVehicle);
  const Vector3d c(1.0, -2.0, 0.5);
  const double r = 0.4;
  w.addSphere("ball", r, c);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int overlaps = 0;
  for (int i = 0; i < 500; ++i) {
    const Matrix3d R = randomRotation(rng);
    const Vector3d x = c + Vector3d(u(rng), u(rng), u(rng)) * 0.8;
    const double dc = pointToVehicle(c, kVehicle, R, x);
    if (dc < 1e-3) {
      continue;  // sphere centre inside the vehicle: depth is not r − dc
    }
    const double expected = dc - r;  // exact both apart and overlapping (centre outside)
    overlaps += expected < 0.0 ? 1 : 0;
    EXPECT_NEAR(w.clearance(R, x), expected, 1e-6) << i;
  }
  EXPECT_GT(overlaps, 50);
}

TEST(CollisionWorld, RotatedVehicle) {
  CollisionWorld w(kVehicle);
  w.addBox("wall", Vector3d(1.0, 1.0, 1.0), Vector3d(0, 0, 0));
  const double gap = 0.25;
  // 90° about z: the vehicle's y extent (0.2) now faces the wall along x.
  EXPECT_NEAR(
      w.clearance(rot(std::numbers::pi / 2, Vector3d::UnitZ()), Vector3d(0.5 + 0.1 + gap, 0, 0)),
      gap, 1e-6);
  // 45° about z: the edge at half-diagonal sqrt(0.05² + 0.1²)·cos(45° − atan(2)) ... use
  // the support of the rotated box along x: |R₀₀|·hx + |R₀₁|·hy.
  const Matrix3d R45 = rot(std::numbers::pi / 4, Vector3d::UnitZ());
  const double support = std::abs(R45(0, 0)) * 0.05 + std::abs(R45(0, 1)) * 0.1;
  EXPECT_NEAR(w.clearance(R45, Vector3d(0.5 + support + gap, 0, 0)), gap, 1e-6);
  EXPECT_NEAR(w.clearance(R45, Vector3d(0.5 + support - 0.01, 0, 0)), -0.01, 1e-6);
  // Arbitrary rotations: the vehicle's corners against a face of a large wall.
  std::mt19937_64 rng(5);
  for (int i = 0; i < 50; ++i) {
    const Matrix3d R = randomRotation(rng);
    const double s = (R.row(0).cwiseAbs() * (0.5 * kVehicle))(0);
    EXPECT_NEAR(w.clearance(R, Vector3d(0.5 + s + 0.01, 0.05, -0.05)), 0.01, 1e-6);
  }
}

TEST(CollisionWorld, PenetrationIsNegativeAndDeepens) {
  CollisionWorld w(kVehicle);
  w.addBox("block", Vector3d(2, 2, 2), Vector3d::Zero());
  double previous = 0.0;
  for (double x = 1.04; x > 0.5; x -= 0.05) {  // vehicle face at x − 0.05
    const double c = w.clearance(I3, Vector3d(x, 0, 0));
    EXPECT_LT(c, previous);
    EXPECT_NEAR(c, x - 1.05, 1e-6);  // exact penetration depth along x
    previous = c;
  }
  EXPECT_TRUE(w.intersects(I3, Vector3d(0.9, 0, 0), 0.0));
}

TEST(CollisionWorld, NearestObstacleNamesTheClosest) {
  CollisionWorld w(kVehicle);
  w.addBox("far box", Vector3d::Ones(), Vector3d(10, 0, 0));
  w.addSphere("near ball", 0.5, Vector3d(0, 3, 0));
  w.addMesh("rock", cubeplan::scene::makeBoxMesh(Vector3d::Ones()), Vector3d(0, 0, -5));
  const auto n = w.nearestObstacle(I3, Vector3d::Zero());
  EXPECT_EQ(n.name, "near ball");
  EXPECT_NEAR(n.clearance, 3.0 - 0.5 - 0.1, 1e-6);
  EXPECT_DOUBLE_EQ(n.clearance, w.clearance(I3, Vector3d::Zero()));
  EXPECT_EQ(w.nearestObstacle(I3, Vector3d(0, 0, -4)).name, "rock");
  EXPECT_EQ(w.obstacleCount(), 3U);
  EXPECT_EQ(w.obstacleNames(), (std::vector<std::string>{"far box", "near ball", "rock"}));
}

TEST(CollisionWorld, InputValidation) {
  EXPECT_THROW(CollisionWorld(Vector3d(0.1, 0.0, 0.1)), InvalidInput);
  CollisionWorld w(kVehicle);
  w.addSphere("a", 1.0, Vector3d::Zero());
  EXPECT_THROW(w.addSphere("a", 1.0, Vector3d(5, 0, 0)), InvalidInput);  // duplicate name
  EXPECT_THROW(w.addSphere("", 1.0, Vector3d(5, 0, 0)), InvalidInput);
  EXPECT_THROW(w.addSphere("b", -1.0, Vector3d(5, 0, 0)), InvalidInput);
  EXPECT_THROW(w.addBox("c", Vector3d::Ones(), Vector3d::Zero(), 2.0 * I3), InvalidInput);
  EXPECT_THROW(w.addBox("c", Vector3d::Ones(), Vector3d(NAN, 0, 0)), InvalidInput);
  EXPECT_THROW(w.addMesh("m", TriangleMesh{}, Vector3d::Zero()), InvalidInput);
  EXPECT_THROW((void)w.clearance(I3, Vector3d(INFINITY, 0, 0)), InvalidInput);
  EXPECT_THROW((void)w.intersects(I3, Vector3d(3, 0, 0), -0.1), InvalidInput);
  EXPECT_THROW((void)w.intersects(-I3, Vector3d(3, 0, 0), 0.1), InvalidInput);  // det −1
}

// ---- intersects -----------------------------------------------------------------------

TEST(CollisionWorld, IntersectsConsistentWithClearance) {
  // The grown box contains every point within `margin` of the vehicle and lies within
  // √3·margin of it, so: clearance < margin ⇒ intersects; clearance > √3·margin ⇒ not.
  CollisionWorld w(kVehicle);
  w.addBox("box", Vector3d(0.5, 1.0, 0.3), Vector3d(0, 0, 0), rot(0.3, Vector3d(1, 2, 3)));
  w.addSphere("ball", 0.3, Vector3d(1.2, 0, 0));
  w.addMesh("rock", loadMesh("fels.3ds", 0.2), Vector3d(0, 1.5, 0), rot(1.0, Vector3d(0, 1, 1)));
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  int hits = 0;
  for (int i = 0; i < 2000; ++i) {
    const Matrix3d R = randomRotation(rng);
    const Vector3d x(u(rng), u(rng) + 0.7, u(rng));
    const double m = 0.05;
    const double c = w.clearance(R, x);
    const bool hit = w.intersects(R, x, m);
    hits += hit ? 1 : 0;
    if (c < m) {
      EXPECT_TRUE(hit) << "clearance " << c;
    }
    if (c > std::sqrt(3.0) * m + 1e-9) {
      EXPECT_FALSE(hit) << "clearance " << c;
    }
    EXPECT_EQ(w.intersects(R, x, 0.0), c <= 0.0) << "clearance " << c;
  }
  EXPECT_GT(hits, 100);
  EXPECT_LT(hits, 1900);
}

// ---- meshes ---------------------------------------------------------------------------

TEST(CollisionWorld, MeshClearanceMatchesDenseSurfaceSampling) {
  // The rock, scaled to about 1 m, rotated and placed away from the origin.
  const TriangleMesh rock = loadMesh("fels.3ds", 0.3);
  const Matrix3d Ro = rot(0.7, Vector3d(1, -1, 2));
  const Vector3d po(2.0, -1.0, 0.5);
  CollisionWorld w(kVehicle);
  w.addMesh("rock", rock, po, Ro);
  TriangleMesh world = rock;
  for (auto& v : world.vertices) {
    v = Ro * v + po;
  }
  double spacing = 0.0;
  const std::vector<Vector3d> pts = surfaceSamples(world, 8, spacing);
  ASSERT_LT(spacing, 0.05);
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  int tested = 0;
  for (int i = 0; i < 60; ++i) {
    const Matrix3d R = randomRotation(rng);
    const Vector3d x = po + Vector3d(u(rng), u(rng), u(rng));
    const double c = w.clearance(R, x);
    if (c <= 0.0) {
      continue;
    }
    double sampled = std::numeric_limits<double>::infinity();
    for (const Vector3d& p : pts) {
      sampled = std::min(sampled, pointToVehicle(p, kVehicle, R, x));
    }
    // True distance ≤ distance to any sampled surface point ≤ true distance + spacing.
    EXPECT_LE(c, sampled + 1e-9);
    EXPECT_GE(c, sampled - spacing);
    ++tested;
  }
  EXPECT_GT(tested, 30);
}

TEST(CollisionWorld, ClosedMeshIsSolidOpenMeshIsSurface) {
  CollisionWorld w(kVehicle);
  const TriangleMesh bunny = loadMesh("bunny.obj", 0.1);  // ~1 m across
  w.addMesh("bunny", bunny, Vector3d::Zero());
  // The centroid of the bunny body (inside), found as the mean of its vertices.
  Vector3d mean = Vector3d::Zero();
  for (const auto& v : bunny.vertices) {
    mean += v;
  }
  mean /= static_cast<double>(bunny.vertices.size());
  EXPECT_TRUE(w.intersects(I3, mean, 0.0));
  EXPECT_LT(w.clearance(I3, mean), -0.05);  // at least the vehicle half-width deep

  // An open sphere: a vehicle in its cavity is outside the surface.
  CollisionWorld o(Vector3d::Constant(0.2));
  o.addMesh("shell", loadMesh("sphereWithHole.stl", 1.0), Vector3d::Zero());
  EXPECT_FALSE(o.intersects(I3, Vector3d(1.5, 1.5, 1.5), 0.0));
  EXPECT_GT(o.clearance(I3, Vector3d(1.5, 1.5, 1.5)), 1.0);
}

TEST(CollisionWorld, BoxMeshAgreesWithBoxPrimitive) {
  // A box as a primitive (exact) and as a closed triangle mesh. Outside: the same exact
  // distance. Vehicle centre inside: −(d + h) is never shallower than the exact depth
  // (convex obstacle), and equal when the nearest face is also the best exit. Crossing a
  // face with the centre outside: a depth estimate in [−boundingRadius, 0], exact for a
  // box through the middle of a face (checked separately below).
  const Vector3d size(2.0, 3.0, 4.0);
  const Vector3d po(1, 1, 1);
  const Matrix3d Ro = rot(0.4, Vector3d(0, 0, 1));
  CollisionWorld prim(kVehicle);
  CollisionWorld mesh(kVehicle);
  prim.addBox("b", size, po, Ro);
  mesh.addMesh("b", cubeplan::scene::makeBoxMesh(size), po, Ro);
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  int inside = 0;
  int outside = 0;
  int crossing = 0;
  for (int i = 0; i < 600; ++i) {
    const Matrix3d R = i % 2 == 0 ? Ro : randomRotation(rng);
    const Vector3d x = po + Vector3d(u(rng), u(rng), u(rng));
    const double cp = prim.clearance(R, x);
    const double cm = mesh.clearance(R, x);
    const Vector3d q = (Ro.transpose() * (x - po)).cwiseAbs();
    const bool centreInside = (q.array() < 0.5 * size.array()).all();
    if (cp > 0.0) {  // two independent exact methods (FCL box–triangle vs closed form)
      EXPECT_NEAR(cm, cp, 1e-6) << i;
      ++outside;
    } else if (centreInside) {
      EXPECT_LE(cm, cp + 1e-9) << i;
      // Aligned vehicle whose nearest face is far from the others: exact.
      const Vector3d gap = 0.5 * size - q;
      if (i % 2 == 0 && (gap.array() > gap.minCoeff() + 0.3).count() == 2) {
        EXPECT_NEAR(cm, cp, 1e-9) << i;
      }
      ++inside;
    } else {
      EXPECT_LE(cm, 0.0) << i;
      EXPECT_GE(cm, -mesh.boundingRadius()) << i;
      ++crossing;
    }
    EXPECT_EQ(mesh.intersects(R, x, 0.0), prim.intersects(R, x, 0.0)) << i;
  }
  EXPECT_GT(inside, 50);
  EXPECT_GT(outside, 100);
  EXPECT_GT(crossing, 5);
}

TEST(CollisionWorld, MeshDepthExactThroughMiddleOfAFace) {
  CollisionWorld prim(kVehicle);
  CollisionWorld mesh(kVehicle);
  prim.addBox("b", Vector3d(2, 3, 4), Vector3d::Zero());
  mesh.addMesh("b", cubeplan::scene::makeBoxMesh(Vector3d(2, 3, 4)), Vector3d::Zero());
  std::mt19937_64 rng(8);
  for (int i = 0; i < 50; ++i) {
    const Matrix3d R = randomRotation(rng);
    const double s = (R.row(0).cwiseAbs() * (0.5 * kVehicle))(0);  // support along x
    for (double pen : {0.01, 0.5 * s, s + 0.03, s + 0.3}) {        // centre outside, then inside
      const Vector3d x(1.0 + s - pen, 0.2, -0.3);
      EXPECT_NEAR(mesh.clearance(R, x), -pen, 1e-9) << i << " " << pen;
      EXPECT_NEAR(prim.clearance(R, x), -pen, 1e-9) << i << " " << pen;
    }
  }
}

// ---- thread safety ------------------------------------------------------------------

TEST(CollisionWorld, ConcurrentQueriesMatchSerial) {
  CollisionWorld w(kVehicle);
  w.addBox("box", Vector3d(0.5, 1.0, 0.3), Vector3d(0, 0, 0), rot(0.3, Vector3d(1, 2, 3)));
  w.addSphere("ball", 0.3, Vector3d(1.2, 0, 0));
  w.addMesh("bunny", loadMesh("bunny.obj", 0.1), Vector3d(0, 1.0, 0), rot(1.0, Vector3d(0, 1, 1)));
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  struct Query {
    Matrix3d R;
    Vector3d x;
    double margin;
  };
  std::vector<Query> queries;
  for (int i = 0; i < 400; ++i) {
    queries.push_back(
        {randomRotation(rng), Vector3d(u(rng), u(rng) + 0.5, u(rng)), 0.02 * (i % 5)});
  }
  std::vector<double> clearance(queries.size());
  std::vector<char> hit(queries.size());
  for (std::size_t i = 0; i < queries.size(); ++i) {
    clearance[i] = w.clearance(queries[i].R, queries[i].x);
    hit[i] = w.intersects(queries[i].R, queries[i].x, queries[i].margin) ? 1 : 0;
  }
  std::atomic<int> mismatches{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int rep = 0; rep < 3; ++rep) {
        for (std::size_t k = 0; k < queries.size(); ++k) {
          const std::size_t i = (k * 7 + static_cast<std::size_t>(t) * 101) % queries.size();
          if (w.clearance(queries[i].R, queries[i].x) != clearance[i]) {
            ++mismatches;
          }
          if ((w.intersects(queries[i].R, queries[i].x, queries[i].margin) ? 1 : 0) != hit[i]) {
            ++mismatches;
          }
        }
      }
    });
  }
  for (auto& th : threads) {
    th.join();
  }
  EXPECT_EQ(mismatches.load(), 0);
}

// ---- checkSweep -----------------------------------------------------------------------

TEST(CheckSweep, FastPassThroughThinPlateIsDetected) {
  CollisionWorld w(Vector3d::Constant(0.1));
  w.addBox("plate", Vector3d(0.01, 2.0, 2.0), Vector3d::Zero());
  const Vector3d v(10.0, 0.0, 0.0);
  const auto samples = straightLine(Vector3d(-5, 0, 0), v, 1.0, 2);  // x = −5 and +5
  ASSERT_GT(w.clearance(I3, samples[0].x), 4.0);
  ASSERT_GT(w.clearance(I3, samples[1].x), 4.0);
  const double trueContact = (5.0 - 0.005 - 0.05) / 10.0;  // 0.4945 s

  const SweepResult r = checkSweep(w, samples, 0.0);
  EXPECT_FALSE(r.clear);
  EXPECT_FALSE(r.contactConfirmed);  // only the two samples are known
  EXPECT_LE(r.firstContactTime, trueContact);

  SweepOptions opt;
  opt.trajectory = [&](double t) { return sample(t, Vector3d(-5, 0, 0) + v * t, v); };
  const SweepResult rr = checkSweep(w, samples, 0.0, opt);
  EXPECT_FALSE(rr.clear);
  EXPECT_TRUE(rr.contactConfirmed);
  EXPECT_LE(rr.firstContactTime, trueContact);
  EXPECT_GT(rr.firstContactTime, trueContact - 1e-3);

  // With a margin the contact comes earlier, by margin / speed.
  const SweepResult rm = checkSweep(w, samples, 0.2, opt);
  EXPECT_FALSE(rm.clear);
  EXPECT_LE(rm.firstContactTime, trueContact - 0.02);
  EXPECT_GT(rm.firstContactTime, trueContact - 0.02 - 1e-3);
}

TEST(CheckSweep, PlateBetweenEveryPairOfSamples) {
  // Many samples, each well clear, the plate sitting halfway between two of them.
  CollisionWorld w(Vector3d::Constant(0.1));
  w.addBox("plate", Vector3d(0.01, 2.0, 2.0), Vector3d(0.5, 0, 0));
  const auto samples = straightLine(Vector3d(-5, 0, 0), Vector3d(10, 0, 0), 1.0, 11);
  for (const auto& s : samples) {
    ASSERT_GT(w.clearance(I3, s.x), 0.4);
  }
  const SweepResult r = checkSweep(w, samples, 0.0);
  EXPECT_FALSE(r.clear);
  EXPECT_LT(r.firstContactTime, 0.5 + (0.5 - 0.055) / 10.0);
  EXPECT_GT(r.firstContactTime, 0.5);
}

TEST(CheckSweep, SpinningVehicleSweepsItsLongArm) {
  // A 1 m boom spinning half a turn about z hits a ball beside it, although the boom is
  // along x (clear) at both samples.
  CollisionWorld w(Vector3d(1.0, 0.05, 0.05));
  w.addSphere("ball", 0.05, Vector3d(0, 0.3, 0));
  const double omega = std::numbers::pi;  // rad/s
  auto pose = [&](double t) {
    return sample(t, Vector3d::Zero(), Vector3d::Zero(), rot(omega * t, Vector3d::UnitZ()),
                  Vector3d(0, 0, omega));
  };
  const std::vector<PoseSample> samples = {pose(0.0), pose(1.0)};
  ASSERT_GT(w.clearance(samples[0].R, samples[0].x), 0.2);
  ASSERT_GT(w.clearance(samples[1].R, samples[1].x), 0.2);
  SweepOptions opt;
  opt.trajectory = pose;
  const SweepResult r = checkSweep(w, samples, 0.0, opt);
  EXPECT_FALSE(r.clear);
  EXPECT_TRUE(r.contactConfirmed);
  EXPECT_GT(r.firstContactTime, 0.2);
  EXPECT_LT(r.firstContactTime, 0.5);
}

TEST(CheckSweep, ClearPathUsesOneQueryPerSample) {
  CollisionWorld w(Vector3d::Constant(0.1));
  w.addBox("plate", Vector3d(0.01, 1.0, 1.0), Vector3d::Zero());
  w.addMesh("rock", loadMesh("fels.3ds", 0.3), Vector3d(0, -3, 0));
  // Passes the plate at 0.45 m; 1001 samples over 10 m at 10 m/s.
  const auto samples = straightLine(Vector3d(-5, 1.0, 0), Vector3d(10, 0, 0), 1.0, 1001);
  const SweepResult r = checkSweep(w, samples, 0.1);
  EXPECT_TRUE(r.clear);
  EXPECT_TRUE(std::isnan(r.firstContactTime));
  EXPECT_EQ(r.queries, 1001);

  // Sparse samples near the plate need a few exact clearances, still no contact.
  const auto sparse = straightLine(Vector3d(-5, 1.0, 0), Vector3d(10, 0, 0), 1.0, 101);
  const SweepResult rs = checkSweep(w, sparse, 0.1);
  EXPECT_TRUE(rs.clear);
  EXPECT_GE(rs.queries, 101);
  EXPECT_LE(rs.queries, 101 + 20);
}

TEST(CheckSweep, ContactAtASampleIsConfirmedAtItsTime) {
  CollisionWorld w(Vector3d::Constant(0.1));
  w.addSphere("ball", 0.5, Vector3d::Zero());
  auto samples = straightLine(Vector3d(-3, 0, 0), Vector3d(1, 0, 0), 3.0, 31);  // ends in the ball
  SweepOptions opt;
  opt.trajectory = [](double t) { return sample(t, Vector3d(-3 + t, 0, 0), Vector3d(1, 0, 0)); };
  const SweepResult r = checkSweep(w, samples, 0.0, opt);
  EXPECT_FALSE(r.clear);
  EXPECT_TRUE(r.contactConfirmed);
  EXPECT_NEAR(r.firstContactTime, 3.0 - 0.5 - 0.05, 1e-3);
  // Starting inside: contact at t0.
  const std::vector<PoseSample> inside = {sample(0.0, Vector3d::Zero(), Vector3d::Zero())};
  const SweepResult ri = checkSweep(w, inside, 0.0);
  EXPECT_FALSE(ri.clear);
  EXPECT_TRUE(ri.contactConfirmed);
  EXPECT_EQ(ri.firstContactTime, 0.0);
  EXPECT_TRUE(checkSweep(w, {}, 0.0).clear);
}

TEST(CheckSweep, SoundOnRandomTrajectories) {
  // Whatever the sampling, a sweep reported clear has clearance > margin at every time
  // (checked densely on the true trajectory), and a dense contact is never missed.
  CollisionWorld w(kVehicle);
  w.addBox("box", Vector3d(0.4, 0.4, 0.05), Vector3d(0, 0, 0), rot(0.5, Vector3d(1, 0, 1)));
  w.addSphere("ball", 0.2, Vector3d(0.8, 0.3, 0));
  w.addMesh("rock", loadMesh("fels.3ds", 0.15), Vector3d(-0.7, 0.2, 0.1));
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  int clearCount = 0;
  int contactCount = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const Vector3d a(u(rng), u(rng), u(rng));
    const Vector3d b(u(rng), u(rng), u(rng));
    const Vector3d axis(u(rng), u(rng), u(rng));
    const double spin = u(rng);
    const Matrix3d R0 = randomRotation(rng);
    auto truth = [&](double t) {  // t ∈ [0, 1]
      return sample(t, a + (b - a) * t, b - a, R0 * rot(spin * t, axis), spin * axis.normalized());
    };
    const int n = 3 + trial % 7;
    std::vector<PoseSample> samples;
    for (int i = 0; i < n; ++i) {
      samples.push_back(truth(static_cast<double>(i) / (n - 1)));
    }
    const double margin = 0.02;
    SweepOptions opt;
    opt.speedSafetyFactor = 1.0;  // speeds are constant along these trajectories
    opt.trajectory = truth;
    const SweepResult r = checkSweep(w, samples, margin, opt);
    double denseMin = std::numeric_limits<double>::infinity();
    double denseFirst = std::numeric_limits<double>::quiet_NaN();
    for (int k = 0; k <= 2000; ++k) {
      const PoseSample s = truth(k / 2000.0);
      const double c = w.clearance(s.R, s.x);
      if (c <= margin && std::isnan(denseFirst)) {
        denseFirst = s.t;
      }
      denseMin = std::min(denseMin, c);
    }
    if (r.clear) {
      EXPECT_GT(denseMin, margin) << trial;
      ++clearCount;
    } else {
      ++contactCount;
      if (!std::isnan(denseFirst)) {
        EXPECT_LE(r.firstContactTime, denseFirst + 1e-12) << trial;
      }
    }
    if (!std::isnan(denseFirst)) {
      EXPECT_FALSE(r.clear) << trial;
    }
  }
  EXPECT_GT(clearCount, 5);
  EXPECT_GT(contactCount, 5);
}

TEST(CheckSweep, GrazingPathStaysBounded) {
  // Sliding along a wall at clearance just above the margin cannot be certified with
  // finite sampling; the evaluation budget keeps the cost bounded.
  CollisionWorld w(Vector3d::Constant(0.1));
  w.addBox("wall", Vector3d(10.0, 0.1, 1.0), Vector3d(0, -0.1, 0));
  const double y = 0.1 + 1e-9;  // wall top at y = −0.05: clearance 0.1 + 1e-9
  auto truth = [&](double t) { return sample(t, Vector3d(-4 + t, y, 0), Vector3d(1, 0, 0)); };
  std::vector<PoseSample> samples;
  for (int i = 0; i <= 8; ++i) {
    samples.push_back(truth(i));
  }
  SweepOptions opt;
  opt.trajectory = truth;
  opt.maxTrajectoryEvaluations = 500;
  const SweepResult r = checkSweep(w, samples, 0.1, opt);
  EXPECT_FALSE(r.clear);
  EXPECT_FALSE(r.contactConfirmed);
  EXPECT_LE(r.queries, 9 + 2 * 500 + 2);
  // With a margin that leaves room, the same path is clear.
  EXPECT_TRUE(checkSweep(w, samples, 0.05, opt).clear);
}

TEST(CheckSweep, SpeedBoundOptionAndValidation) {
  CollisionWorld w(Vector3d::Constant(0.1));
  w.addBox("plate", Vector3d(0.01, 2.0, 2.0), Vector3d::Zero());
  const auto samples = straightLine(Vector3d(-5, 0, 0), Vector3d(1, 0, 0), 4.0, 5);
  SweepOptions opt;
  opt.maxPointSpeed = 0.5;  // below the samples' 1 m/s
  EXPECT_THROW((void)checkSweep(w, samples, 0.0, opt), InvalidInput);
  opt.maxPointSpeed = 2.0;
  EXPECT_TRUE(checkSweep(w, samples, 0.0, opt).clear);  // ends at x = −1
  auto bad = samples;
  bad[2].t = bad[1].t;
  EXPECT_THROW((void)checkSweep(w, bad, 0.0), InvalidInput);
  EXPECT_THROW((void)checkSweep(w, samples, -0.1), InvalidInput);
  SweepOptions slow;
  slow.speedSafetyFactor = 0.9;
  EXPECT_THROW((void)checkSweep(w, samples, 0.0, slow), InvalidInput);
}
