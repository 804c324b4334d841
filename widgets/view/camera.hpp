#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <vector>

namespace cubeplan::widgets {

/// The standard views of the scene view (frame axes: x along-track, y cross-track,
/// z radial):
/// - Top: looking down −z (x to the right, y up the screen);
/// - Front: looking along +y (x to the right, z up);
/// - Side: looking along −x (y to the right, z up);
/// - Iso: from (+x, −y, +z), azimuth −50°, elevation 30° (the default).
enum class StandardView { Top, Front, Side, Iso };

/// "Top", "Front", "Side", "Iso".
const char* toString(StandardView view);

/// A ray in frame coordinates; `direction` is unit.
struct Ray {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();
  Eigen::Vector3d at(double s) const { return origin + s * direction; }
};

/// A perspective camera orbiting a target point, z up. Pixel coordinates have their
/// origin at the top-left corner of a viewport of width × height pixels.
class OrbitCamera {
 public:
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  double distance = 3.0;     ///< eye to target, m
  double azimuth = 0.0;      ///< rad, about frame z from +x
  double elevation = 0.0;    ///< rad, in [−π/2, π/2]
  double fovY = 0.61;        ///< vertical field of view, rad (35°)
  double sceneRadius = 1.0;  ///< scales the clipping planes and the zoom limits, m

  OrbitCamera();

  /// Unit vectors of the camera in frame axes: towards the eye, screen right, screen up.
  Eigen::Vector3d back() const;
  Eigen::Vector3d right() const;
  Eigen::Vector3d up() const;
  Eigen::Vector3d eye() const { return target + distance * back(); }

  double nearPlane() const;
  double farPlane() const;
  Eigen::Matrix4d view() const;
  Eigen::Matrix4d projection(double aspect) const;
  Eigen::Matrix4d viewProjection(double aspect) const { return projection(aspect) * view(); }

  /// Pixel position of p in a width × height viewport; empty when p is behind the eye.
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p, double width,
                                         double height) const;
  /// The ray from the eye through pixel (px, py).
  Ray ray(double px, double py, double width, double height) const;
  /// Frame length of one pixel at distance `depth` in front of the eye.
  double metresPerPixel(double depth, double height) const;

  void orbit(double dAzimuth, double dElevation);
  /// Moves the target by (dx, dy) pixels of the view plane through the target.
  void pan(double dx, double dy, double height);
  /// Multiplies the distance by `factor` (< 1: closer), keeping `anchor` (a frame point)
  /// where it is on the screen.
  void zoom(double factor, const Eigen::Vector3d& anchor);
  void setStandardView(StandardView view);
  /// Keeps the direction of view and moves target and distance so that every point
  /// projects inside the central `fill` fraction of a viewport with this aspect ratio.
  void fit(const std::vector<Eigen::Vector3d>& points, double aspect, double fill = 0.86);
};

}  // namespace cubeplan::widgets
