#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <stop_token>
#include <vector>

#include "planner/collision.hpp"

/// A collision-free geometric path between two poses, found by OMPL's RRT* (Karaman &
/// Frazzoli) with the planner's collision interface as validity checker. It seeds the
/// cross-entropy mixture (planning.hpp, PlanningProblem::seeding) where the obstacles
/// leave only narrow passages that broad sampling rarely hits.
///
/// Determinism: the result is a function of the arguments alone. OMPL's own generators
/// are seeded from one process-wide sequence (ompl::RNG::setSeed is global, takes effect
/// only before the first generator exists, and every planner made later draws the next
/// seeds of that sequence), so they are not used for anything that shapes the result:
/// every state RRT* samples comes from a sampler of ours seeded with `options.seed`
/// (std::mt19937_64 and the transforms of gaussian_mixture.hpp), which also does the goal
/// biasing (RRT*'s own goal bias, drawn from its private generator, is set to 0); the
/// nearest-neighbour structure (GNAT) is exact, so its randomised pivots change its
/// layout, not the neighbours it returns; the budget counts iterations, never time; no
/// path simplifier runs (OMPL's shortcutting draws from its own generator). RRT* runs on
/// the calling thread. OMPL's console messages are switched off (once per process).
namespace cubeplan::planner {

struct GeometricSeedOptions {
  /// Workspace box sampled for positions, frame axes, m (lower < upper).
  Eigen::Vector3d lower = Eigen::Vector3d::Constant(-1.0);
  Eigen::Vector3d upper = Eigen::Vector3d::Constant(1.0);
  /// Distance to keep from every obstacle, m (≥ 0), as constraints.clearance.
  double clearance = 0.0;
  /// Extra distance beyond `clearance` that the path keeps where it can, m (≥ 0): room
  /// for the smooth trajectory's deviation from the path and for the optimizer's swept
  /// collision margin. Reduced (down to 0) where the start or the goal is closer.
  double margin = 0.03;
  int iterations = 1500;  ///< RRT* iterations (the budget), ≥ 1
  std::uint64_t seed = 1;
  /// Probability that a sample is the goal state (goal bias).
  double goalBias = 0.05;
};

struct GeometricPath {
  std::vector<Eigen::Vector3d> positions;  ///< start … goal, frame axes, m
  std::vector<Eigen::Matrix3d> attitudes;  ///< body → frame, one per position
  /// The path's length in the planner's metric: Σ (‖Δx‖ + r·Δθ) per edge, r the bounding
  /// radius, an upper bound on the distance any vehicle point travels along it.
  double length = 0.0;
};

/// RRT* over SE(3) from (startR, startX) to (goalR, goalX): positions in the box, any
/// attitude, the vehicle box checked at each pose. A pose is valid when the vehicle grown by
/// clearance + margin' + e/2 there touches no obstacle, where e is the spacing of the checks along
/// each edge (1 cm) and margin' is options.margin, or less where the start or the goal needs it
/// (0.9 of what they have to spare): every vehicle point moves at most e/2 between a pose on an
/// edge and the nearest checked one (the metric bounds point travel), so a returned path keeps
/// `clearance` along its whole length, edges included. Returns nothing when RRT* found no exact
/// solution within the budget, when the start or the goal is not valid in that sense, or
/// when `stop` was requested. Throws InvalidInput naming "planner.seeding_iterations" or
/// "planner.seeding" for bad options.
std::optional<GeometricPath> planGeometricPath(
    const CollisionQuery& world, const Eigen::Matrix3d& startR, const Eigen::Vector3d& startX,
    const Eigen::Matrix3d& goalR, const Eigen::Vector3d& goalX, const GeometricSeedOptions& options,
    std::stop_token stop = {});

}  // namespace cubeplan::planner
