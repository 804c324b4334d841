#include "widgets/view/camera.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace cubeplan::widgets {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
}

const char* toString(StandardView view) {
  switch (view) {
    case StandardView::Top:
      return "Top";
    case StandardView::Front:
      return "Front";
    case StandardView::Side:
      return "Side";
    case StandardView::Iso:
      return "Iso";
  }
  return "Iso";
}

OrbitCamera::OrbitCamera() {
  setStandardView(StandardView::Iso);
}

Eigen::Vector3d OrbitCamera::back() const {
  const double ce = std::cos(elevation);
  return {ce * std::cos(azimuth), ce * std::sin(azimuth), std::sin(elevation)};
}

Eigen::Vector3d OrbitCamera::right() const {
  return {-std::sin(azimuth), std::cos(azimuth), 0.0};
}

Eigen::Vector3d OrbitCamera::up() const {
  return back().cross(right());
}

double OrbitCamera::nearPlane() const {
  return std::max(distance * 0.01, 1e-5);
}

double OrbitCamera::farPlane() const {
  return distance * 20.0 + sceneRadius * 8.0;
}

Eigen::Matrix4d OrbitCamera::view() const {
  const Eigen::Vector3d r = right(), u = up(), b = back(), e = eye();
  Eigen::Matrix4d v = Eigen::Matrix4d::Identity();
  v.block<1, 3>(0, 0) = r.transpose();
  v.block<1, 3>(1, 0) = u.transpose();
  v.block<1, 3>(2, 0) = b.transpose();
  v(0, 3) = -r.dot(e);
  v(1, 3) = -u.dot(e);
  v(2, 3) = -b.dot(e);
  return v;
}

Eigen::Matrix4d OrbitCamera::projection(double aspect) const {
  const double f = 1.0 / std::tan(fovY / 2.0);
  const double n = nearPlane(), fa = farPlane();
  Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
  p(0, 0) = f / std::max(aspect, 1e-6);
  p(1, 1) = f;
  p(2, 2) = (fa + n) / (n - fa);
  p(2, 3) = 2.0 * fa * n / (n - fa);
  p(3, 2) = -1.0;
  return p;
}

std::optional<Eigen::Vector2d> OrbitCamera::project(const Eigen::Vector3d& p, double width,
                                                    double height) const {
  const Eigen::Vector4d c = viewProjection(width / height) * p.homogeneous();
  if (c.w() <= 1e-12) {
    return std::nullopt;
  }
  const double x = c.x() / c.w(), y = c.y() / c.w();
  return Eigen::Vector2d((x + 1.0) * 0.5 * width, (1.0 - y) * 0.5 * height);
}

Ray OrbitCamera::ray(double px, double py, double width, double height) const {
  const double t = std::tan(fovY / 2.0);
  const double x = (2.0 * px / width - 1.0) * t * (width / height);
  const double y = (1.0 - 2.0 * py / height) * t;
  Ray r;
  r.origin = eye();
  r.direction = (-back() + x * right() + y * up()).normalized();
  return r;
}

double OrbitCamera::metresPerPixel(double depth, double height) const {
  return 2.0 * depth * std::tan(fovY / 2.0) / std::max(height, 1.0);
}

void OrbitCamera::orbit(double dAzimuth, double dElevation) {
  azimuth = std::remainder(azimuth + dAzimuth, 2.0 * std::numbers::pi);
  elevation = std::clamp(elevation + dElevation, -std::numbers::pi / 2, std::numbers::pi / 2);
}

void OrbitCamera::pan(double dx, double dy, double height) {
  const double s = metresPerPixel(distance, height);
  target += (-dx * s) * right() + (dy * s) * up();
}

void OrbitCamera::zoom(double factor, const Eigen::Vector3d& anchor) {
  const double radius = std::max(sceneRadius, 1e-3);
  const double d = std::clamp(distance * factor, radius * 1e-3, radius * 1e3);
  const double k = d / distance;
  // Keep the anchor's ray: move the target towards the anchor by the same factor.
  target = anchor + k * (target - anchor);
  distance = d;
}

void OrbitCamera::setStandardView(StandardView view) {
  switch (view) {
    case StandardView::Top:
      azimuth = -90.0 * kDeg;
      elevation = 90.0 * kDeg;
      break;
    case StandardView::Front:
      azimuth = -90.0 * kDeg;
      elevation = 0.0;
      break;
    case StandardView::Side:
      azimuth = 0.0;
      elevation = 0.0;
      break;
    case StandardView::Iso:
      azimuth = -50.0 * kDeg;
      elevation = 30.0 * kDeg;
      break;
  }
}

void OrbitCamera::fit(const std::vector<Eigen::Vector3d>& points, double aspect, double fill) {
  if (points.empty()) {
    return;
  }
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3d& p : points) {
    box.extend(p);
  }
  const double tanY = std::tan(fovY / 2.0) * fill;
  const double tanX = std::tan(fovY / 2.0) * aspect * fill;
  const Eigen::Vector3d r = right(), u = up(), b = back();
  target = box.center();
  // Two passes: find the distance for the box centre, then centre the projected extent
  // on the screen and find the distance again.
  for (int pass = 0; pass < 2; ++pass) {
    double d = 0.0;
    double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
    for (const Eigen::Vector3d& p : points) {
      const Eigen::Vector3d q = p - target;
      const double x = q.dot(r), y = q.dot(u), z = q.dot(b);
      d = std::max({d, z + std::abs(x) / tanX, z + std::abs(y) / tanY});
    }
    d = std::max(d, 1e-3);
    for (const Eigen::Vector3d& p : points) {
      const Eigen::Vector3d q = p - target;
      const double depth = d - q.dot(b);
      const double sx = q.dot(r) / depth, sy = q.dot(u) / depth;
      xmin = std::min(xmin, sx);
      xmax = std::max(xmax, sx);
      ymin = std::min(ymin, sy);
      ymax = std::max(ymax, sy);
    }
    distance = d;
    if (pass == 0) {
      // Shift the target in the view plane by the off-centre part of the extent.
      target += (0.5 * (xmin + xmax) * d) * r + (0.5 * (ymin + ymax) * d) * u;
    }
  }
  Eigen::Vector3d extent = box.sizes();
  sceneRadius = std::max(0.5 * extent.norm(), 1e-3);
}

}  // namespace cubeplan::widgets
