#include "widgets/plots/outline.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <numbers>
#include <unordered_map>
#include <utility>

#include "scene/mesh_repository.hpp"

namespace cubeplan::widgets {

namespace {

double cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

std::uint64_t edgeKey(int a, int b) {
  const auto lo = static_cast<std::uint32_t>(std::min(a, b));
  const auto hi = static_cast<std::uint32_t>(std::max(a, b));
  return (static_cast<std::uint64_t>(hi) << 32) | lo;
}

}  // namespace

Polyline2 convexHull(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) {
    return p;
  }
  // Andrew's monotone chain.
  Polyline2 h(2 * p.size());
  std::size_t k = 0;
  for (const Eigen::Vector2d& q : p) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], q) <= 0.0) {
      --k;
    }
    h[k++] = q;
  }
  for (std::size_t i = p.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && cross(h[k - 2], h[k - 1], p[i]) <= 0.0) {
      --k;
    }
    h[k++] = p[i];
  }
  h.resize(k);  // the last point equals the first: closed
  return h;
}

std::vector<Polyline2> meshSection(const scene::TriangleMesh& mesh, int horizontal, int vertical,
                                   int depthAxis, double depth) {
  // Each crossed triangle gives one segment between two crossed edges; the point on an
  // edge depends only on the edge, so neighbouring segments share their end points.
  std::unordered_map<std::uint64_t, Eigen::Vector2d> point;
  std::unordered_map<std::uint64_t, std::vector<int>> segmentsAt;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> segments;
  auto above = [&](int v) { return mesh.vertices[v][depthAxis] >= depth; };
  auto crossing = [&](int a, int b) {
    const std::uint64_t key = edgeKey(a, b);
    if (!point.contains(key)) {
      const Eigen::Vector3d& pa = mesh.vertices[std::min(a, b)];
      const Eigen::Vector3d& pb = mesh.vertices[std::max(a, b)];
      const double s = (depth - pa[depthAxis]) / (pb[depthAxis] - pa[depthAxis]);
      const Eigen::Vector3d q = pa + s * (pb - pa);
      point.emplace(key, Eigen::Vector2d(q[horizontal], q[vertical]));
    }
    return key;
  };
  for (const Eigen::Vector3i& tri : mesh.triangles) {
    std::uint64_t ends[2];
    int n = 0;
    for (int e = 0; e < 3; ++e) {
      const int a = tri[e];
      const int b = tri[(e + 1) % 3];
      if (above(a) != above(b) && n < 2) {
        ends[n++] = crossing(a, b);
      }
    }
    if (n == 2) {
      const int id = static_cast<int>(segments.size());
      segments.emplace_back(ends[0], ends[1]);
      segmentsAt[ends[0]].push_back(id);
      segmentsAt[ends[1]].push_back(id);
    }
  }
  std::vector<char> used(segments.size(), 0);
  auto nextFrom = [&](std::uint64_t key) {
    for (int id : segmentsAt[key]) {
      if (!used[id]) {
        return id;
      }
    }
    return -1;
  };
  std::vector<Polyline2> out;
  for (std::size_t s0 = 0; s0 < segments.size(); ++s0) {
    if (used[s0]) {
      continue;
    }
    used[s0] = 1;
    std::vector<std::uint64_t> chain{segments[s0].first, segments[s0].second};
    for (int pass = 0; pass < 2; ++pass) {  // grow forwards, then backwards
      for (int id = nextFrom(chain.back()); id >= 0; id = nextFrom(chain.back())) {
        used[id] = 1;
        const auto& [a, b] = segments[id];
        chain.push_back(a == chain.back() ? b : a);
      }
      std::reverse(chain.begin(), chain.end());
    }
    Polyline2 line;
    line.reserve(chain.size());
    for (std::uint64_t key : chain) {
      line.push_back(point.at(key));
    }
    out.push_back(std::move(line));
  }
  return out;
}

ObstacleOutline obstacleOutline(const scene::ObstacleSpec& o, int horizontal, int vertical,
                                double depth) {
  ObstacleOutline out;
  out.name = o.name;
  out.depth = depth;
  const Eigen::Matrix3d R = o.orientation.normalized().toRotationMatrix();
  switch (o.shape) {
    case scene::ObstacleSpec::Shape::Box: {
      std::vector<Eigen::Vector2d> corners;
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d local((c & 1 ? 0.5 : -0.5) * o.size.x(),
                                    (c & 2 ? 0.5 : -0.5) * o.size.y(),
                                    (c & 4 ? 0.5 : -0.5) * o.size.z());
        const Eigen::Vector3d w = o.position + R * local;
        corners.emplace_back(w[horizontal], w[vertical]);
      }
      out.polylines.push_back(convexHull(std::move(corners)));
      break;
    }
    case scene::ObstacleSpec::Shape::Sphere: {
      Polyline2 circle;
      constexpr int kSegments = 72;
      for (int i = 0; i <= kSegments; ++i) {
        const double a = 2.0 * std::numbers::pi * (i % kSegments) / kSegments;
        circle.emplace_back(o.position[horizontal] + o.radius * std::cos(a),
                            o.position[vertical] + o.radius * std::sin(a));
      }
      out.polylines.push_back(std::move(circle));
      break;
    }
    case scene::ObstacleSpec::Shape::Mesh: {
      out.section = true;
      scene::TriangleMesh mesh;
      try {
        mesh = scene::MeshRepository::global().get(o.meshResolved, o.scale)->mesh;
      } catch (const std::exception& e) {  // MeshError, or InvalidInput for the scale
        out.problem = e.what();
        return out;
      }
      for (Eigen::Vector3d& v : mesh.vertices) {
        v = o.position + R * v;
      }
      out.polylines = meshSection(mesh, horizontal, vertical, 3 - horizontal - vertical, depth);
      if (out.polylines.empty() && !mesh.vertices.empty()) {
        // The plane passes above or below the body (e.g. a path under an asteroid): its
        // projection's outline says where it is.
        std::vector<Eigen::Vector2d> projected;
        projected.reserve(mesh.vertices.size());
        for (const Eigen::Vector3d& v : mesh.vertices) {
          projected.emplace_back(v[horizontal], v[vertical]);
        }
        out.polylines.push_back(convexHull(std::move(projected)));
        out.section = false;
        out.sectionMissed = true;
      }
      break;
    }
  }
  return out;
}

}  // namespace cubeplan::widgets
