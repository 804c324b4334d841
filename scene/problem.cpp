#include "scene/problem.hpp"

#include <algorithm>
#include <cstdio>
#include <optional>
#include <string>

#include "planner/errors.hpp"
#include "scene/mesh_repository.hpp"

namespace cubeplan::scene {

std::shared_ptr<const planner::PolyhedronGravity> makePolyhedronGravity(const Scenario& s) {
  const planner::Environment& e = s.environment;
  const std::string field = "environment.body";
  const auto it = std::find_if(s.obstacles.begin(), s.obstacles.end(),
                               [&](const ObstacleSpec& o) { return o.name == e.body; });
  if (it == s.obstacles.end()) {
    std::string names;
    for (const ObstacleSpec& o : s.obstacles) {
      if (o.shape == ObstacleSpec::Shape::Mesh) {
        names += (names.empty() ? "'" : ", '") + o.name + "'";
      }
    }
    throw ScenarioError(s.sourcePath, field,
                        "names no obstacle ('" + e.body +
                            "'); expected the name of a mesh "
                            "obstacle" +
                            (names.empty() ? std::string(" (the scenario has none)")
                                           : " (mesh obstacles: " + names + ")"));
  }
  if (it->shape != ObstacleSpec::Shape::Mesh) {
    throw ScenarioError(s.sourcePath, field,
                        "obstacle '" + e.body + "' is a " +
                            (it->shape == ObstacleSpec::Shape::Box ? "box" : "sphere") +
                            ", not a mesh; the polyhedron gravity needs a closed mesh");
  }
  const std::string file = it->meshResolved.empty() ? it->mesh : it->meshResolved;
  const auto index = static_cast<std::size_t>(it - s.obstacles.begin());
  std::shared_ptr<const MeshImport> imported;
  try {
    imported = MeshRepository::global().get(file, it->scale);
  } catch (const MeshError& ex) {
    throw ScenarioError(s.sourcePath, "obstacles[" + std::to_string(index) + "].mesh", ex.what());
  }
  const Eigen::Matrix3d R = it->orientation.normalized().toRotationMatrix();
  std::vector<Eigen::Vector3d> vertices;
  vertices.reserve(imported->mesh.vertices.size());
  for (const Eigen::Vector3d& v : imported->mesh.vertices) {
    vertices.push_back(R * v + it->position);
  }
  try {
    return std::make_shared<const planner::PolyhedronGravity>(
        std::move(vertices), imported->mesh.triangles, e.density, e.gm,
        planner::PolyhedronGravity::kDefaultCacheSpacing, field);
  } catch (const planner::InvalidInput& ex) {
    std::string problem = std::string(ex.what()).substr(ex.field().size() + 2);
    if (ex.field() == field) {
      problem = "obstacle '" + e.body + "' (" + file + ") " + problem;
    }
    throw ScenarioError(s.sourcePath, ex.field(), problem);
  }
}

planner::PlanningProblem missionProblem(const Scenario& s) {
  planner::PlanningProblem p;
  p.vehicle = s.vehicle.body;
  p.layout = s.vehicle.layout();
  p.environment = s.environment;
  p.boundary.start = s.start;
  p.boundary.goalPosition = s.goal.position;
  p.boundary.goalVelocity = s.goal.velocity;
  p.boundary.goalRate = s.goal.angularVelocity;
  p.goalAttitudeFree = !s.goal.orientation.has_value();
  p.boundary.goalAttitude =
      s.goal.orientation ? s.goal.orientation->normalized().toRotationMatrix() : s.start.R;
  p.generator.horizon = s.horizon.duration;  // fixed T, or the free horizon's initial guess
  if (s.horizon.free) {
    p.freeHorizon = planner::HorizonRange{s.horizon.min, s.horizon.max};
  }
  return p;
}

ScenarioProblem makePlanningProblem(const Scenario& s) {
  ScenarioProblem out;
  out.problem = missionProblem(s);
  planner::PlanningProblem& p = out.problem;
  p.generator.waypoints = s.planner.waypoints;
  p.generator.controlStep = s.planner.controlStep;
  p.constraints.maxSpeed = s.constraints.maxSpeed;
  if (s.constraints.maxRate) {
    p.constraints.maxRate = *s.constraints.maxRate;
  }
  p.constraints.clearance = s.constraints.clearance;
  p.constraints.fieldOfView = s.constraints.fieldOfView;
  p.constraints.keepOut = s.constraints.sunKeepOut;
  p.cost = s.cost.model;
  p.lambda = s.cost.lambda;
  p.optimizer = s.planner.optimizerSettings();
  p.seeding.method = s.planner.seeding;
  p.seeding.iterations = s.planner.seedingIterations;
  p.seeding.paths = s.planner.seedingPaths;
  p.descent.maxSteps = s.planner.descentSteps;
  if (p.freeHorizon) {
    // The range's own rules are checked on load; whether it holds a whole number of
    // control steps is the planner's: report it with the file, as a scenario error.
    try {
      p.validate();
    } catch (const planner::InvalidInput& e) {
      if (e.field().rfind("horizon.", 0) == 0) {
        throw ScenarioError(s.sourcePath, e.field(), e.problem());
      }
      throw;
    }
  }
  if (s.airTable) {
    p.planar = true;
    out.planarWorld = std::make_shared<const planner::PlanarWorld>(makePlanarWorld(s));
    p.collision = out.planarWorld;
    return out;
  }
  if (!s.obstacles.empty()) {
    out.world = std::make_shared<const CollisionWorld>(buildCollisionWorld(s, &out.warnings));
    p.collision = out.world;
  }
  if (p.environment.model == planner::Environment::Model::Polyhedron) {
    p.environment.polyhedron = makePolyhedronGravity(s);
  }
  return out;
}

namespace {

std::string metres(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g m", v);
  return buf;
}

// The problem of the vehicle at pose (R, x), or nothing when it is clear.
std::optional<std::string> poseProblem(const CollisionWorld& world, const Eigen::Matrix3d& R,
                                       const Eigen::Vector3d& x, double clearance,
                                       const char* where) {
  const CollisionWorld::Nearest n = world.nearestObstacle(R, x);
  if (n.name.empty() || n.clearance >= clearance) {
    return std::nullopt;
  }
  if (n.clearance < 0.0) {
    return std::string("the vehicle at the ") + where + " intersects obstacle '" + n.name +
           "' by " + metres(-n.clearance);
  }
  return std::string("the vehicle at the ") + where + " is " + metres(n.clearance) +
         " from obstacle '" + n.name + "', closer than constraints.clearance (" +
         metres(clearance) + ")";
}

}  // namespace

std::vector<ScenarioError> startGoalProblems(const Scenario& s, const ScenarioProblem& sp) {
  std::vector<ScenarioError> out;
  if (!sp.world) {
    return out;
  }
  const planner::PlanningProblem& p = sp.problem;
  const double clearance = p.constraints.clearance;
  if (auto problem =
          poseProblem(*sp.world, p.boundary.start.R, p.boundary.start.x, clearance, "start")) {
    out.emplace_back(s.sourcePath, "start.position", *problem);
  }
  // The attitude planner::plan checks at the goal: burn–coast keeps the start attitude;
  // otherwise boundary.goalAttitude (the start attitude when the goal's is free).
  const Eigen::Matrix3d goalR = p.layout.mode() == planner::ActuationMode::Underactuated
                                    ? p.boundary.start.R
                                    : p.boundary.goalAttitude;
  if (auto problem = poseProblem(*sp.world, goalR, p.boundary.goalPosition, clearance, "goal")) {
    out.emplace_back(s.sourcePath, "goal.position", *problem + ": the goal is unreachable");
  }
  return out;
}

namespace {

// The part of a scenario a plan depends on: everything but the name, description, source
// path and optimizer settings, meshes by their resolved path.
Scenario scenePart(Scenario s) {
  s.version = 0;
  s.name.clear();
  s.description.clear();
  s.sourcePath.clear();
  s.planner = PlannerSpec{};
  for (ObstacleSpec& o : s.obstacles) {
    o.mesh = o.meshResolved;
  }
  return s;
}

}  // namespace

bool sameScene(const Scenario& a, const Scenario& b) {
  Scenario x = scenePart(a);
  const Scenario y = scenePart(b);
  // The start attitude: the file holds a quaternion, the scene a matrix (see
  // kStartAttitudeTolerance). NaN compares unequal.
  if (!((x.start.R - y.start.R).cwiseAbs().maxCoeff() <= kStartAttitudeTolerance)) {
    return false;
  }
  x.start.R = y.start.R;
  return x == y;
}

void checkStartAndGoal(const Scenario& s, const ScenarioProblem& sp) {
  const std::vector<ScenarioError> problems = startGoalProblems(s, sp);
  if (!problems.empty()) {
    throw problems.front();
  }
}

planner::PlanarWorld makePlanarWorld(const Scenario& s) {
  const AirTableSpec& a = s.airTable.value();
  std::vector<planner::PlanarShape> shapes;
  for (const ObstacleSpec& o : s.obstacles) {
    planner::PlanarShape sh;
    sh.name = o.name;
    sh.center = o.position.head<2>();
    sh.dock = !a.dockTarget.empty() && o.name == a.dockTarget;
    if (o.shape == ObstacleSpec::Shape::Sphere) {
      sh.kind = planner::PlanarShape::Kind::Circle;
      sh.radius = o.radius;
    } else {
      sh.kind = planner::PlanarShape::Kind::Polygon;
      const Eigen::Matrix3d R = o.orientation.normalized().toRotationMatrix();
      const double hx = 0.5 * o.size.x(), hy = 0.5 * o.size.y();
      for (const auto& [sx, sy] : {std::pair{-1.0, -1.0}, {1.0, -1.0}, {1.0, 1.0}, {-1.0, 1.0}}) {
        const Eigen::Vector3d c = o.position + R * Eigen::Vector3d(sx * hx, sy * hy, 0.0);
        sh.vertices.push_back(c.head<2>());
      }
    }
    shapes.push_back(std::move(sh));
  }
  return planner::PlanarWorld(a.center - 0.5 * a.size, a.center + 0.5 * a.size, a.puckRadius,
                              std::move(shapes));
}

}  // namespace cubeplan::scene
