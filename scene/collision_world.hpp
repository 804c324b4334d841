#pragma once

#include <Eigen/Core>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "planner/collision.hpp"
#include "scene/mesh.hpp"

/// The obstacle world seen by the planner, implemented with FCL 0.7.
namespace cubeplan::scene {

/// Static obstacles (boxes, spheres, triangle meshes) and a box-shaped vehicle.
///
/// Life cycle: construct, add all obstacles, then query. The add* methods must not run
/// concurrently with anything else on the same object; once the last one has returned,
/// all const methods are safe to call concurrently from any number of threads (the
/// object is never mutated by a query: each query builds its vehicle geometry and
/// transforms on the stack and calls FCL's geometry-plus-transform overloads of
/// fcl::collide / fcl::distance on the shared, read-only obstacle geometries, or the
/// box–box tests of its own, which touch only their arguments).
///
/// Obstacle poses: `position` is the obstacle origin in the world frame, `rotation` maps
/// obstacle axes to world axes. The vehicle pose (R, x) of the queries maps body to world.
///
/// Meshes: a mesh whose every edge is shared by two or more triangles (closed) is a solid:
/// a vehicle entirely inside it intersects it and has negative clearance. An open mesh is
/// a surface only (a vehicle inside a cavity is not detected).
class CollisionWorld final : public planner::CollisionQuery {
 public:
  /// `vehicleSize`: full extents of the vehicle box (body axes, centred on the body
  /// origin), m, finite and > 0. Throws planner::InvalidInput otherwise.
  explicit CollisionWorld(const Eigen::Vector3d& vehicleSize);
  ~CollisionWorld() override;
  CollisionWorld(CollisionWorld&&) noexcept;
  CollisionWorld& operator=(CollisionWorld&&) noexcept;
  CollisionWorld(const CollisionWorld&) = delete;
  CollisionWorld& operator=(const CollisionWorld&) = delete;

  /// Obstacle names must be non-empty and unique. Sizes are full extents. Rotations must
  /// be proper rotation matrices (entries of RᵀR − I at most 1e-6, det > 0). All throw
  /// planner::InvalidInput on bad input.
  void addBox(const std::string& name, const Eigen::Vector3d& size, const Eigen::Vector3d& position,
              const Eigen::Matrix3d& rotation = Eigen::Matrix3d::Identity());
  void addSphere(const std::string& name, double radius, const Eigen::Vector3d& position);
  /// The mesh is copied into an FCL BVHModel<OBBRSS> (and a private ray/point BVH used
  /// for the inside test of closed meshes).
  void addMesh(const std::string& name, const TriangleMesh& mesh, const Eigen::Vector3d& position,
               const Eigen::Matrix3d& rotation = Eigen::Matrix3d::Identity());

  /// Signed clearance (see CollisionQuery). Per obstacle:
  /// - box, sphere: closed forms, exact to rounding both apart and overlapping (box–box:
  ///   vertex–box and edge–edge distances, depth by the 15 separating axes). FCL 0.7's
  ///   GJK distance is not used for them: it can overestimate (measured +0.35 m at 2 m
  ///   for two axis-aligned boxes with libccd, +1e-4 m box–sphere with signed distance);
  /// - mesh, apart: FCL box–mesh distance (BVHModel<OBBRSS>, libccd box–triangle GJK;
  ///   measured within 6e-6 m of an exact brute-force reference);
  /// - mesh, vehicle crossing the surface with its centre outside: −max over the
  ///   triangles FCL reports as intersected of (h − |s|), s = signed distance of the
  ///   centre from the triangle's plane, h = half-width of the box along its normal. An
  ///   estimate in [−boundingRadius(), 0], exact for a box poking through one large face
  ///   (FCL's own contact depths, from libccd MPR, were measured up to 10× too deep);
  /// - closed mesh, vehicle centre inside: −(d + h), d = distance from the centre to the
  ///   surface, h = half-width of the box along the direction to the nearest surface
  ///   point. An estimate: never shallower than the true depth for a convex obstacle,
  ///   exact when the nearest face is also the cheapest exit, continuous with the
  ///   previous case when the centre crosses a large face.
  /// Mesh estimates are negative whenever the vehicle intersects the mesh, and grow in
  /// magnitude with the depth of the centre; the positive branch is exact.
  /// Obstacles whose bounding sphere proves them farther than the best so far are
  /// skipped. +infinity with no obstacles. Throws planner::InvalidInput for a
  /// non-finite pose or a matrix that is not a rotation.
  double clearance(const Eigen::Matrix3d& R, const Eigen::Vector3d& x) const override;

  /// True when the vehicle box grown by `margin` on each side (full extents
  /// size + 2·margin) touches an obstacle. Per obstacle: bounding-sphere reject, then
  /// world-AABB reject, then for a box the 15-axis separating-axis test (our own: about
  /// a ninth of FCL's box–box query, which the planner's screens and swept checks call
  /// tens of thousands of times a plan), for spheres and meshes one boolean fcl::collide
  /// (no contacts), then for closed meshes the inside test of the vehicle centre. Since
  /// the grown box contains every point within `margin` of the vehicle, false implies
  /// clearance > margin.
  bool intersects(const Eigen::Matrix3d& R, const Eigen::Vector3d& x, double margin) const override;

  /// The least margin at which intersects() holds, capped at `cap` (CollisionQuery): for
  /// boxes in closed form (the separating-axis test's own inequalities, solved for the
  /// margin), for spheres and meshes by the interface's bisection. Throws like
  /// intersects() (and InvalidInput naming "cap" when cap < 0 or not finite).
  double contactMargin(const Eigen::Matrix3d& R, const Eigen::Vector3d& x,
                       double cap) const override;

  /// Half the diagonal of the vehicle box.
  double boundingRadius() const override;

  struct Nearest {
    std::string name;  ///< empty when there are no obstacles
    double clearance = std::numeric_limits<double>::infinity();  ///< signed, as clearance()
  };
  /// The obstacle with the smallest signed clearance, for reports.
  Nearest nearestObstacle(const Eigen::Matrix3d& R, const Eigen::Vector3d& x) const;

  const Eigen::Vector3d& vehicleSize() const;
  std::size_t obstacleCount() const;
  std::vector<std::string> obstacleNames() const;  ///< in insertion order

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cubeplan::scene
