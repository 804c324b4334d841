#include "scene/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "planner/cross_entropy.hpp"
#include "planner/errors.hpp"
#include "scene/collision_world.hpp"
#include "scene/mesh.hpp"
#include "scene/mesh_repository.hpp"
#include "scene/scenario_detail.hpp"

// The scenario types' names, ScenarioError, the helpers the reader and writer share, and
// the collision world. Reading: scenario_read.cpp; writing: scenario_write.cpp; built-in
// scenarios and the resources directory: scenario_resources.cpp.

namespace cubeplan::scene {

namespace fs = std::filesystem;
using json = nlohmann::json;
using planner::InvalidInput;

// ---------------------------------------------------------------------------------------
// Names

const char* toString(ObstacleSpec::Shape shape) {
  switch (shape) {
    case ObstacleSpec::Shape::Box:
      return "box";
    case ObstacleSpec::Shape::Sphere:
      return "sphere";
    case ObstacleSpec::Shape::Mesh:
      return "mesh";
  }
  return "box";
}

const char* toString(CostModel model) {
  switch (model) {
    case CostModel::ThrustTorque:
      return "thrust_torque";
    case CostModel::Fuel:
      return "fuel";
    case CostModel::TimeFuel:
      return "time_fuel";
  }
  return "thrust_torque";
}

std::vector<std::string> thrusterPresetNames() {
  return {"acs+z", "acs-x", "vacco", "t10", "airtable"};
}

planner::ThrusterLayout VehicleSpec::layout() const {
  if (thrusters == "acs+z") {
    return planner::ThrusterLayout::acsPlusZ();
  }
  if (thrusters == "acs-x") {
    return planner::ThrusterLayout::acsPlusMinusX();
  }
  if (thrusters == "vacco") {
    return planner::ThrusterLayout::vacco();
  }
  if (thrusters == "t10") {
    return planner::ThrusterLayout::t10();
  }
  if (thrusters == "airtable") {
    return planner::ThrusterLayout::airTable();
  }
  if (thrusters == "custom") {
    return planner::ThrusterLayout("custom", custom, customAcs, customMaxRate);
  }
  throw InvalidInput("vehicle.thrusters",
                     "unknown thruster layout \"" + thrusters +
                         "\" (expected acs+z, acs-x, vacco, t10, airtable or custom)");
}

planner::CrossEntropySettings PlannerSpec::optimizerSettings() const {
  planner::CrossEntropySettings ce;
  ce.samples = samples;
  ce.eliteFraction = eliteFraction;
  ce.maxIterations = iterations;
  ce.klTolerance = klTolerance;
  ce.smoothing = smoothing;
  ce.components = components;
  ce.maxComponents = maxComponents;
  ce.seed = seed;
  ce.threads = threads;
  ce.minElite = std::min(ce.minElite, ce.eliteSize());
  return ce;
}

// ---------------------------------------------------------------------------------------
// ScenarioError

namespace {
std::string composeMessage(const std::string& file, const std::string& field,
                           const std::string& problem) {
  std::string m = file.empty() ? std::string("<scenario>") : file;
  if (!field.empty()) {
    m += ": " + field;
  }
  return m + ": " + problem;
}
}  // namespace

ScenarioError::ScenarioError(const std::string& file, const std::string& field,
                             const std::string& problem)
    : Error(composeMessage(file, field, problem), file, field, problem) {}

ScenarioError::ScenarioError(const std::string& file, int line, int column,
                             const std::string& problem)
    : Error((file.empty() ? std::string("<scenario>") : file) + ":" + std::to_string(line) + ":" +
                std::to_string(column) + ": " + problem,
            file, "", problem),
      line_(line),
      column_(column) {}

// ---------------------------------------------------------------------------------------
// Helpers shared with the reader and the writer (scenario_detail.hpp)

namespace detail {

std::string join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string index(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

std::string jsonQuoted(const std::string& s) {
  std::string q = json(s).dump();
  if (q.size() > 60) {
    q = q.substr(0, 56) + "…\"";
  }
  return q;
}

fs::path resolvePath(const fs::path& base, const std::string& p) {
  fs::path path(p);
  if (path.is_relative()) {
    path = base / path;
  }
  std::error_code ec;
  fs::path abs = fs::absolute(path, ec);
  return (ec ? path : abs).lexically_normal();
}

[[noreturn]] void fail(const Context& c, const std::string& path, const std::string& problem) {
  throw ScenarioError(c.file, path, problem);
}

// Rethrows a planner validation error with the file, prefixing the field path.
std::string fieldOf(const InvalidInput& e, const std::string& prefix,
                    const std::map<std::string, std::string>& rename) {
  if (const auto it = rename.find(e.field()); it != rename.end()) {
    return it->second;
  }
  return prefix.empty() ? e.field() : prefix + "." + e.field();
}

[[noreturn]] void rethrow(const Context& c, const InvalidInput& e, const std::string& prefix,
                          const std::map<std::string, std::string>& rename) {
  fail(c, fieldOf(e, prefix, rename), e.problem());
}

}  // namespace detail

using namespace detail;

// ---------------------------------------------------------------------------------------
// The collision world

CollisionWorld buildCollisionWorld(const Scenario& s, std::vector<std::string>* warnings) {
  std::vector<std::string> sink;
  Context c{s.sourcePath, {}, warnings ? *warnings : sink};
  CollisionWorld world = [&] {
    try {
      return CollisionWorld(s.vehicle.body.size);
    } catch (const InvalidInput& e) {
      rethrow(c, e, "vehicle.size");
    }
  }();
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    const ObstacleSpec& o = s.obstacles[i];
    const std::string path = index("obstacles", i);
    try {
      const Eigen::Matrix3d R = o.orientation.normalized().toRotationMatrix();
      switch (o.shape) {
        case ObstacleSpec::Shape::Box:
          world.addBox(o.name, o.size, o.position, R);
          break;
        case ObstacleSpec::Shape::Sphere:
          world.addSphere(o.name, o.radius, o.position);
          break;
        case ObstacleSpec::Shape::Mesh: {
          const std::string file = o.meshResolved.empty() ? o.mesh : o.meshResolved;
          std::shared_ptr<const MeshImport> imported;
          try {
            imported = MeshRepository::global().get(file, o.scale);
          } catch (const MeshError& e) {
            fail(c, path + ".mesh", e.what());
          }
          if (warnings) {
            for (const std::string& w : imported->warnings) {
              warnings->push_back(path + ".mesh: " + w);
            }
          }
          world.addMesh(o.name, imported->mesh, o.position, R);
          break;
        }
      }
    } catch (const InvalidInput& e) {
      fail(c, path, e.what());
    }
  }
  return world;
}

}  // namespace cubeplan::scene
