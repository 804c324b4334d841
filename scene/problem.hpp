#pragma once

#include <memory>
#include <string>
#include <vector>

#include "planner/planar.hpp"
#include "planner/planning.hpp"
#include "scene/collision_world.hpp"
#include "scene/scenario.hpp"

namespace cubeplan::scene {

/// A scenario turned into the engine's planning problem, with its collision world.
struct ScenarioProblem {
  planner::PlanningProblem problem;
  std::shared_ptr<const CollisionWorld> world;  ///< null when there are no obstacles
  /// Air table (scenario "air_table"): the 2-D world of walls and footprints, which is also
  /// problem.collision; `world` is then null.
  std::shared_ptr<const planner::PlanarWorld> planarWorld;
  std::vector<std::string> warnings;  ///< e.g. open meshes
};

/// Builds the planning problem: layout, environment, start and goal, the horizon (a free
/// one becomes problem.freeHorizon {min, max} with generator.horizon = its initial guess),
/// constraints, cost, optimizer settings, and the FCL world with every obstacle (meshes
/// are imported here: a missing or corrupt mesh throws ScenarioError naming
/// obstacles[i].mesh). With "air_table": problem.planar and the PlanarWorld (see
/// makePlanarWorld).
ScenarioProblem makePlanningProblem(const Scenario& scenario);

/// The air table of a scenario seen from above (scenario.airTable must be set): the table
/// rectangle, the puck radius, spheres as circles at their (x, y), boxes as their rotated
/// footprint rectangles; the dock target flagged.
planner::PlanarWorld makePlanarWorld(const Scenario& scenario);

}  // namespace cubeplan::scene
