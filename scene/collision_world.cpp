#include "scene/collision_world.hpp"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBB.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <string_view>

#include "planner/errors.hpp"
#include "planner/so3.hpp"

namespace cubeplan::scene {

namespace {

using Eigen::AlignedBox3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::Vector3i;
using planner::InvalidInput;

constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------------------
// A small AABB tree over the triangles of a closed mesh (mesh frame), for the two queries
// FCL does not offer: "is this point inside the solid?" (ray parity) and "nearest surface
// point to this point".
class TriangleBvh {
 public:
  explicit TriangleBvh(std::shared_ptr<const TriangleMesh> mesh) : mesh_(std::move(mesh)) {
    const std::size_t n = mesh_->triangles.size();
    order_.resize(n);
    centroids_.resize(n);
    boxes_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      order_[i] = static_cast<int>(i);
      AlignedBox3d b;
      for (int k = 0; k < 3; ++k) {
        b.extend(vertex(static_cast<int>(i), k));
      }
      boxes_[i] = b;
      centroids_[i] = b.center();
    }
    nodes_.reserve(2 * n);
    build(0, static_cast<int>(n));
  }

  /// Inside the closed surface? Majority vote of the crossing-count parity of three rays in
  /// unrelated directions, so one ray grazing an edge or vertex cannot flip the answer.
  bool inside(const Vector3d& p) const {
    if (!nodes_[0].box.contains(p)) {
      return false;
    }
    static const std::array<Vector3d, 3> dirs = {
        Vector3d(0.6427876, 0.3420201, 0.6851939).normalized(),
        Vector3d(-0.3211245, 0.8870108, -0.3317612).normalized(),
        Vector3d(0.1034557, -0.5298361, -0.8417951).normalized()};
    int votes = 0;
    for (const Vector3d& d : dirs) {
      votes += (crossings(p, d) % 2 == 1) ? 1 : 0;
    }
    return votes >= 2;
  }

  /// Squared distance from p to the surface and the nearest surface point.
  double closestPoint(const Vector3d& p, Vector3d& nearest) const {
    double best = kInf;
    std::array<int, 128> stack{};
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& node = nodes_[static_cast<std::size_t>(stack[--top])];
      if (node.box.squaredExteriorDistance(p) >= best) {
        continue;
      }
      if (node.left < 0) {
        for (int i = node.first; i < node.first + node.count; ++i) {
          const int tri = order_[static_cast<std::size_t>(i)];
          const Vector3d q = closestOnTriangle(p, vertex(tri, 0), vertex(tri, 1), vertex(tri, 2));
          const double d2 = (q - p).squaredNorm();
          if (d2 < best) {
            best = d2;
            nearest = q;
          }
        }
        continue;
      }
      // Visit the nearer child first (pushed last).
      const Node& l = nodes_[static_cast<std::size_t>(node.left)];
      const Node& r = nodes_[static_cast<std::size_t>(node.right)];
      const bool leftNearer = l.box.squaredExteriorDistance(p) < r.box.squaredExteriorDistance(p);
      stack[top++] = leftNearer ? node.right : node.left;
      stack[top++] = leftNearer ? node.left : node.right;
    }
    return best;
  }

 private:
  struct Node {
    AlignedBox3d box;
    int left = -1;
    int right = -1;
    int first = 0;
    int count = 0;
  };

  const Vector3d& vertex(int tri, int k) const {
    return mesh_
        ->vertices[static_cast<std::size_t>(mesh_->triangles[static_cast<std::size_t>(tri)][k])];
  }

  int build(int first, int count) {
    const int id = static_cast<int>(nodes_.size());
    nodes_.emplace_back();
    AlignedBox3d box;
    AlignedBox3d cbox;
    for (int i = first; i < first + count; ++i) {
      const auto t = static_cast<std::size_t>(order_[static_cast<std::size_t>(i)]);
      box.extend(boxes_[t]);
      cbox.extend(centroids_[t]);
    }
    nodes_[static_cast<std::size_t>(id)].box = box;
    if (count <= 4) {
      nodes_[static_cast<std::size_t>(id)].first = first;
      nodes_[static_cast<std::size_t>(id)].count = count;
      return id;
    }
    int axis = 0;
    cbox.sizes().maxCoeff(&axis);
    const int mid = first + count / 2;
    std::nth_element(order_.begin() + first, order_.begin() + mid, order_.begin() + first + count,
                     [&](int a, int b) {
                       return centroids_[static_cast<std::size_t>(a)][axis] <
                              centroids_[static_cast<std::size_t>(b)][axis];
                     });
    const int left = build(first, mid - first);
    const int right = build(mid, first + count - mid);
    nodes_[static_cast<std::size_t>(id)].left = left;
    nodes_[static_cast<std::size_t>(id)].right = right;
    return id;
  }

  static bool rayHitsBox(const Vector3d& o, const Vector3d& invD, const AlignedBox3d& b) {
    double t0 = 0.0;
    double t1 = kInf;
    for (int a = 0; a < 3; ++a) {
      double tn = (b.min()[a] - o[a]) * invD[a];
      double tf = (b.max()[a] - o[a]) * invD[a];
      if (tn > tf) {
        std::swap(tn, tf);
      }
      t0 = std::max(t0, tn);
      t1 = std::min(t1, tf);
      if (t0 > t1) {
        return false;
      }
    }
    return true;
  }

  int crossings(const Vector3d& o, const Vector3d& d) const {
    const Vector3d invD = d.cwiseInverse();
    int hits = 0;
    std::array<int, 128> stack{};
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& node = nodes_[static_cast<std::size_t>(stack[--top])];
      if (!rayHitsBox(o, invD, node.box)) {
        continue;
      }
      if (node.left < 0) {
        for (int i = node.first; i < node.first + node.count; ++i) {
          const int tri = order_[static_cast<std::size_t>(i)];
          hits += rayHitsTriangle(o, d, vertex(tri, 0), vertex(tri, 1), vertex(tri, 2)) ? 1 : 0;
        }
        continue;
      }
      stack[top++] = node.left;
      stack[top++] = node.right;
    }
    return hits;
  }

  // Möller–Trumbore, half-open on the ray (t > 0).
  static bool rayHitsTriangle(const Vector3d& o, const Vector3d& d, const Vector3d& a,
                              const Vector3d& b, const Vector3d& c) {
    const Vector3d e1 = b - a;
    const Vector3d e2 = c - a;
    const Vector3d pv = d.cross(e2);
    const double det = e1.dot(pv);
    if (det == 0.0) {
      return false;
    }
    const double inv = 1.0 / det;
    const Vector3d tv = o - a;
    const double u = tv.dot(pv) * inv;
    if (u < 0.0 || u > 1.0) {
      return false;
    }
    const Vector3d qv = tv.cross(e1);
    const double v = d.dot(qv) * inv;
    if (v < 0.0 || u + v > 1.0) {
      return false;
    }
    return e2.dot(qv) * inv > 0.0;
  }

  // Ericson, Real-Time Collision Detection §5.1.5.
  static Vector3d closestOnTriangle(const Vector3d& p, const Vector3d& a, const Vector3d& b,
                                    const Vector3d& c) {
    const Vector3d ab = b - a;
    const Vector3d ac = c - a;
    const Vector3d ap = p - a;
    const double d1 = ab.dot(ap);
    const double d2 = ac.dot(ap);
    if (d1 <= 0.0 && d2 <= 0.0) {
      return a;
    }
    const Vector3d bp = p - b;
    const double d3 = ab.dot(bp);
    const double d4 = ac.dot(bp);
    if (d3 >= 0.0 && d4 <= d3) {
      return b;
    }
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
      return a + ab * (d1 / (d1 - d3));
    }
    const Vector3d cp = p - c;
    const double d5 = ab.dot(cp);
    const double d6 = ac.dot(cp);
    if (d6 >= 0.0 && d5 <= d6) {
      return c;
    }
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
      return a + ac * (d2 / (d2 - d6));
    }
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
      return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    const double denom = 1.0 / (va + vb + vc);
    return a + ab * (vb * denom) + ac * (vc * denom);
  }

  std::shared_ptr<const TriangleMesh> mesh_;
  std::vector<int> order_;
  std::vector<Vector3d> centroids_;
  std::vector<AlignedBox3d> boxes_;
  std::vector<Node> nodes_;
};

// ---------------------------------------------------------------------------------------
// Exact signed distances for the primitives. FCL 0.7's GJK (libccd and "indep") returns
// box–box and box–sphere distances that can be too LARGE (measured: +0.35 m at 2 m for
// two axis-aligned boxes, +1e-4 m for box–sphere with signed distance on), which a
// collision checker must not do; these closed forms are exact to rounding.

// Distance from a point q (box frame) to the box [−h, h]; negative inside (minus the
// distance to the nearest face).
double pointBoxSigned(const Vector3d& q, const Vector3d& h) {
  const Vector3d out = (q.cwiseAbs() - h).cwiseMax(0.0);
  if (out.squaredNorm() > 0.0) {
    return out.norm();
  }
  return -(h - q.cwiseAbs()).minCoeff();
}

// Squared distance between segments p1q1 and p2q2 (Ericson, §5.1.9).
double segmentSegment2(const Vector3d& p1, const Vector3d& q1, const Vector3d& p2,
                       const Vector3d& q2) {
  const Vector3d d1 = q1 - p1;
  const Vector3d d2 = q2 - p2;
  const Vector3d r = p1 - p2;
  const double a = d1.squaredNorm();
  const double e = d2.squaredNorm();
  const double f = d2.dot(r);
  const double c = d1.dot(r);
  const double b = d1.dot(d2);
  const double denom = a * e - b * b;
  double s = denom > 1e-14 * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
  double t = (b * s + f) / e;
  if (t < 0.0) {
    t = 0.0;
    s = std::clamp(-c / a, 0.0, 1.0);
  } else if (t > 1.0) {
    t = 1.0;
    s = std::clamp((b - c) / a, 0.0, 1.0);
  }
  return ((p1 + d1 * s) - (p2 + d2 * t)).squaredNorm();
}

// The separating-axis test of boxes A (half extents ha, pose Ra, xa) and B over the 15
// candidate axes L (both boxes' face normals and the nine edge-direction cross products),
// with B expressed in A's frame, as in Ericson, Real-Time Collision Detection, §4.4.1:
// calls visit(s, rA, rB, gA) for each, where s = |t·L| is the centres' distance along L,
// rA and rB the boxes' projected radii and gA = Σᵢ|aᵢ·L| how fast rA grows when A's half
// extents all grow together; stops when visit returns false (and returns false). |R| gets
// kParallel added so that near-parallel edges (a cross product close to zero) cannot
// separate by rounding: the test errs toward overlap by at most kParallel times the half
// extents.
template <class Visit>
bool visitSeparatingAxes(const Vector3d& ha, const Matrix3d& Ra, const Vector3d& xa,
                         const Vector3d& hb, const Matrix3d& Rb, const Vector3d& xb,
                         Visit&& visit) {
  constexpr double kParallel = 1e-12;
  const Matrix3d R = Ra.transpose() * Rb;
  const Vector3d t = Ra.transpose() * (xb - xa);
  const Matrix3d A = R.cwiseAbs().array() + kParallel;
  for (int i = 0; i < 3; ++i) {  // A's face normals
    if (!visit(std::abs(t[i]), ha[i], hb.dot(A.row(i)), 1.0)) {
      return false;
    }
  }
  for (int j = 0; j < 3; ++j) {  // B's face normals
    if (!visit(std::abs(t.dot(R.col(j))), ha.dot(A.col(j)), hb[j], A.col(j).sum())) {
      return false;
    }
  }
  for (int i = 0; i < 3; ++i) {  // edge pairs: axis a_i × b_j
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double ra = ha[i1] * A(i2, j) + ha[i2] * A(i1, j);
      const double rb = hb[j1] * A(i, j2) + hb[j2] * A(i, j1);
      if (!visit(std::abs(t[i2] * R(i1, j) - t[i1] * R(i2, j)), ra, rb, A(i2, j) + A(i1, j))) {
        return false;
      }
    }
  }
  return true;
}

// Whether boxes A and B overlap, touching included: no axis separates them. Used by
// intersects() instead of FCL's box–box query (about 1 800 instructions a call through
// its generic dispatch, this about 200; the planner's swept checks and screens call it
// tens of thousands of times a plan). Same answer as boxBoxSigned() ≤ 0 (test
// CollisionWorld.IntersectsConsistentWithClearance).
bool boxesOverlap(const Vector3d& ha, const Matrix3d& Ra, const Vector3d& xa, const Vector3d& hb,
                  const Matrix3d& Rb, const Vector3d& xb) {
  return visitSeparatingAxes(ha, Ra, xa, hb, Rb, xb,
                             [](double s, double rA, double rB, double) { return s <= rA + rB; });
}

// The least margin m at which boxesOverlap(ha + m, Ra, xa, hb, Rb, xb) holds: along each
// axis the grown box's radius is rA + m·gA, so the boxes stay apart along it while
// m < (s − rA − rB) / gA, and they overlap once m reaches the largest of these. The same
// axes and expressions as boxesOverlap, so the answer agrees with it to rounding.
// Negative when they overlap at m = 0.
double boxesContactMargin(const Vector3d& ha, const Matrix3d& Ra, const Vector3d& xa,
                          const Vector3d& hb, const Matrix3d& Rb, const Vector3d& xb) {
  double m = -std::numeric_limits<double>::infinity();
  visitSeparatingAxes(ha, Ra, xa, hb, Rb, xb, [&m](double s, double rA, double rB, double gA) {
    m = std::max(m, (s - rA - rB) / gA);
    return true;
  });
  return m;
}

// Signed distance between boxes A (half extents ha, pose Ra, xa) and B.
// Overlapping: minus the penetration depth, the smallest overlap over the 15 separating
// axes (these contain all face normals of the Minkowski difference, so it is exact).
// Apart: the smallest of the vertex–box and edge–edge distances, which include the
// closest feature pair of two disjoint convex polytopes.
double boxBoxSigned(const Vector3d& ha, const Matrix3d& Ra, const Vector3d& xa, const Vector3d& hb,
                    const Matrix3d& Rb, const Vector3d& xb) {
  const Vector3d d = xb - xa;
  double depth = kInf;  // smallest overlap
  Vector3d axisOfMaxSeparation = Vector3d::Zero();
  auto axis = [&](const Vector3d& L) {
    const double n = L.norm();
    if (n < 1e-9) {
      return;  // parallel edges: no new axis
    }
    const Vector3d u = L / n;
    const double overlap = (Ra.transpose() * u).cwiseAbs().dot(ha) +
                           (Rb.transpose() * u).cwiseAbs().dot(hb) - std::abs(u.dot(d));
    if (overlap < depth) {
      depth = overlap;
      axisOfMaxSeparation = u.dot(d) >= 0.0 ? u : Vector3d(-u);
    }
  };
  for (int i = 0; i < 3; ++i) {
    axis(Ra.col(i));
    axis(Rb.col(i));
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      axis(Ra.col(i).cross(Rb.col(j)));
    }
  }
  if (depth >= 0.0) {
    return -depth;
  }
  // Separated along L (pointing from A to B). Vertex–box distances give an upper bound;
  // an edge pair can only improve on it if its projections onto L leave a gap smaller
  // than the bound (B lies at L·p ≥ minB, A at L·p ≤ maxA), which prunes the far sides.
  const Vector3d& L = axisOfMaxSeparation;
  std::array<Vector3d, 8> va;
  std::array<Vector3d, 8> vb;
  std::array<double, 8> pa{};
  std::array<double, 8> pb{};
  double maxA = -kInf;
  double minB = kInf;
  double best2 = kInf;
  for (std::size_t i = 0; i < 8; ++i) {
    const Vector3d s((i & 1U) != 0 ? 1.0 : -1.0, (i & 2U) != 0 ? 1.0 : -1.0,
                     (i & 4U) != 0 ? 1.0 : -1.0);
    va[i] = xa + Ra * ha.cwiseProduct(s);
    vb[i] = xb + Rb * hb.cwiseProduct(s);
    pa[i] = L.dot(va[i]);
    pb[i] = L.dot(vb[i]);
    maxA = std::max(maxA, pa[i]);
    minB = std::min(minB, pb[i]);
    const Vector3d qa = Rb.transpose() * (va[i] - xb);
    const Vector3d qb = Ra.transpose() * (vb[i] - xa);
    best2 = std::min(best2, (qa.cwiseAbs() - hb).cwiseMax(0.0).squaredNorm());
    best2 = std::min(best2, (qb.cwiseAbs() - ha).cwiseMax(0.0).squaredNorm());
  }
  static constexpr std::array<std::array<std::size_t, 2>, 12> kEdges = {{{0, 1},
                                                                         {2, 3},
                                                                         {4, 5},
                                                                         {6, 7},
                                                                         {0, 2},
                                                                         {1, 3},
                                                                         {4, 6},
                                                                         {5, 7},
                                                                         {0, 4},
                                                                         {1, 5},
                                                                         {2, 6},
                                                                         {3, 7}}};
  std::array<double, 12> gapA{};
  std::array<double, 12> gapB{};
  for (std::size_t e = 0; e < 12; ++e) {
    gapA[e] = minB - std::max(pa[kEdges[e][0]], pa[kEdges[e][1]]);
    gapB[e] = std::min(pb[kEdges[e][0]], pb[kEdges[e][1]]) - maxA;
  }
  for (std::size_t i = 0; i < 12; ++i) {
    if (gapA[i] * gapA[i] >= best2) {
      continue;
    }
    for (std::size_t j = 0; j < 12; ++j) {
      if (gapB[j] * gapB[j] >= best2) {
        continue;
      }
      best2 = std::min(best2, segmentSegment2(va[kEdges[i][0]], va[kEdges[i][1]], vb[kEdges[j][0]],
                                              vb[kEdges[j][1]]));
    }
  }
  return std::sqrt(best2);
}

// ---------------------------------------------------------------------------------------

enum class Kind { Box, Sphere, Mesh };

struct Obstacle {
  std::string name;
  Kind kind = Kind::Box;
  std::shared_ptr<const fcl::CollisionGeometryd> geometry;
  // For the boolean overlap test (intersects()): the same shape; for meshes the triangles
  // in an OBB tree, for which FCL bounds the grown vehicle box directly (with OBBRSS it
  // fits a box to the box's vertices on every call: measured 12 % of a crater plan).
  std::shared_ptr<const fcl::CollisionGeometryd> overlapGeometry;
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  Matrix3d rotation = Matrix3d::Identity();
  Vector3d position = Vector3d::Zero();
  Vector3d center = Vector3d::Zero();  // bounding sphere, world frame
  double radius = 0.0;
  AlignedBox3d worldBox;
  Vector3d half = Vector3d::Zero();  // box half extents
  double sphereRadius = 0.0;
  std::shared_ptr<const TriangleMesh> mesh;  // meshes: the triangles, mesh frame
  std::shared_ptr<const TriangleBvh> solid;  // closed meshes only
  std::size_t triangles = 0;
};

void requireFiniteVector(const Vector3d& v, std::string_view field) {
  if (!v.allFinite()) {
    std::ostringstream s;
    s << "must be finite, got (" << v.transpose() << ")";
    throw InvalidInput(std::string(field), s.str());
  }
}

void requireRotation(const Matrix3d& R, std::string_view field) {
  if (!planner::so3::isRotation(R)) {  // false for a non-finite R too
    throw InvalidInput(std::string(field), R.allFinite()
                                               ? "is not a rotation matrix (RᵀR ≠ I or det < 0)"
                                               : "must be finite");
  }
}

AlignedBox3d rotatedBox(const Matrix3d& R, const Vector3d& c, const Vector3d& half) {
  const Vector3d h = R.cwiseAbs() * half;
  return {c - h, c + h};
}

fcl::Transform3d toFcl(const Matrix3d& R, const Vector3d& x) {
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.linear() = R;
  tf.translation() = x;
  return tf;
}

}  // namespace

struct CollisionWorld::Impl {
  Vector3d size;
  Vector3d half;
  double radius;
  std::shared_ptr<const fcl::Boxd> vehicle;
  std::vector<Obstacle> obstacles;

  void checkName(const std::string& name) const {
    if (name.empty()) {
      throw InvalidInput("obstacle.name", "must not be empty");
    }
    for (const Obstacle& o : obstacles) {
      if (o.name == name) {
        throw InvalidInput("obstacle.name", "duplicate obstacle name '" + name + "'");
      }
    }
  }

  static void checkPose(const Matrix3d& R, const Vector3d& x) {
    requireRotation(R, "pose.R");
    requireFiniteVector(x, "pose.x");
  }

  // Signed clearance to one obstacle (see the header for the cases).
  double clearanceTo(const Obstacle& o, const Matrix3d& R, const Vector3d& x,
                     const fcl::Transform3d& tf) const {
    if (o.kind == Kind::Box) {
      return boxBoxSigned(half, R, x, o.half, o.rotation, o.position);
    }
    if (o.kind == Kind::Sphere) {
      return pointBoxSigned(R.transpose() * (o.position - x), half) - o.sphereRadius;
    }
    if (o.solid && o.worldBox.contains(x)) {
      const Vector3d local = o.rotation.transpose() * (x - o.position);
      if (o.solid->inside(local)) {
        Vector3d nearest = Vector3d::Zero();
        const double d = std::sqrt(o.solid->closestPoint(local, nearest));
        if (!(d > 0.0)) {
          return -half.minCoeff();
        }
        const Vector3d nBody = R.transpose() * (o.rotation * ((nearest - local) / d));
        return -(d + nBody.cwiseAbs().dot(half));
      }
    }
    // Boolean FCL test that lists every intersected triangle (no contact geometry: its
    // MPR depths were found to be unreliable, up to 10× the true depth).
    fcl::CollisionRequestd creq(std::max<std::size_t>(o.triangles, 1), false);
    fcl::CollisionResultd cres;
    fcl::collide(vehicle.get(), tf, o.geometry.get(), o.tf, creq, cres);
    if (cres.isCollision()) {
      // Depth of the box through each intersected triangle's plane, to the nearer side.
      const Vector3d c = o.rotation.transpose() * (x - o.position);
      const Matrix3d Rl = o.rotation.transpose() * R;  // vehicle axes in the mesh frame
      double depth = 0.0;
      for (std::size_t i = 0; i < cres.numContacts(); ++i) {
        const fcl::Contactd& ct = cres.getContact(i);
        const int id = ct.o1 == o.geometry.get() ? ct.b1 : ct.b2;
        if (id < 0 || static_cast<std::size_t>(id) >= o.triangles) {
          continue;
        }
        const Vector3i& t = o.mesh->triangles[static_cast<std::size_t>(id)];
        const Vector3d& a = o.mesh->vertices[static_cast<std::size_t>(t[0])];
        const Vector3d n = (o.mesh->vertices[static_cast<std::size_t>(t[1])] - a)
                               .cross(o.mesh->vertices[static_cast<std::size_t>(t[2])] - a)
                               .normalized();
        const double hn = (Rl.transpose() * n).cwiseAbs().dot(half);
        depth = std::max(depth, hn - std::abs((c - a).dot(n)));
      }
      return -depth;
    }
    fcl::DistanceRequestd req(false, false);
    fcl::DistanceResultd res;
    fcl::distance(vehicle.get(), tf, o.geometry.get(), o.tf, req, res);
    return std::max(res.min_distance, 0.0);
  }

  // Smallest signed clearance and the index of its obstacle (−1 with no obstacles).
  std::pair<double, int> nearest(const Matrix3d& R, const Vector3d& x) const {
    checkPose(R, x);
    const fcl::Transform3d tf = toFcl(R, x);
    // Visit obstacles by increasing lower bound |x − c| − r_obstacle − r_vehicle.
    std::vector<std::pair<double, int>> order;
    order.reserve(obstacles.size());
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      const Obstacle& o = obstacles[i];
      order.emplace_back((x - o.center).norm() - o.radius - radius, static_cast<int>(i));
    }
    std::sort(order.begin(), order.end());
    double best = kInf;
    int which = -1;
    for (const auto& [lowerBound, i] : order) {
      if (lowerBound >= best) {
        break;
      }
      const double c = clearanceTo(obstacles[static_cast<std::size_t>(i)], R, x, tf);
      if (c < best || which < 0) {
        best = c;
        which = i;
      }
    }
    return {best, which};
  }

  void add(Obstacle o, const Vector3d& localCenter, double localRadius, const Vector3d& localHalf) {
    o.tf = toFcl(o.rotation, o.position);
    o.center = o.rotation * localCenter + o.position;
    o.radius = localRadius;
    o.worldBox = rotatedBox(o.rotation, o.center, localHalf);
    obstacles.push_back(std::move(o));
  }
};

CollisionWorld::CollisionWorld(const Eigen::Vector3d& vehicleSize)
    : impl_(std::make_unique<Impl>()) {
  planner::requirePositive(vehicleSize.x(), "vehicle.size.x");
  planner::requirePositive(vehicleSize.y(), "vehicle.size.y");
  planner::requirePositive(vehicleSize.z(), "vehicle.size.z");
  impl_->size = vehicleSize;
  impl_->half = 0.5 * vehicleSize;
  impl_->radius = impl_->half.norm();
  impl_->vehicle = std::make_shared<const fcl::Boxd>(vehicleSize);
}

CollisionWorld::~CollisionWorld() = default;
CollisionWorld::CollisionWorld(CollisionWorld&&) noexcept = default;
CollisionWorld& CollisionWorld::operator=(CollisionWorld&&) noexcept = default;

void CollisionWorld::addBox(const std::string& name, const Eigen::Vector3d& size,
                            const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation) {
  impl_->checkName(name);
  const std::string f = "obstacle '" + name + "'";
  planner::requirePositive(size.x(), f + ".size.x");
  planner::requirePositive(size.y(), f + ".size.y");
  planner::requirePositive(size.z(), f + ".size.z");
  requireFiniteVector(position, f + ".position");
  requireRotation(rotation, f + ".rotation");
  Obstacle o;
  o.name = name;
  o.kind = Kind::Box;
  o.geometry = std::make_shared<const fcl::Boxd>(size);
  o.half = 0.5 * size;
  o.rotation = rotation;
  o.position = position;
  impl_->add(std::move(o), Vector3d::Zero(), 0.5 * size.norm(), 0.5 * size);
}

void CollisionWorld::addSphere(const std::string& name, double radius,
                               const Eigen::Vector3d& position) {
  impl_->checkName(name);
  const std::string f = "obstacle '" + name + "'";
  planner::requirePositive(radius, f + ".radius");
  requireFiniteVector(position, f + ".position");
  Obstacle o;
  o.name = name;
  o.kind = Kind::Sphere;
  o.geometry = std::make_shared<const fcl::Sphered>(radius);
  o.sphereRadius = radius;
  o.position = position;
  impl_->add(std::move(o), Vector3d::Zero(), radius, Vector3d::Constant(radius));
}

void CollisionWorld::addMesh(const std::string& name, const TriangleMesh& mesh,
                             const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation) {
  impl_->checkName(name);
  const std::string f = "obstacle '" + name + "'";
  requireFiniteVector(position, f + ".position");
  requireRotation(rotation, f + ".rotation");
  if (mesh.triangles.empty()) {
    throw InvalidInput(f + ".mesh", "has no triangles");
  }
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    requireFiniteVector(mesh.vertices[i], f + ".mesh.vertices[" + std::to_string(i) + "]");
  }
  const MeshTopology topo = analyzeTopology(mesh);  // also validates the indices

  auto model = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  std::vector<fcl::Triangle> tris;
  tris.reserve(mesh.triangles.size());
  for (const Vector3i& t : mesh.triangles) {
    tris.emplace_back(static_cast<std::size_t>(t[0]), static_cast<std::size_t>(t[1]),
                      static_cast<std::size_t>(t[2]));
  }
  if (model->beginModel(static_cast<int>(tris.size()), static_cast<int>(mesh.vertices.size())) !=
          fcl::BVH_OK ||
      model->addSubModel(mesh.vertices, tris) != fcl::BVH_OK || model->endModel() != fcl::BVH_OK) {
    throw InvalidInput(f + ".mesh", "FCL could not build a BVH from it");
  }
  model->computeLocalAABB();
  auto overlap = std::make_shared<fcl::BVHModel<fcl::OBBd>>();
  if (overlap->beginModel(static_cast<int>(tris.size()), static_cast<int>(mesh.vertices.size())) !=
          fcl::BVH_OK ||
      overlap->addSubModel(mesh.vertices, tris) != fcl::BVH_OK ||
      overlap->endModel() != fcl::BVH_OK) {
    throw InvalidInput(f + ".mesh", "FCL could not build a BVH from it");
  }
  overlap->computeLocalAABB();

  AlignedBox3d box;
  for (const Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      box.extend(mesh.vertices[static_cast<std::size_t>(t[k])]);
    }
  }
  const Vector3d c = box.center();
  double r = 0.0;
  for (const Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      r = std::max(r, (mesh.vertices[static_cast<std::size_t>(t[k])] - c).norm());
    }
  }

  Obstacle o;
  o.name = name;
  o.kind = Kind::Mesh;
  o.geometry = std::move(model);
  o.overlapGeometry = std::move(overlap);
  o.rotation = rotation;
  o.position = position;
  o.triangles = mesh.triangles.size();
  o.mesh = std::make_shared<const TriangleMesh>(mesh);
  if (topo.closed()) {
    o.solid = std::make_shared<const TriangleBvh>(o.mesh);
  }
  impl_->add(std::move(o), c, r, 0.5 * box.sizes());
}

double CollisionWorld::clearance(const Eigen::Matrix3d& R, const Eigen::Vector3d& x) const {
  return impl_->nearest(R, x).first;
}

CollisionWorld::Nearest CollisionWorld::nearestObstacle(const Eigen::Matrix3d& R,
                                                        const Eigen::Vector3d& x) const {
  const auto [c, i] = impl_->nearest(R, x);
  Nearest n;
  if (i >= 0) {
    n.name = impl_->obstacles[static_cast<std::size_t>(i)].name;
    n.clearance = c;
  }
  return n;
}

bool CollisionWorld::intersects(const Eigen::Matrix3d& R, const Eigen::Vector3d& x,
                                double margin) const {
  Impl::checkPose(R, x);
  planner::requireNonNegative(margin, "margin");
  const Vector3d hg = impl_->half.array() + margin;
  const double rg = hg.norm();
  const AlignedBox3d vbox = rotatedBox(R, x, hg);
  // FCL's vehicle box and transform, built only when a sphere or mesh needs them.
  std::optional<fcl::Boxd> grown;
  std::optional<fcl::Transform3d> tf;
  for (const Obstacle& o : impl_->obstacles) {
    const double reach = o.radius + rg;
    if ((x - o.center).squaredNorm() > reach * reach || !vbox.intersects(o.worldBox)) {
      continue;
    }
    if (o.kind == Kind::Box) {
      if (boxesOverlap(hg, R, x, o.half, o.rotation, o.position)) {
        return true;
      }
      continue;
    }
    if (!grown) {
      grown.emplace(2.0 * hg);
      tf = toFcl(R, x);
    }
    const fcl::CollisionRequestd req;  // boolean: one contact, no contact data
    fcl::CollisionResultd res;
    fcl::collide(&*grown, *tf, o.overlapGeometry ? o.overlapGeometry.get() : o.geometry.get(), o.tf,
                 req, res);
    if (res.isCollision()) {
      return true;
    }
    if (o.solid && o.worldBox.contains(x) &&
        o.solid->inside(o.rotation.transpose() * (x - o.position))) {
      return true;
    }
  }
  return false;
}

double CollisionWorld::contactMargin(const Eigen::Matrix3d& R, const Eigen::Vector3d& x,
                                     double cap) const {
  Impl::checkPose(R, x);
  planner::requireNonNegative(cap, "cap");
  double margin = cap;
  const double rg = (impl_->half.array() + cap).matrix().norm();
  bool others = false;  // a sphere or mesh within reach
  for (const Obstacle& o : impl_->obstacles) {
    const double reach = o.radius + rg;
    if ((x - o.center).squaredNorm() > reach * reach) {
      continue;
    }
    if (o.kind == Kind::Box) {
      margin = std::min(margin, std::max(0.0, boxesContactMargin(impl_->half, R, x, o.half,
                                                                 o.rotation, o.position)));
    } else {
      others = true;
    }
  }
  if (others && margin > 0.0 && intersects(R, x, margin)) {
    // The boxes stay apart below `margin`: the interface's bisection finds the others'.
    margin = planner::CollisionQuery::contactMargin(R, x, margin);
  }
  return margin;
}

double CollisionWorld::boundingRadius() const {
  return impl_->radius;
}
const Eigen::Vector3d& CollisionWorld::vehicleSize() const {
  return impl_->size;
}
std::size_t CollisionWorld::obstacleCount() const {
  return impl_->obstacles.size();
}
std::vector<std::string> CollisionWorld::obstacleNames() const {
  std::vector<std::string> names;
  names.reserve(impl_->obstacles.size());
  for (const Obstacle& o : impl_->obstacles) {
    names.push_back(o.name);
  }
  return names;
}

}  // namespace cubeplan::scene
