#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "scene/mesh.hpp"
#include "scene/scenario.hpp"

/// Obstacle outlines for the path plots (Qt-free geometry): what an obstacle looks like in
/// a plane spanned by two frame axes.
namespace cubeplan::widgets {

/// A 2-D polyline in plot coordinates (horizontal, vertical), m.
using Polyline2 = std::vector<Eigen::Vector2d>;

/// Convex hull of `points`, counter-clockwise, closed (the first point repeated last).
/// Fewer than three distinct points give those points.
Polyline2 convexHull(std::vector<Eigen::Vector2d> points);

/// The section of a triangle mesh (vertices already in frame coordinates) by the plane
/// coordinate[depthAxis] = depth, as polylines in (horizontal, vertical) coordinates.
/// Segments are chained through shared mesh edges; a closed loop repeats its first point.
/// A vertex exactly on the plane counts as above it, so every crossing is a proper one.
std::vector<Polyline2> meshSection(const scene::TriangleMesh& mesh, int horizontal, int vertical,
                                   int depthAxis, double depth);

struct ObstacleOutline {
  std::string name;
  /// true: the section through the plane at `depth` (meshes); false: the outline of the
  /// obstacle's orthogonal projection (its shadow; boxes and spheres, exact).
  bool section = false;
  double depth = 0.0;
  std::vector<Polyline2> polylines;  ///< empty only when the mesh could not be read
  /// Meshes: the plane through `depth` misses the body, so `polylines` is the outline of
  /// its projection instead (the convex hull of its projected vertices; section false).
  bool sectionMissed = false;
  std::string problem;  ///< non-empty when the mesh could not be read (no outline)
};

/// The outline of `obstacle` in the plane of the frame axes (horizontal, vertical), the
/// third axis being the depth: boxes as the convex hull of their projected corners,
/// spheres as circles (72 segments), meshes (imported from meshResolved at `scale`) as
/// their section by the plane through `depth`, or, when that plane misses the body, the
/// outline of its projection (sectionMissed). A mesh that cannot be read gives no
/// polylines and the importer's message in `problem`.
ObstacleOutline obstacleOutline(const scene::ObstacleSpec& obstacle, int horizontal, int vertical,
                                double depth);

}  // namespace cubeplan::widgets
