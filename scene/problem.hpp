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

/// What the scenario's mission fixes, before any mesh is read: the vehicle, layout,
/// environment (without a polyhedron field), start and goal (a free goal attitude leaves
/// goalAttitude at the start attitude), the horizon (a free one as freeHorizon {min, max}
/// with generator.horizon = its initial guess). makePlanningProblem() starts from it, and
/// validate() checks the air table's boundary conditions with it. Checks nothing.
planner::PlanningProblem missionProblem(const Scenario& scenario);

/// Builds the planning problem: layout, environment, start and goal, the horizon (a free
/// one becomes problem.freeHorizon {min, max} with generator.horizon = its initial guess),
/// constraints, cost, optimizer settings, and the FCL world with every obstacle (meshes
/// are imported here: a missing or corrupt mesh throws ScenarioError naming
/// obstacles[i].mesh). With "air_table": problem.planar and the PlanarWorld (see
/// makePlanarWorld).
/// With the environment model "polyhedron", problem.environment.polyhedron is the field
/// of the obstacle environment.body (makePolyhedronGravity).
ScenarioProblem makePlanningProblem(const Scenario& scenario);

/// The Werner–Scheeres field of the mesh obstacle named by scenario.environment.body:
/// its imported mesh (MeshRepository, at the obstacle's scale) placed at its pose, in
/// frame axes, with environment.density or environment.gm. Throws ScenarioError (file =
/// scenario.sourcePath) naming "environment.body" when no obstacle has that name, the
/// obstacle is not a mesh, or the mesh is not a closed, consistently oriented surface;
/// "obstacles[i].mesh" when the file cannot be imported; "environment.density" /
/// "environment.gm" for those values.
std::shared_ptr<const planner::PolyhedronGravity> makePolyhedronGravity(const Scenario& scenario);

/// The start and goal poses the planner would refuse (planner::checkStartAndGoal's rule:
/// the vehicle at the start pose, or at the goal position with the attitude the planner
/// uses there, intersects an obstacle or is closer to one than constraints.clearance),
/// each as a ScenarioError (file = scenario.sourcePath, field "start.position" or
/// "goal.position") whose problem names the nearest obstacle and the depth or distance,
/// e.g. "the vehicle at the goal intersects obstacle 'ball' by 0.27 m: the goal is
/// unreachable". Empty when both are clear or there are no obstacles. `sp` must be
/// makePlanningProblem(scenario).
std::vector<ScenarioError> startGoalProblems(const Scenario& scenario, const ScenarioProblem& sp);

/// How far apart two start attitudes may be, per rotation-matrix entry, and still be the
/// same scene. The file stores the start attitude as a quaternion and the scenario as a
/// rotation matrix: a quaternion that is not unit to full precision is normalised on
/// reading, and the quaternion written back from its matrix reads back up to 8 ulp
/// (1.8e-15) away (measured over 3·10⁶ random quaternions); 1e-14 (a rotation of about
/// 1e-14 rad) leaves room for that and nothing a plan could notice.
inline constexpr double kStartAttitudeTolerance = 1e-14;

/// True when a plan made for `a` is a plan for `b`: the scene (vehicle, environment,
/// obstacles with their resolved mesh paths, start, goal, horizon, constraints, cost, air
/// table) is the same: operator== on everything but the name, description, source path
/// and the optimizer's settings, the start attitude within kStartAttitudeTolerance. So
/// parseScenario(toJson(s)) is the same scene as s.
bool sameScene(const Scenario& a, const Scenario& b);

/// Throws the first of startGoalProblems(scenario, sp), if any.
void checkStartAndGoal(const Scenario& scenario, const ScenarioProblem& sp);
/// The air table of a scenario seen from above (scenario.airTable must be set): the table
/// rectangle, the puck radius, spheres as circles at their (x, y), boxes as their rotated
/// footprint rectangles; the dock target flagged.
planner::PlanarWorld makePlanarWorld(const Scenario& scenario);

}  // namespace cubeplan::scene
