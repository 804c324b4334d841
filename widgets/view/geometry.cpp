#include "widgets/view/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace cubeplan::widgets {

namespace {
constexpr double kPi = std::numbers::pi;
}

void MeshData::addVertex(const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
  vertices.insert(vertices.end(), {static_cast<float>(p.x()), static_cast<float>(p.y()),
                                   static_cast<float>(p.z()), static_cast<float>(n.x()),
                                   static_cast<float>(n.y()), static_cast<float>(n.z())});
  bounds.extend(p);
}

void MeshData::addFlatTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               const Eigen::Vector3d& c) {
  Eigen::Vector3d n = (b - a).cross(c - a);
  const double len = n.norm();
  n = len > 0.0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::UnitZ();
  addVertex(a, n);
  addVertex(b, n);
  addVertex(c, n);
}

std::shared_ptr<const MeshData> makeUnitCube() {
  auto m = std::make_shared<MeshData>();
  const scene::TriangleMesh box = scene::makeBoxMesh(Eigen::Vector3d::Ones());
  for (const Eigen::Vector3i& t : box.triangles) {
    m->addFlatTriangle(box.vertices[t[0]], box.vertices[t[1]], box.vertices[t[2]]);
  }
  return m;
}

std::shared_ptr<const MeshData> makeUnitSphere(int slices, int stacks) {
  auto m = std::make_shared<MeshData>();
  auto point = [&](int i, int j) {
    const double th = kPi * j / stacks;  // from +z
    const double ph = 2.0 * kPi * i / slices;
    return Eigen::Vector3d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
  };
  for (int j = 0; j < stacks; ++j) {
    for (int i = 0; i < slices; ++i) {
      const Eigen::Vector3d a = point(i, j), b = point(i, j + 1), c = point(i + 1, j + 1),
                            d = point(i + 1, j);
      if (j > 0) {
        m->addVertex(a, a);
        m->addVertex(b, b);
        m->addVertex(d, d);
      }
      if (j < stacks - 1) {
        m->addVertex(d, d);
        m->addVertex(b, b);
        m->addVertex(c, c);
      }
    }
  }
  return m;
}

std::shared_ptr<const MeshData> makeUnitCone(int slices) {
  auto m = std::make_shared<MeshData>();
  const double s = 1.0 / std::sqrt(2.0);
  for (int i = 0; i < slices; ++i) {
    const double p0 = 2.0 * kPi * i / slices, p1 = 2.0 * kPi * (i + 1) / slices;
    const double pm = 0.5 * (p0 + p1);
    const Eigen::Vector3d a(std::cos(p0), std::sin(p0), 1.0), b(std::cos(p1), std::sin(p1), 1.0);
    const Eigen::Vector3d na(s * std::cos(p0), s * std::sin(p0), -s),
        nb(s * std::cos(p1), s * std::sin(p1), -s), nm(s * std::cos(pm), s * std::sin(pm), -s);
    m->addVertex(Eigen::Vector3d::Zero(), nm);
    m->addVertex(b, nb);
    m->addVertex(a, na);
  }
  return m;
}

std::shared_ptr<const MeshData> makeUnitCylinder(int slices) {
  auto m = std::make_shared<MeshData>();
  for (int i = 0; i < slices; ++i) {
    const double p0 = 2.0 * kPi * i / slices, p1 = 2.0 * kPi * (i + 1) / slices;
    const Eigen::Vector3d n0(std::cos(p0), std::sin(p0), 0.0), n1(std::cos(p1), std::sin(p1), 0.0);
    const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
    m->addVertex(n0, n0);
    m->addVertex(n1, n1);
    m->addVertex(n1 + z, n1);
    m->addVertex(n0, n0);
    m->addVertex(n1 + z, n1);
    m->addVertex(n0 + z, n0);
    m->addVertex(Eigen::Vector3d::Zero(), -z);
    m->addVertex(n1, -z);
    m->addVertex(n0, -z);
    m->addVertex(z, z);
    m->addVertex(n0 + z, z);
    m->addVertex(n1 + z, z);
  }
  return m;
}

std::shared_ptr<const MeshData> makeTorus(double tube, int segments, int sides) {
  auto m = std::make_shared<MeshData>();
  auto at = [&](int i, int j, Eigen::Vector3d* normal) {
    const double u = 2.0 * kPi * i / segments, v = 2.0 * kPi * j / sides;
    const Eigen::Vector3d c(std::cos(u), std::sin(u), 0.0);
    const Eigen::Vector3d n = std::cos(v) * c + std::sin(v) * Eigen::Vector3d::UnitZ();
    *normal = n;
    return Eigen::Vector3d(c + tube * n);
  };
  for (int i = 0; i < segments; ++i) {
    for (int j = 0; j < sides; ++j) {
      Eigen::Vector3d na, nb, nc, nd;
      const Eigen::Vector3d a = at(i, j, &na), b = at(i + 1, j, &nb), c = at(i + 1, j + 1, &nc),
                            d = at(i, j + 1, &nd);
      m->addVertex(a, na);
      m->addVertex(b, nb);
      m->addVertex(c, nc);
      m->addVertex(a, na);
      m->addVertex(c, nc);
      m->addVertex(d, nd);
    }
  }
  return m;
}

std::shared_ptr<const MeshData> makeMesh(const scene::TriangleMesh& mesh) {
  auto m = std::make_shared<MeshData>();
  m->vertices.reserve(mesh.triangles.size() * 18);
  for (const Eigen::Vector3i& t : mesh.triangles) {
    m->addFlatTriangle(mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]);
  }
  return m;
}

void LineData::addSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                          const Eigen::Vector4f& colour, float width) {
  addSegment(a, b, colour, colour, width);
}

void LineData::addSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                          const Eigen::Vector4f& colourA, const Eigen::Vector4f& colourB,
                          float width) {
  vertices.insert(vertices.end(),
                  {static_cast<float>(a.x()), static_cast<float>(a.y()), static_cast<float>(a.z()),
                   colourA[0], colourA[1], colourA[2], colourA[3], width, static_cast<float>(b.x()),
                   static_cast<float>(b.y()), static_cast<float>(b.z()), colourB[0], colourB[1],
                   colourB[2], colourB[3], width});
}

void LineData::addPolyline(const Eigen::Matrix3Xd& points, const Eigen::Vector4f& colour,
                           float width) {
  for (Eigen::Index i = 1; i < points.cols(); ++i) {
    addSegment(points.col(i - 1), points.col(i), colour, width);
  }
}

Eigen::Matrix3d rotationFromZ(const Eigen::Vector3d& d) {
  const double n = d.norm();
  if (!(n > 0.0)) {
    return Eigen::Matrix3d::Identity();
  }
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), d / n).toRotationMatrix();
}

std::array<Eigen::Vector3d, 8> boxCorners(const Eigen::Isometry3d& pose,
                                          const Eigen::Vector3d& size) {
  const Eigen::Vector3d h = 0.5 * size;
  return boxCorners(pose, Eigen::AlignedBox3d(-h, h));
}

std::array<Eigen::Vector3d, 8> boxCorners(const Eigen::Isometry3d& pose,
                                          const Eigen::AlignedBox3d& box) {
  std::array<Eigen::Vector3d, 8> c;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d p((i & 1) ? box.max().x() : box.min().x(),
                            (i & 2) ? box.max().y() : box.min().y(),
                            (i & 4) ? box.max().z() : box.min().z());
    c[i] = pose * p;
  }
  return c;
}

std::optional<double> intersectBox(const Ray& ray, const Eigen::Isometry3d& pose,
                                   const Eigen::Vector3d& size) {
  // Slab test in the box's own axes.
  const Eigen::Isometry3d inv = pose.inverse();
  const Eigen::Vector3d o = inv * ray.origin;
  const Eigen::Vector3d d = inv.linear() * ray.direction;
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    const double h = 0.5 * size[k];
    if (std::abs(d[k]) < 1e-15) {
      if (o[k] < -h || o[k] > h) {
        return std::nullopt;
      }
      continue;
    }
    double a = (-h - o[k]) / d[k], b = (h - o[k]) / d[k];
    if (a > b) {
      std::swap(a, b);
    }
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    if (t0 > t1) {
      return std::nullopt;
    }
  }
  return t0;
}

std::optional<double> intersectSphere(const Ray& ray, const Eigen::Vector3d& centre,
                                      double radius) {
  const Eigen::Vector3d oc = ray.origin - centre;
  const double b = oc.dot(ray.direction);
  const double c = oc.squaredNorm() - radius * radius;
  const double disc = b * b - c;
  if (disc < 0.0) {
    return std::nullopt;
  }
  const double s = std::sqrt(disc);
  if (-b + s < 0.0) {
    return std::nullopt;
  }
  return std::max(0.0, -b - s);
}

std::optional<double> intersectMesh(const Ray& ray, const Eigen::Isometry3d& pose,
                                    const MeshData& mesh) {
  const Eigen::Isometry3d inv = pose.inverse();
  Ray local;
  local.origin = inv * ray.origin;
  local.direction = inv.linear() * ray.direction;
  if (!intersectBox(local, Eigen::Isometry3d(Eigen::Translation3d(mesh.bounds.center())),
                    mesh.bounds.sizes() * 1.0001)) {
    return std::nullopt;
  }
  // Möller–Trumbore over every triangle; fine for a click.
  std::optional<double> best;
  const Eigen::Vector3d o = local.origin, d = local.direction;
  for (int t = 0; t < mesh.triangleCount(); ++t) {
    const Eigen::Vector3d a = mesh.position(3 * t).cast<double>();
    const Eigen::Vector3d e1 = mesh.position(3 * t + 1).cast<double>() - a;
    const Eigen::Vector3d e2 = mesh.position(3 * t + 2).cast<double>() - a;
    const Eigen::Vector3d p = d.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-18) {
      continue;
    }
    const Eigen::Vector3d s = o - a;
    const double u = s.dot(p) / det;
    if (u < 0.0 || u > 1.0) {
      continue;
    }
    const Eigen::Vector3d q = s.cross(e1);
    const double v = d.dot(q) / det;
    if (v < 0.0 || u + v > 1.0) {
      continue;
    }
    const double h = e2.dot(q) / det;
    if (h >= 0.0 && (!best || h < *best)) {
      best = h;
    }
  }
  return best;
}

double distanceToSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                         const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0.0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

}  // namespace cubeplan::widgets
