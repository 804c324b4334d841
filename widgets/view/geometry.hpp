#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <optional>
#include <vector>

#include "scene/mesh.hpp"
#include "widgets/view/camera.hpp"

/// CPU-side geometry of the scene view: triangle meshes ready for upload (unit shapes
/// and imported obstacle meshes), batches of coloured lines, and ray casts for picking.
namespace cubeplan::widgets {

/// Non-indexed triangles: per vertex x, y, z, nx, ny, nz (floats), three per triangle.
struct MeshData {
  std::vector<float> vertices;
  Eigen::AlignedBox3d bounds;  ///< of the positions

  int vertexCount() const { return static_cast<int>(vertices.size() / 6); }
  int triangleCount() const { return vertexCount() / 3; }
  Eigen::Vector3f position(int vertex) const {
    return Eigen::Vector3f(vertices[6 * vertex], vertices[6 * vertex + 1],
                           vertices[6 * vertex + 2]);
  }
  void addVertex(const Eigen::Vector3d& p, const Eigen::Vector3d& n);
  /// One flat-shaded triangle (normal from the winding, counter-clockwise = front).
  void addFlatTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                       const Eigen::Vector3d& c);
};

/// Unit shapes (all centred on the origin unless said):
/// a cube of edge 1; a sphere of radius 1; a cone with its apex at the origin, axis +z,
/// base circle of radius 1 at z = 1 (no base cap); a cylinder of radius 1 from z = 0 to
/// z = 1 (capped); a torus around z of major radius 1 and tube radius `tube`.
std::shared_ptr<const MeshData> makeUnitCube();
std::shared_ptr<const MeshData> makeUnitSphere(int slices = 40, int stacks = 20);
std::shared_ptr<const MeshData> makeUnitCone(int slices = 40);
std::shared_ptr<const MeshData> makeUnitCylinder(int slices = 24);
std::shared_ptr<const MeshData> makeTorus(double tube, int segments = 72, int sides = 10);
/// An imported mesh, flat shaded (metres, obstacle axes).
std::shared_ptr<const MeshData> makeMesh(const scene::TriangleMesh& mesh);

/// Line segments, each with its own colour and width (pixels): per vertex x, y, z, r, g,
/// b, a, width (floats), two vertices per segment.
struct LineData {
  std::vector<float> vertices;

  int vertexCount() const { return static_cast<int>(vertices.size() / 8); }
  void reserveSegments(std::size_t n) { vertices.reserve(vertices.size() + 16 * n); }
  void addSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector4f& colour,
                  float width);
  void addSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                  const Eigen::Vector4f& colourA, const Eigen::Vector4f& colourB, float width);
  /// The columns of `points` joined in order.
  void addPolyline(const Eigen::Matrix3Xd& points, const Eigen::Vector4f& colour, float width);
};

/// Rotation taking +z onto the unit vector `d`.
Eigen::Matrix3d rotationFromZ(const Eigen::Vector3d& d);

/// The 8 corners of a box of full extents `size` at `pose`.
std::array<Eigen::Vector3d, 8> boxCorners(const Eigen::Isometry3d& pose,
                                          const Eigen::Vector3d& size);
/// The 8 corners of `box` (local coordinates) at `pose`.
std::array<Eigen::Vector3d, 8> boxCorners(const Eigen::Isometry3d& pose,
                                          const Eigen::AlignedBox3d& box);

/// Ray parameters s ≥ 0 of the first hit, or nothing.
std::optional<double> intersectBox(const Ray& ray, const Eigen::Isometry3d& pose,
                                   const Eigen::Vector3d& size);
std::optional<double> intersectSphere(const Ray& ray, const Eigen::Vector3d& centre, double radius);
std::optional<double> intersectMesh(const Ray& ray, const Eigen::Isometry3d& pose,
                                    const MeshData& mesh);

/// Distance from point p to the segment ab (2-D, pixels).
double distanceToSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                         const Eigen::Vector2d& b);

}  // namespace cubeplan::widgets
