#pragma once

#include <Eigen/Core>
#include <stop_token>
#include <vector>

#include "planner/cross_entropy.hpp"
#include "planner/problem.hpp"

/// Planning (§V): cross-entropy optimisation of the waypoints, each sample z (see
/// WaypointChart) mapped to exact controls by the trajectory generator and scored by its
/// cost; samples that violate a constraint are discarded by the optimizer. A free horizon
/// T is optimised in alternation with the waypoints (see plan()). The problem and result
/// types are in problem.hpp.
namespace cubeplan::planner {

/// The optimizer's coordinates of the spline methods' waypoints: z = (x_i, δ_i), i = 1..m,
/// z ∈ R^{6m}. δ_i ∈ R³ is waypoint i's attitude in the tangent space of SO(3) at a
/// reference attitude R̄_i: R_i = R̄_i exp(δ_i) (Plus) and δ_i = log(R̄_iᵀ R_i) (Minus).
/// Every z is a set of rotations, so samples need no repair (no normalisation, no
/// hemisphere). plan() takes the straight line's attitudes as the references: p_0 is
/// centred at δ = 0, as far as it can be from the chart's cut locus |δ| = π.
/// Immutable; safe to share between threads.
class WaypointChart {
 public:
  /// Throws InvalidInput naming "waypoint_chart" when a reference is not a rotation.
  explicit WaypointChart(std::vector<Eigen::Matrix3d> references);

  /// Coordinates per waypoint: x_i (3), then δ_i (3).
  static constexpr int kCoordinates = 6;

  int waypoints() const { return static_cast<int>(references_.size()); }
  int dimension() const { return kCoordinates * waypoints(); }
  const std::vector<Eigen::Matrix3d>& references() const { return references_; }

  /// z (of dimension()) to positions (3 × m) and rotations (m).
  void decode(const Eigen::VectorXd& z, Eigen::Matrix3Xd& positions,
              std::vector<Eigen::Matrix3d>& attitudes) const;
  /// The inverse of decode() (attitudes within π of their references; at π, one of the
  /// two tangent vectors).
  Eigen::VectorXd encode(const Eigen::Matrix3Xd& positions,
                         const std::vector<Eigen::Matrix3d>& attitudes) const;

 private:
  std::vector<Eigen::Matrix3d> references_;
};

/// The waypoint positions (3 × m) of a sample z of plan(problem, …)'s optimizer, whatever
/// the method: the first three of each waypoint's coordinates (6 for the spline methods,
/// 3 for burn–coast, (x, y, θ) on the air table with z at the start's height).
Eigen::Matrix3Xd samplePositions(const PlanningProblem& problem, const Eigen::VectorXd& z);

/// One optimizer iteration as geometry, copied out of the observer call (safe to keep and
/// to hand to another thread): each sample's path as the polyline start → waypoints →
/// goal, which samples formed the elite set, and the best path so far.
struct IterationPaths {
  CrossEntropyStatistics statistics;
  std::vector<Eigen::Matrix3Xd> samples;  ///< 3 × (m + 2) each, frame axes, m
  std::vector<char> elite;                ///< elite[i]: samples[i] is in the elite set
  std::vector<char> feasible;             ///< feasible[i]: samples[i] met every constraint
  Eigen::Matrix3Xd best;                  ///< best sample so far (any-time)
};

/// Copies `iteration` (of plan(problem, ...)'s observer) into IterationPaths.
IterationPaths iterationPaths(const PlanningProblem& problem,
                              const CrossEntropyIteration& iteration);

/// Checks the problem (InvalidInput naming the field, including a start or goal pose that
/// intersects an obstacle) and runs the optimizer. `observer` sees every iteration;
/// `stop` cancels within one sample's time and returns the best plan so far.
///
/// Free horizon: block-coordinate descent in up to three stages that share the iteration
/// limit. A stage runs the optimizer over the waypoints at a fixed T (the first at the
/// guess, each later one warm-started from the previous stage's final distribution),
/// then a line search over the grid of whole control steps in [min, max] finds the best
/// T for that stage's best waypoints, which the next stage uses. The observer and
/// Plan::iterations see the stages as one run (iterations numbered on, time and best cost
/// so far carried over; the samples are waypoints only). The result is the best
/// (waypoints, T) pair found, at least as good as every stage's best; it is a function
/// of the problem and the seed alone (docs/engine.md, Planning).
///
/// Layouts that are neither SingleAxis nor FullyActuated are planned by planBurnCoast
/// (fixed horizon only).
Plan plan(const PlanningProblem& problem, const CrossEntropyOptimizer::Observer& observer = {},
          std::stop_token stop = {});

}  // namespace cubeplan::planner
