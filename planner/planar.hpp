#pragma once

#include <Eigen/Core>
#include <memory>
#include <stop_token>
#include <string>
#include <vector>

#include "planner/collision.hpp"
#include "planner/cross_entropy.hpp"
#include "planner/problem.hpp"
#include "planner/spline.hpp"

/// Planar planning for the air table (PlanningProblem::planar): the vehicle moves in the
/// plane z = z₀ of its start, with pose (x, y, θ), θ the rotation about the frame z axis
/// (R = R_z(θ)), controlled by in-plane fans (force f_x, f_y and torque τ_z: rank 3).
///
/// The method (our own, in the paper's frame): the cross-entropy optimizer samples planar
/// waypoints w_i = (x_i, y_i, θ_i), z ∈ R^{3m}. The curve q(t) = (x, y, θ)(t) is one C²
/// cubic spline in R³ (PositionSplineModel with Continuity::C2, knots at iT/(m+1)) from the
/// start (x₀, y₀, θ₀; ẋ₀, ẏ₀, ω₀) through the waypoints to the goal (θ_g taken on the
/// shortest turn from θ₀). Inversion in SE(2) is exact: with f_ext = m (tilt − c ẋ),
///   body force f = R_z(θ)ᵀ (m ẍ − f_ext),  torque τ_z = J_z θ̈  (ω ∥ e_z, so ω × Jω = 0),
/// allocated to the fans by ThrusterLayout::allocateInto (rows τ_x, τ_y, f_z zero).
/// A sample is feasible when every control sample is allocated within the fans' bounds
/// (0 ≤ u ≤ max; the minimum thrust is NOT a planning constraint: a smooth command passes
/// through it at every sign change of a pair, the fan then stays off for that moment and the
/// closed loop corrects it), ‖ω‖ and ‖ẋ‖ are within their bounds, the cones hold and the
/// puck's footprint keeps `constraints.clearance` from the table walls and every obstacle of
/// `problem.collision` (a PlanarWorld; any CollisionQuery works). Bounds, cones and the swept
/// collision check are the one scorer of every method (constraints.hpp); for a PlanarWorld
/// the sweep has no rotation term (the puck's footprint turns into itself). Cost: ∫ Σ u dt for
/// ThrustTorque and Fuel, T + λ·fuel for TimeFuel. Fixed horizon only.
namespace cubeplan::planner {

/// A 2-D obstacle seen from above: a circle (a puck) or a convex polygon (a box footprint).
struct PlanarShape {
  enum class Kind { Circle, Polygon };
  std::string name;
  Kind kind = Kind::Circle;
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  ///< circle centre, m
  double radius = 0.0;                               ///< circle radius, m
  std::vector<Eigen::Vector2d> vertices;             ///< polygon corners, counter-clockwise, convex
  /// The docking target: the chaser may press `dockTolerance` into it (it ends at contact).
  bool dock = false;
};

/// The air table from above: a rectangle whose walls keep the puck in, a circular puck
/// footprint of the vehicle (radius r about its centre of mass, so the attitude does not
/// matter), and 2-D obstacles. A CollisionQuery for the planner (every method is a few
/// dozen flops per obstacle; immutable, safe to call concurrently).
class PlanarWorld final : public CollisionQuery {
 public:
  static constexpr double kDockTolerance = 0.005;  ///< m, how far the puck may press the dock

  /// InvalidInput naming "air_table.size" (max ≤ min), "air_table.puck_radius" (≤ 0 or the
  /// puck does not fit), "obstacles[i]" (a radius ≤ 0, fewer than 3 vertices, not convex
  /// and counter-clockwise) or "air_table.dock_target" (more than one dock).
  PlanarWorld(Eigen::Vector2d tableMin, Eigen::Vector2d tableMax, double puckRadius,
              std::vector<PlanarShape> shapes);

  double clearance(const Eigen::Matrix3d& R, const Eigen::Vector3d& x) const override;
  bool intersects(const Eigen::Matrix3d& R, const Eigen::Vector3d& x, double margin) const override;
  double boundingRadius() const override { return radius_; }
  double rotationRadius() const override { return 0.0; }  ///< a disc turns into itself

  /// The planner's signed clearance of the puck centred at p (dock target eased by
  /// kDockTolerance).
  double clearance(const Eigen::Vector2d& p) const;
  bool intersects(const Eigen::Vector2d& p, double margin) const;
  /// True geometry, no tolerance: the wall clearance (inside > 0) and the clearance to
  /// shape i (the puck's edge to the shape, < 0 when overlapping).
  double wallClearance(const Eigen::Vector2d& p) const;
  double shapeClearance(std::size_t i, const Eigen::Vector2d& p) const;

  const Eigen::Vector2d& tableMin() const { return min_; }
  const Eigen::Vector2d& tableMax() const { return max_; }
  double puckRadius() const { return radius_; }
  const std::vector<PlanarShape>& shapes() const { return shapes_; }
  int dockIndex() const { return dock_; }  ///< −1 without a docking target

 private:
  Eigen::Vector2d min_, max_;
  double radius_;
  std::vector<PlanarShape> shapes_;
  std::vector<double> reach_;  // per shape: bounding-circle radius about its centre
  std::vector<Eigen::Vector2d> centre_;
  int dock_ = -1;
};

/// Throws InvalidInput naming `field` when the layout cannot produce every small in-plane
/// wrench (±τ_z, ±f_x, ±f_y with τ_x = τ_y = f_z = 0), listing what is missing.
void requirePlanarControl(const ThrusterLayout& layout, const std::string& field);

/// Throws InvalidInput naming the field of a start or goal that is not planar (R not a
/// rotation about z: "start.orientation", "goal.orientation"; a z velocity or x/y rate:
/// "start.velocity", "start.angular_velocity", "goal.velocity", "goal.angular_velocity"; a
/// goal off the start's plane: "goal.position"), a tilt with a z component
/// ("environment.tilt"), another environment than None ("environment.model"), a free
/// horizon ("horizon.free") or a layout without planar control ("vehicle.thrusters").
void validatePlanar(const PlanningProblem& problem);

/// θ of a rotation about z (atan2(R₁₀, R₀₀)).
double yawOf(const Eigen::Matrix3d& R);
Eigen::Matrix3d rotationZ(double theta);

/// A warm start for planPlanar: the initial mean (3m: x_i, y_i, θ_i) and standard
/// deviations of positions (m) and angles (rad).
struct PlanarWarmStart {
  Eigen::VectorXd mean;
  double positionSigma = 0.05;
  double angleSigma = 0.1;
};

/// The planar waypoints (x_i, y_i, θ_i) of `motion` at the knots of a horizon T starting at
/// time t0 of it (the previous plan shifted in time: knot i at t0 + iT/(m+1)), θ unwrapped
/// from the start θ₀ of the new plan. Times past its end use its final state.
Eigen::VectorXd shiftedWaypoints(const PlannedMotion& motion, double t0, double T, int m,
                                 double theta0);

/// Plans a planar problem (see above); the same contract as plan(). `warm` (optional)
/// replaces the straight-line initial distribution. The sample at the warm start's mean is
/// evaluated first and competes with the optimizer's samples (anytime: the result is never
/// worse than the warm start).
Plan planPlanar(const PlanningProblem& problem,
                const CrossEntropyOptimizer::Observer& observer = {}, std::stop_token stop = {},
                const PlanarWarmStart* warm = nullptr);

}  // namespace cubeplan::planner
