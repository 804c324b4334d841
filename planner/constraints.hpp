#pragma once

#include "planner/collision.hpp"
#include "planner/inversion.hpp"
#include "planner/metrics.hpp"
#include "planner/problem.hpp"

/// The one constraint scorer of every planning method (spline, burn–coast, planar): the
/// pointwise bounds (rate, speed, field-of-view and sun keep-out cones), the thrust,
/// torque and allocation bounds from the metrics, the bounds on the accelerations any
/// admissible control produces, and the swept collision check with its guarantee. A
/// sample's violation is, for each kind of constraint, the fraction of the points that
/// break it plus, for the pointwise ones, the worst relative excess; a collision adds the
/// fraction of colliding points plus 1. Zero means feasible. The optimizer ranks samples
/// by it (cross_entropy.hpp, ranksBefore).
namespace cubeplan::planner {

/// Bounds on the linear and angular acceleration any admissible control can produce.
struct AccelerationBounds {
  double linear = 0.0;   ///< m/s² from the thrusters (Σ u_max / mass)
  double angular = 0.0;  ///< rad/s² from thrusters and ACS, plus the gyroscopic term
};

/// Σ u_max/m; (Σ ‖p × d‖ u_max + √3 τ_ACS + J_max ω_max²) / J_min.
AccelerationBounds accelerationBounds(const Vehicle& vehicle, const ThrusterLayout& layout,
                                      double maxRate);

/// Samples per block of countCollisions' first tests.
inline constexpr int kCollisionBlock = 2;

/// Conservative collision check of a sampled trajectory (the paper samples every h with
/// PQP; here the gaps between samples are covered too). Between samples, every vehicle
/// point stays within δ_k = (h/2)(‖v_k‖ + ‖ω_k‖r) + (h²/8)(a_max + ω̇_max r) of its
/// position at the nearest sample, where r is the world's rotationRadius() and a_max,
/// ω̇_max bound the accelerations the layout can produce (its thrust and torque bounds
/// plus the external force). So when the vehicle grown by clearance + δ_k at every sample
/// touches nothing, the motion keeps at least `clearance` from every obstacle for all t,
/// provided the controls stay within the layout's bounds (which feasibility requires).
/// Coarse-to-fine: a block of samples is first tested as one pose grown by the block's
/// sweep, and split only when that test hits. Returns the number of intersecting samples.
/// The first blocks are the pairs of samples [0, 1], [2, 3], … (kCollisionBlock), each
/// tested at its first sample.
int countCollisions(const CollisionQuery& world, const SampledTrajectory& trajectory,
                    double clearance, double maxLinearAcceleration, double maxAngularAcceleration);

/// Counts and worst relative excesses of the pointwise constraints over a set of states.
struct ConstraintTally {
  int rate = 0, speed = 0, cone = 0;  ///< points breaking the bound (cones: both counted)
  double rateExcess = 0.0;            ///< max ‖ω‖/ω_max − 1 over those points
  double speedExcess = 0.0;           ///< max ‖ẋ‖/v_max − 1
  double coneExcess = 0.0;            ///< max of cos β − axisᵀR sensor (and its mirror)
};

class ConstraintScorer {
 public:
  /// Known: every state carries the vehicle's attitude. Unknown (burn–coast's impulsive
  /// model, where the attitude is known only at the burns): the cones are not checked and
  /// the vehicle is bounded by its sphere for collisions (the box grown by the bounding
  /// radius minus its smallest half-size, no rotation in the sweep).
  enum class Attitude { Known, Unknown };

  /// The bounds of `problem`: its constraints, the rate bound min(constraints.maxRate,
  /// layout.maxRate()), the acceleration bounds of its vehicle and layout, its
  /// environment and obstacles. Keeps a reference to `problem`.
  explicit ConstraintScorer(const PlanningProblem& problem, Attitude attitude = Attitude::Known);

  double maxRate() const { return maxRate_; }
  const AccelerationBounds& acceleration() const { return accel_; }

  /// Adds one state to the tally: ‖ω‖ > ω_max, ‖ẋ‖ > v_max, and with a known attitude
  /// axisᵀ R sensor < cos β (field of view) and > cos β (keep-out).
  void add(const State& state, ConstraintTally& tally) const;
  template <typename Points>
  void addAll(const Points& points, ConstraintTally& tally) const {
    for (const TrajectoryPoint& p : points) {
      add(p.state, tally);
    }
  }

  /// The tally's share of the violation over n points: the fractions of points breaking
  /// each bound plus the worst excess of each kind.
  static double violation(const ConstraintTally& tally, double n);
  /// The bound checks of the metrics over n points: (allocation failures, thrust and
  /// torque violations, singular samples) / n.
  static double violation(const Metrics& metrics, double n);
  /// A collision's share: hits / n, plus 1 when there is any.
  static double collisionViolation(int hits, double n) { return hits / n + (hits > 0 ? 1.0 : 0.0); }

  /// a_max of the sweep for a trajectory starting at `front` whose largest speed is
  /// `peakSpeed`: the thrusters' bound plus the external force's (twice ‖f_ext‖/m at
  /// `front` for the orbital and gravity models; ‖tilt‖ + c·peakSpeed for "none") plus
  /// 10⁻⁶ m/s² of slack for rounding.
  double sweepAcceleration(const State& front, double peakSpeed) const;

  /// The swept collision check (countCollisions) of `trajectory` against the problem's
  /// obstacles (0 without any) at clearance = constraints.clearance, with a_max =
  /// `maxLinearAcceleration` (sweepAcceleration of the plan's first state) and ω̇_max from
  /// acceleration() (for an unknown attitude: the sphere, ω̇_max = 0).
  int collisions(const SampledTrajectory& trajectory, double maxLinearAcceleration) const;

  /// The swept check's test of one control sample `p` whose neighbours on the grid are
  /// at most 2·halfGap away: the vehicle box at p grown by the clearance plus the sweep
  /// over halfGap (countCollisions). With halfGap the control step's half, a_max at most
  /// the plan's and p at an even index of the grid, true means collisions() counts a hit
  /// there: its pair of samples starting at p is tested at p with a larger growth, and
  /// then p itself with this one. Requires an obstacle world.
  bool sampleCollides(const TrajectoryPoint& p, double halfGap, double maxLinearAcceleration) const;
  /// How much more than sampleCollides' growth the box at p can grow before it touches an
  /// obstacle, capped at `cap` (CollisionQuery::contactMargin less that growth): negative
  /// where sampleCollides holds. The local descent keeps it from falling below zero.
  double sampleMargin(const TrajectoryPoint& p, double halfGap, double maxLinearAcceleration,
                      double cap) const;

 private:
  // The growth sampleCollides tests: clearance, the sphere's margin and the sweep.
  double sampleGrowth(const TrajectoryPoint& p, double halfGap, double maxLinearAcceleration) const;

  const PlanningProblem& problem_;
  Attitude attitude_;
  double maxRate_;
  AccelerationBounds accel_;
  double sphereMargin_ = 0.0;
};

}  // namespace cubeplan::planner
