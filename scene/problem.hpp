#pragma once

#include <memory>
#include <string>
#include <vector>

#include "planner/planning.hpp"
#include "scene/collision_world.hpp"
#include "scene/scenario.hpp"

namespace cubeplan::scene {

/// A scenario turned into the engine's planning problem, with its collision world.
struct ScenarioProblem {
  planner::PlanningProblem problem;
  std::shared_ptr<const CollisionWorld> world;  ///< null when there are no obstacles
  std::vector<std::string> warnings;            ///< e.g. open meshes
};

/// Builds the planning problem: layout, environment, start and goal, the horizon (a free
/// one becomes problem.freeHorizon {min, max} with generator.horizon = its initial guess),
/// constraints, cost, optimizer settings, and the FCL world with every obstacle (meshes
/// are imported here: a missing or corrupt mesh throws ScenarioError naming
/// obstacles[i].mesh).
ScenarioProblem makePlanningProblem(const Scenario& scenario);

}  // namespace cubeplan::scene
