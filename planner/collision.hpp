#pragma once

#include <Eigen/Core>

namespace cubeplan::planner {

/// What the planner needs to know about obstacles. `scene/` implements it with FCL.
///
/// Contract: implementations are immutable after construction and every method is
/// safe to call concurrently from several threads (the optimizer evaluates samples
/// in parallel).
class CollisionQuery {
 public:
  virtual ~CollisionQuery() = default;

  /// Signed clearance, m, between the vehicle at pose (R, x) (R body→frame) and the
  /// nearest obstacle: the separation distance when apart, minus the penetration depth
  /// (or a negative number) when they intersect. +infinity when there are no obstacles.
  virtual double clearance(const Eigen::Matrix3d& R, const Eigen::Vector3d& x) const = 0;

  /// True when the vehicle grown by `margin` (m, ≥ 0) on every side at pose (R, x)
  /// touches an obstacle. Much cheaper than clearance(): a boolean overlap test.
  virtual bool intersects(const Eigen::Matrix3d& R, const Eigen::Vector3d& x,
                          double margin) const = 0;

  /// The least margin m ∈ [0, cap] at which intersects(R, x, m) holds, or cap when it does
  /// not hold at cap (cap ≥ 0): how much the vehicle box at (R, x) can grow before it
  /// touches an obstacle. 0 when it intersects as it is. By default a bisection on
  /// intersects() to 10⁻⁷ m (at most 30 queries); implementations with a closed form
  /// override it. Throws like intersects().
  virtual double contactMargin(const Eigen::Matrix3d& R, const Eigen::Vector3d& x,
                               double cap) const;

  /// Radius of a sphere about the body origin that contains the vehicle, m. Bounds the
  /// speed of any vehicle point by ‖ẋ‖ + ‖ω‖·boundingRadius().
  virtual double boundingRadius() const = 0;

  /// How far a vehicle point can be from the body origin as far as rotation matters for
  /// the collision sweep, m: a point moves at most ‖ẋ‖ + ‖ω‖·rotationRadius(). The
  /// bounding radius by default; 0 for a shape that does not turn with the vehicle (the
  /// air table's puck footprint).
  virtual double rotationRadius() const { return boundingRadius(); }
};

}  // namespace cubeplan::planner
