#pragma once

// Closed test polyhedra for the gravity tests and benchmarks: an icosphere and a box.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

namespace cubeplan::testing {

struct Polyhedron {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;
};

/// The icosahedron subdivided `levels` times (20·4^levels faces), vertices on the sphere of
/// `radius` about `center`, faces outward.
inline Polyhedron icosphere(int levels, double radius,
                            const Eigen::Vector3d& center = Eigen::Vector3d::Zero()) {
  const double t = 0.5 * (1.0 + std::sqrt(5.0));
  Polyhedron p;
  p.vertices = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (auto& v : p.vertices) {
    v.normalize();
  }
  p.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                 {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                 {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                 {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto it = mid.find(key);
      if (it != mid.end()) {
        return it->second;
      }
      p.vertices.push_back((p.vertices[a] + p.vertices[b]).normalized());
      const int id = static_cast<int>(p.vertices.size()) - 1;
      mid.emplace(key, id);
      return id;
    };
    std::vector<Eigen::Vector3i> next;
    for (const auto& f : p.triangles) {
      const int a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
      next.emplace_back(f[0], a, c);
      next.emplace_back(f[1], b, a);
      next.emplace_back(f[2], c, b);
      next.emplace_back(a, b, c);
    }
    p.triangles = std::move(next);
  }
  for (auto& v : p.vertices) {
    v = center + radius * v;
  }
  return p;
}

/// The box [lo, hi], 8 vertices, 12 outward triangles.
inline Polyhedron box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  Polyhedron p;
  for (int k = 0; k < 8; ++k) {
    p.vertices.emplace_back((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(),
                            (k & 4) ? hi.z() : lo.z());
  }
  // Each face as a quad (counter-clockwise seen from outside).
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    p.triangles.emplace_back(q[0], q[1], q[2]);
    p.triangles.emplace_back(q[0], q[2], q[3]);
  }
  return p;
}

}  // namespace cubeplan::testing
