#pragma once

#include <Eigen/Core>
#include <functional>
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
/// fcl::collide / fcl::distance on the shared, read-only obstacle geometries).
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
  /// world-AABB reject, then one boolean fcl::collide (no contacts), then for closed
  /// meshes the inside test of the vehicle centre. Since the grown box contains every
  /// point within `margin` of the vehicle, false implies clearance > margin.
  bool intersects(const Eigen::Matrix3d& R, const Eigen::Vector3d& x, double margin) const override;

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

/// One sample of a trajectory: time t (s), attitude R (body→world), position x (m),
/// velocity v = ẋ (m/s, world frame) and body angular velocity w (rad/s).
struct PoseSample {
  double t;
  Eigen::Matrix3d R;
  Eigen::Vector3d x;
  Eigen::Vector3d v;
  Eigen::Vector3d w;
};

struct SweepResult {
  bool clear;
  /// NaN when clear. Otherwise the earliest time up to which clearance > margin could
  /// be certified: the true first contact is not earlier than this (conservative).
  double firstContactTime;
  int queries;  ///< collision queries made (intersects + clearance calls)
  /// When not clear: true if a pose with clearance ≤ margin was actually found (at a
  /// sample or a refined time); false if contact could only not be ruled out.
  bool contactConfirmed = false;
};

struct SweepOptions {
  /// Rigorous bound on the speed of every vehicle point over the whole trajectory, m/s
  /// (e.g. max ‖v‖ + max ‖ω‖·boundingRadius()). NaN: use the sample-based bound below.
  double maxPointSpeed = std::numeric_limits<double>::quiet_NaN();
  /// Without maxPointSpeed, the point-speed bound on [t_k, t_{k+1}] is
  /// speedSafetyFactor · max over both samples of (‖v‖ + ‖w‖·boundingRadius()). ≥ 1.
  double speedSafetyFactor = 1.25;
  /// The true trajectory at any time in [t_0, t_{n-1}]; when set, intervals that the
  /// samples cannot certify are bisected with poses from it before contact is declared.
  /// When empty, such an interval is reported as a (non-confirmed) contact.
  std::function<PoseSample(double)> trajectory;
  /// Maximum bisection depth per sample interval (time resolution Δt / 2^depth).
  int maxRefineDepth = 16;
  /// Maximum number of trajectory evaluations per call. A path that slides along an
  /// obstacle with clearance ≈ margin cannot be certified by any finite sampling; the
  /// budget bounds the work and such a path is reported as a non-confirmed contact.
  int maxTrajectoryEvaluations = 2000;
};

/// Checks a trajectory given by time-ordered samples for clearance > `margin` at ALL
/// times in [t_0, t_{n-1}], not only at the samples.
///
/// Assumption: on [t_k, t_{k+1}] every vehicle point moves with speed ≤ V_k, where
/// V_k = options.maxPointSpeed when given (rigorous), else speedSafetyFactor ·
/// max_{j=k,k+1} (‖v_j‖ + ‖w_j‖·q.boundingRadius()) — valid when the samples are dense
/// enough that point speeds vary by less than (speedSafetyFactor − 1) of their value
/// inside an interval. (‖v‖ + ‖ω‖·r bounds the point speed ‖v + R(ω × p)‖, ‖p‖ ≤ r.)
///
/// Guarantee: for t in [t_k, t_{k+1}] every vehicle point is within
/// s_k = V_k·(t_{k+1} − t_k)/2 of its position at the nearer sample. Each sample j gets
/// ONE boolean query intersects(R_j, x_j, margin + max(s_{j−1}, s_j)); when it is false
/// for both ends of an interval, clearance > margin on the whole interval (a body whose
/// points each move ≤ s cannot get closer than clearance − s). That is the common case:
/// exactly one query per sample. Where a sample fails, its exact clearance c_j is
/// computed, certifying |t − t_j| ≤ (c_j − margin)/V_k; an interval not covered by the
/// certified windows of its ends is bisected using options.trajectory (same rule,
/// recursively) and otherwise reported as contact at the start of the uncovered gap.
/// result.clear == true therefore proves clearance > margin at every time under the
/// assumption above.
///
/// Throws planner::InvalidInput for non-finite data, times not strictly increasing,
/// margin < 0, speedSafetyFactor < 1, or a maxPointSpeed below a sample's point speed.
SweepResult checkSweep(const planner::CollisionQuery& q, const std::vector<PoseSample>& samples,
                       double margin, const SweepOptions& options);
SweepResult checkSweep(const planner::CollisionQuery& q, const std::vector<PoseSample>& samples,
                       double margin);

}  // namespace cubeplan::scene
