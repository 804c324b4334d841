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

#include "planner/constraints.hpp"
#include "planner/errors.hpp"
#include "planner/inversion.hpp"
#include "planner/planning.hpp"
#include "scene/collision_world.hpp"
#include "scene/mesh.hpp"

using cubeplan::planner::countCollisions;
using cubeplan::planner::InvalidInput;
using cubeplan::planner::SampledTrajectory;
using cubeplan::planner::TrajectoryPoint;
using cubeplan::scene::CollisionWorld;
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

TrajectoryPoint sample(double t, const Vector3d& x, const Vector3d& v, const Matrix3d& R = I3,
                       const Vector3d& w = Vector3d::Zero()) {
  TrajectoryPoint p;
  p.t = t;
  p.state.x = x;
  p.state.v = v;
  p.state.R = R;
  p.state.w = w;
  return p;
}

SampledTrajectory trajectory(std::vector<TrajectoryPoint> points) {
  SampledTrajectory s;
  s.points = std::move(points);
  return s;
}

// Straight constant-velocity motion x(t) = x0 + v t, fixed attitude, n samples on [0, t1].
SampledTrajectory straightLine(const Vector3d& x0, const Vector3d& v, double t1, int n) {
  std::vector<TrajectoryPoint> s;
  for (int i = 0; i < n; ++i) {
    const double t = t1 * i / (n - 1);
    s.push_back(sample(t, x0 + v * t, v));
  }
  return trajectory(std::move(s));
}

// Counts the boolean queries the swept check makes (it forwards everything to `world`).
class CountingQuery final : public cubeplan::planner::CollisionQuery {
 public:
  explicit CountingQuery(const cubeplan::planner::CollisionQuery& world) : world_(world) {}
  bool intersects(const Matrix3d& R, const Vector3d& x, double margin) const override {
    ++queries;
    return world_.intersects(R, x, margin);
  }
  double clearance(const Matrix3d& R, const Vector3d& x) const override {
    return world_.clearance(R, x);
  }
  double boundingRadius() const override { return world_.boundingRadius(); }
  mutable long queries = 0;

 private:
  const cubeplan::planner::CollisionQuery& world_;
};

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

// contactMargin is the threshold of intersects() in the margin: the box grown by a little
// less does not touch, by a little more it does: 10⁻⁹ m either side for boxes (closed
// form, to rounding); spheres and meshes by bisection, which returns a margin that does not
// touch within 10⁻⁷ m of one that does. A pose already in contact gives 0, none within
// cap gives cap.
TEST(CollisionWorld, ContactMarginIsWhereIntersectsStarts) {
  CollisionWorld boxes(kVehicle);
  boxes.addBox("box", Vector3d(0.5, 1.0, 0.3), Vector3d(0, 0, 0), rot(0.3, Vector3d(1, 2, 3)));
  boxes.addBox("wall", Vector3d(0.2, 3.0, 1.5), Vector3d(1.2, 0, 0), Matrix3d::Identity());
  CollisionWorld mixed(kVehicle);
  mixed.addBox("box", Vector3d(0.5, 1.0, 0.3), Vector3d(0, 0, 0), rot(0.3, Vector3d(1, 2, 3)));
  mixed.addSphere("ball", 0.3, Vector3d(1.2, 0, 0));
  mixed.addMesh("rock", loadMesh("fels.3ds", 0.2), Vector3d(0, 1.5, 0),
                rot(1.0, Vector3d(0, 1, 1)));
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  const double cap = 0.3;
  for (const auto* w : {&boxes, &mixed}) {
    const double tol = w == &boxes ? 1e-9 : 2e-7;
    int between = 0, touching = 0, far = 0;
    for (int i = 0; i < 1500; ++i) {
      const Matrix3d R = i % 3 == 0 ? Matrix3d::Identity() : randomRotation(rng);
      const Vector3d x(u(rng), u(rng) + 0.7, u(rng));
      const double m = w->contactMargin(R, x, cap);
      ASSERT_GE(m, 0.0);
      ASSERT_LE(m, cap);
      if (w->intersects(R, x, 0.0)) {
        EXPECT_EQ(m, 0.0) << i;
        ++touching;
      } else if (m == cap) {
        EXPECT_FALSE(w->intersects(R, x, cap)) << i;
        ++far;
      } else {
        EXPECT_TRUE(w->intersects(R, x, m + tol)) << i << " margin " << m;
        EXPECT_FALSE(w->intersects(R, x, std::max(0.0, m - 1e-9))) << i << " margin " << m;
        ++between;
      }
    }
    EXPECT_GT(between, 300);
    EXPECT_GT(touching, 50);
    EXPECT_GT(far, 50);
  }
  EXPECT_THROW(boxes.contactMargin(Matrix3d::Identity(), Vector3d::Zero(), -1.0),
               cubeplan::planner::InvalidInput);
}

// Box obstacles are tested with our own separating-axis test (not FCL's): the same answer
// as the clearance, also where edges are parallel (axis-aligned and quarter-turned poses,
// the common case in scenarios, where the nine edge axes degenerate), and across the
// boundary, to within 1e-9 m of touching.
TEST(CollisionWorld, BoxOverlapAgreesWithClearanceForParallelEdges) {
  CollisionWorld w(kVehicle);
  w.addBox("wall", Vector3d(0.2, 3.0, 1.5), Vector3d(0.5, 0, 0), Matrix3d::Identity());
  w.addBox("turned", Vector3d(0.4, 0.4, 0.4), Vector3d(-1.0, 0, 0),
           rot(std::numbers::pi / 2, Vector3d(0, 0, 1)));
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.6, 1.1);
  const Matrix3d poses[] = {Matrix3d::Identity(), rot(std::numbers::pi / 2, Vector3d(0, 1, 0)),
                            rot(std::numbers::pi, Vector3d(1, 0, 0)),
                            rot(1e-13, Vector3d(0, 0, 1))};
  int hits = 0, checked = 0;
  for (int i = 0; i < 4000; ++i) {
    const Matrix3d& R = poses[i % 4];
    const Vector3d x(u(rng), 0.5 * u(rng), 0.5 * u(rng));
    for (const double m : {0.0, 0.03}) {
      const double c = w.clearance(R, x);
      if (std::abs(c - m) < 1e-9) {
        continue;  // touching to rounding: either answer is right
      }
      ++checked;
      const bool hit = w.intersects(R, x, m);
      hits += hit ? 1 : 0;
      // The grown box holds every point within `margin` of the vehicle and lies within
      // √3·margin of it (as in IntersectsConsistentWithClearance).
      if (c < m) {
        EXPECT_TRUE(hit) << "clearance " << c << " margin " << m;
      }
      if (c > std::sqrt(3.0) * m + 1e-9) {
        EXPECT_FALSE(hit) << "clearance " << c << " margin " << m;
      }
    }
  }
  EXPECT_GT(checked, 7900);
  EXPECT_GT(hits, 500);
  EXPECT_LT(hits, checked - 500);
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

// ---- the planner's swept check (planner::countCollisions) against real geometry ------
// Its guarantee (planner/planning.hpp): with accelerations bounded by a_max and ω̇_max, a
// trajectory it reports free of hits keeps more than `clearance` from every obstacle at
// every time, not only at the samples. These motions have constant velocity and rate, so
// bounds of zero are exact.

TEST(SweptCollision, FastPassThroughThinPlateIsDetected) {
  CollisionWorld w(Vector3d::Constant(0.1));
  w.addBox("plate", Vector3d(0.01, 2.0, 2.0), Vector3d::Zero());
  const auto traj = straightLine(Vector3d(-5, 0, 0), Vector3d(10, 0, 0), 1.0, 2);  // x = ±5
  ASSERT_GT(w.clearance(I3, traj.points[0].state.x), 4.0);
  ASSERT_GT(w.clearance(I3, traj.points[1].state.x), 4.0);
  EXPECT_GT(countCollisions(w, traj, 0.0, 0.0, 0.0), 0);
}

TEST(SweptCollision, PlateBetweenEveryPairOfSamples) {
  // Many samples, each well clear, the plate sitting halfway between two of them.
  CollisionWorld w(Vector3d::Constant(0.1));
  w.addBox("plate", Vector3d(0.01, 2.0, 2.0), Vector3d(0.5, 0, 0));
  const auto traj = straightLine(Vector3d(-5, 0, 0), Vector3d(10, 0, 0), 1.0, 11);
  for (const auto& p : traj.points) {
    ASSERT_GT(w.clearance(I3, p.state.x), 0.4);
  }
  EXPECT_GT(countCollisions(w, traj, 0.0, 0.0, 0.0), 0);
}

TEST(SweptCollision, SpinningVehicleSweepsItsLongArm) {
  // A 1 m boom spinning half a turn about z hits a ball beside it, although the boom is
  // along x (clear) at both samples.
  CollisionWorld w(Vector3d(1.0, 0.05, 0.05));
  w.addSphere("ball", 0.05, Vector3d(0, 0.3, 0));
  const double omega = std::numbers::pi;  // rad/s
  auto pose = [&](double t) {
    return sample(t, Vector3d::Zero(), Vector3d::Zero(), rot(omega * t, Vector3d::UnitZ()),
                  Vector3d(0, 0, omega));
  };
  const auto traj = trajectory({pose(0.0), pose(1.0)});
  ASSERT_GT(w.clearance(traj.points[0].state.R, traj.points[0].state.x), 0.2);
  ASSERT_GT(w.clearance(traj.points[1].state.R, traj.points[1].state.x), 0.2);
  EXPECT_GT(countCollisions(w, traj, 0.0, 0.0, 0.0), 0);
}

TEST(SweptCollision, ClearPathNeedsAboutOneQueryPerSample) {
  CollisionWorld w(Vector3d::Constant(0.1));
  w.addBox("plate", Vector3d(0.01, 1.0, 1.0), Vector3d::Zero());
  w.addMesh("rock", loadMesh("fels.3ds", 0.3), Vector3d(0, -3, 0));
  // Passes the plate at 0.45 m; 1001 samples over 10 m at 10 m/s.
  const CountingQuery q(w);
  EXPECT_EQ(countCollisions(q, straightLine(Vector3d(-5, 1.0, 0), Vector3d(10, 0, 0), 1.0, 1001),
                            0.1, 0.0, 0.0),
            0);
  // Coarse to fine: blocks of samples are tested as one grown pose first.
  EXPECT_LE(q.queries, 1001);
}

TEST(SweptCollision, ContactAtASampleAndStartInside) {
  CollisionWorld w(Vector3d::Constant(0.1));
  w.addSphere("ball", 0.5, Vector3d::Zero());
  // Ends inside the ball: the last samples (from x = −0.55 on) are hits.
  const int hits = countCollisions(w, straightLine(Vector3d(-3, 0, 0), Vector3d(1, 0, 0), 3.0, 31),
                                   0.0, 0.0, 0.0);
  EXPECT_GE(hits, 6);
  EXPECT_LE(hits, 8);
  EXPECT_EQ(countCollisions(w, trajectory({sample(0.0, Vector3d::Zero(), Vector3d::Zero())}), 0.0,
                            0.0, 0.0),
            1);
  EXPECT_EQ(countCollisions(w, SampledTrajectory{}, 0.0, 0.0, 0.0), 0);
}

TEST(SweptCollision, SoundOnRandomTrajectories) {
  // Whatever the sampling, a trajectory reported free of hits has clearance > margin at
  // every time (checked densely on the true trajectory), and a dense contact is never
  // missed.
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
    auto truth = [&](double t) {  // t ∈ [0, 1]; body rate spin·axis (constant in body axes)
      return sample(t, a + (b - a) * t, b - a, R0 * rot(spin * t, axis), spin * axis.normalized());
    };
    const int n = 3 + trial % 7;
    std::vector<TrajectoryPoint> points;
    for (int i = 0; i < n; ++i) {
      points.push_back(truth(static_cast<double>(i) / (n - 1)));
    }
    const double margin = 0.02;
    const int hits = countCollisions(w, trajectory(std::move(points)), margin, 0.0, 0.0);
    double denseMin = std::numeric_limits<double>::infinity();
    for (int k = 0; k <= 2000; ++k) {
      const TrajectoryPoint s = truth(k / 2000.0);
      denseMin = std::min(denseMin, w.clearance(s.state.R, s.state.x));
    }
    if (hits == 0) {
      EXPECT_GT(denseMin, margin) << trial;
      ++clearCount;
    } else {
      ++contactCount;
    }
    if (denseMin <= margin) {
      EXPECT_GT(hits, 0) << trial;
    }
  }
  EXPECT_GT(clearCount, 5);
  EXPECT_GT(contactCount, 5);
}

TEST(SweptCollision, AccelerationBoundsGrowTheSweep) {
  // At rest at x = −0.15 at t = 0 and t = 1 s, 0.095 m from a thin plate. With |ẍ| ≤ a the
  // vehicle can get at most a (1/2 s)²/2 from where it is at the nearer sample: 0.125 m
  // for 1 m/s² (it may have touched the plate), 0.0625 m for 0.5 m/s² (it cannot).
  CollisionWorld w(Vector3d::Constant(0.1));
  w.addBox("plate", Vector3d(0.01, 2.0, 2.0), Vector3d::Zero());
  const auto atRest = trajectory({sample(0.0, Vector3d(-0.15, 0, 0), Vector3d::Zero()),
                                  sample(1.0, Vector3d(-0.15, 0, 0), Vector3d::Zero())});
  EXPECT_EQ(countCollisions(w, atRest, 0.0, 0.0, 0.0), 0);
  EXPECT_EQ(countCollisions(w, atRest, 0.0, 0.5, 0.0), 0);
  EXPECT_GT(countCollisions(w, atRest, 0.0, 1.0, 0.0), 0);
}
