#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "planner/dynamics.hpp"
#include "planner/environment.hpp"
#include "planner/errors.hpp"
#include "planner/planning.hpp"
#include "planner/thrusters.hpp"
#include "planner/vehicle.hpp"

namespace cubeplan::planner {
struct CrossEntropySettings;
}

namespace Eigen {
/// Equality of two quaternions for the scenario types' operator== (Eigen defines none):
/// the coefficients, exactly. q and −q are the same rotation but not equal here: a scene
/// whose orientation is written with the opposite sign is another value of the file
/// (the conservative answer for "did the scene change": at worst a plan is marked stale).
inline bool operator==(const Quaterniond& a, const Quaterniond& b) {
  return a.coeffs() == b.coeffs();
}
}  // namespace Eigen

/// Scenario files: a versioned JSON description of one planning problem (vehicle,
/// environment, obstacles, start, goal, horizon, constraints, cost, planner settings).
/// The format is documented field by field in docs/scenario-format.md. Everything here is
/// plain data plus loading, validation and atomic saving; meshes are not opened (the
/// collision world imports them), only checked to exist.
namespace cubeplan::scene {

class CollisionWorld;

/// Newest file format version this code reads and the one it writes
/// ("cubeplan_scenario": 1 at the top level).
inline constexpr int kScenarioVersion = 1;

struct ObstacleSpec {
  enum class Shape { Box, Sphere, Mesh };

  std::string name;  ///< unique; default "obstacle_<index>"
  Shape shape = Shape::Box;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  ///< box: full extents, m (> 0)
  double radius = 0.0;                             ///< sphere: m (> 0)
  std::string mesh;                                ///< mesh: the path as written in the file
  std::string meshResolved;  ///< mesh: absolute path (relative paths are resolved
                             ///< against the scenario file's directory)
  double scale = 1.0;        ///< mesh units → m (1000 for a model in km), > 0
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< obstacle origin, frame, m
  /// Obstacle axes → frame axes, unit. File: [qw, qx, qy, qz], normalised on load.
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();

  bool operator==(const ObstacleSpec&) const = default;
};

/// "box", "sphere", "mesh".
const char* toString(ObstacleSpec::Shape shape);

struct VehicleSpec {
  /// Thruster layout: "acs+z", "acs-x" (ACS±X), "vacco", "t10", "airtable" (the presets of
  /// planner::ThrusterLayout) or "custom" (the three fields below).
  std::string thrusters = "acs+z";
  std::vector<planner::Thruster> custom;  ///< "custom": thrusters as written (body frame)
  std::optional<planner::AttitudeControl> customAcs;  ///< "custom": optional ACS
  /// "custom": rate bound without ACS, rad/s (+∞: none).
  double customMaxRate = std::numeric_limits<double>::infinity();
  planner::Vehicle body;  ///< mass, principal inertia, box size

  /// The preset, or ThrusterLayout("custom", custom, customAcs, customMaxRate). Throws
  /// planner::InvalidInput for an unknown preset name or an invalid custom layout.
  planner::ThrusterLayout layout() const;

  bool operator==(const VehicleSpec&) const = default;
};

/// The thruster preset names accepted in "vehicle.thrusters" (without "custom").
std::vector<std::string> thrusterPresetNames();

struct GoalSpec {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< m, frame
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  ///< m/s, frame
  /// Body → frame, unit; absent = free (the planner or the thrust direction decides).
  std::optional<Eigen::Quaterniond> orientation;
  Eigen::Vector3d angularVelocity = Eigen::Vector3d::Zero();  ///< rad/s, body
  double positionTolerance = 0.01;                            ///< m, > 0
  double velocityTolerance = 0.001;                           ///< m/s, > 0

  bool operator==(const GoalSpec&) const = default;
};

struct HorizonSpec {
  bool free = false;      ///< false: fixed duration; true: the planner picks T in [min, max]
  double duration = 300;  ///< s: fixed T, or the initial guess of a free horizon
  double min = 0;         ///< s, free horizon only: 0 ≤ min ≤ duration ≤ max
  double max = 0;         ///< s, free horizon only, > 0

  bool operator==(const HorizonSpec&) const = default;
};

/// A cone: frame axis c (unit), half-angle β (rad; file: degrees), body sensor axis e_c
/// (unit). The engine's own type.
using ConeSpec = planner::ConeConstraint;

struct ConstraintSpec {
  double maxSpeed = std::numeric_limits<double>::infinity();  ///< ‖ẋ‖ bound, m/s
  std::optional<double> maxRate;  ///< ‖ω‖ bound, rad/s; absent: the layout's own bound
  double clearance = 0.0;         ///< extra obstacle margin, m (≥ 0)
  /// Keep the sensor pointed within the cone: cᵀ R e_c ≥ cos β.
  std::optional<ConeSpec> fieldOfView;
  /// Keep the sensor out of the cone around the sun direction: cᵀ R e_c ≤ cos β.
  std::optional<ConeSpec> sunKeepOut;

  bool operator==(const ConstraintSpec&) const = default;
};

using CostModel = planner::CostModel;  ///< the engine's own cost models
/// "thrust_torque", "fuel", "time_fuel".
const char* toString(CostModel model);

struct CostSpec {
  CostModel model = CostModel::ThrustTorque;
  double lambda = 1.0;  ///< time_fuel weight, > 0

  bool operator==(const CostSpec&) const = default;
};

struct PlannerSpec {
  int waypoints = 4;           ///< m, 0…256
  int samples = 1000;          ///< N ≥ 2
  double eliteFraction = 0.1;  ///< ρ ∈ (0, 1]
  int iterations = 20;         ///< maximum iterations ≥ 1
  double klTolerance = 1e-3;   ///< ε ≥ 0
  double smoothing = 0.7;      ///< α ∈ (0, 1]
  int components = 1;          ///< K ≥ 1, or 0 = adaptive (file: "adaptive")
  int maxComponents = 4;       ///< K_max for the adaptive choice, ≥ 1
  std::uint64_t seed = 1;      ///< any value
  int threads = 0;             ///< 0 = all cores, ≤ 1024
  double controlStep = 0.5;    ///< h, s, > 0 and ≤ the horizon
  /// "none" or "rrt_star": seed the optimizer with RRT* paths (planner::SeedingSettings).
  planner::SeedingMethod seeding = planner::SeedingMethod::None;
  int seedingIterations = 1500;  ///< RRT* iterations per path, ≥ 1
  int seedingPaths = 1;          ///< RRT* paths, 1…16
  /// Steps of the local descent after the optimizer (planner::DescentSettings), ≥ 0.
  int descentSteps = planner::DescentSettings{}.maxSteps;

  /// The optimizer's settings: the one mapping from the scenario's names to the engine's
  /// (iterations → maxIterations; minElite, not a scenario setting, is the engine's
  /// default capped at the elite size ⌈ρN⌉). waypoints and controlStep are the
  /// generator's (planner::GeneratorOptions), not in it.
  planner::CrossEntropySettings optimizerSettings() const;

  bool operator==(const PlannerSpec&) const = default;
};

/// The air table (planar mode, planner/planar.hpp): present → the scenario is planned in the
/// plane z = start z with pose (x, y, θ). Obstacles are seen from above: a sphere is a puck
/// (a circle of its radius), a box its footprint (its orientation must be a rotation about
/// z); meshes are refused.
struct AirTableSpec {
  Eigen::Vector2d size{2.0, 1.5};                    ///< table extents along x, y, m (> 0)
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  ///< table centre, frame x, y, m
  double puckRadius = 0.1;  ///< the vehicle's circular footprint about its CoM, m (> 0)
  std::string dockTarget;   ///< name of the obstacle the vehicle docks with (empty: none)
  /// With a dock target: bound on the contact speed ‖goal.velocity‖, m/s (> 0).
  double maxContactSpeed = 0.005;

  bool operator==(const AirTableSpec&) const = default;
};

struct Scenario {
  int version = kScenarioVersion;
  std::string name;  ///< default: the file name without extension
  std::string description;
  VehicleSpec vehicle;
  planner::Environment environment;  ///< default HCW, ω_c = 0.00107154 rad/s
  std::vector<ObstacleSpec> obstacles;
  planner::State start;  ///< pose, velocity, body rate
  GoalSpec goal;
  HorizonSpec horizon;
  ConstraintSpec constraints;
  CostSpec cost;
  PlannerSpec planner;
  std::optional<AirTableSpec> airTable;  ///< "air_table": planar mode
  /// Where it was read from (loadScenario: the absolute path; parseScenario: the source
  /// name). Not written to files.
  std::string sourcePath;

  /// Every field, exactly (quaternions by coefficients, see Eigen::operator== above).
  /// sameScene (scene/problem.hpp) asks the narrower question whether a plan still fits.
  bool operator==(const Scenario&) const = default;
};

/// One thing wrong with a scenario: the field path as a file spells it (e.g.
/// "obstacles[2].radius", "planner.samples") and what is wrong, saying what was expected.
struct ValidationIssue {
  std::string field;
  std::string problem;

  bool operator==(const ValidationIssue&) const = default;
};

/// Every rule of the scenario format that is about values (ranges, names, mesh files that
/// exist, cross-field rules such as horizon.min ≤ horizon.max, the engine's own checks of
/// the vehicle, layout, environment, optimizer, boundary conditions and air table), on a
/// scenario in memory: read from a file, edited in the desktop app or built in code. Empty
/// when the scenario is valid, i.e. when toJson(s) would load back. The reader runs it
/// after reading (its own errors are the JSON syntax and the types of the values); the
/// editor's document and the planner runner run it on edited scenes.
std::vector<ValidationIssue> validate(const Scenario& scenario);

/// Throws ScenarioError(file, field, problem) for the first of validate(scenario).
void throwIfInvalid(const Scenario& scenario, const std::string& file);

struct LoadResult {
  Scenario scenario;
  /// Accepted oddities, e.g. "obstacles[2].colour: unknown field (ignored)",
  /// "planner: duplicate key 'seed' (the last value is used)".
  std::vector<std::string> warnings;
};

/// An invalid scenario file. what() reads "<file>: <field path>: <problem>", where the
/// problem says what was expected and what was found; field paths are written like
/// "obstacles[2].size[1]", "vehicle.custom_layout.thrusters[0].direction",
/// "planner.samples". JSON syntax errors read "<file>:<line>:<column>: invalid JSON: …"
/// (field() empty). I/O errors and file-level problems have an empty field().
class ScenarioError : public Error {
 public:
  ScenarioError(const std::string& file, const std::string& field, const std::string& problem);
  /// A JSON syntax error at a 1-based line and column.
  ScenarioError(const std::string& file, int line, int column, const std::string& problem);

  int line() const noexcept { return line_; }      ///< 0 unless a syntax error
  int column() const noexcept { return column_; }  ///< 0 unless a syntax error

 private:
  int line_ = 0;
  int column_ = 0;
};

/// Reads and validates a scenario file (see docs/scenario-format.md). Relative mesh paths
/// are resolved against the file's directory; sourcePath is the absolute file path.
/// Throws ScenarioError for everything wrong in the file (including an unreadable file
/// and a mesh file that does not exist); unknown fields and duplicate keys are warnings.
LoadResult loadScenario(const std::string& path);

/// The same from text. `sourceName` names the text in messages (and becomes
/// sourcePath); relative mesh paths are resolved against `baseDirectory` (the current
/// directory when empty).
LoadResult parseScenario(const std::string& jsonText, const std::string& sourceName,
                         const std::string& baseDirectory);

/// The scenario as a JSON value in file order (version first). Every field is written,
/// defaults included (infinite bounds and absent options are omitted), with shortest
/// round-trip numbers, so parseScenario(toJson(s)) reproduces s field by field. When
/// `relativeTo` (a directory) is given, a mesh path that would not resolve to
/// meshResolved from there is replaced by meshResolved. Throws planner::InvalidInput for
/// a non-finite number (JSON cannot hold it).
nlohmann::ordered_json toJsonValue(const Scenario& scenario, const std::string& relativeTo = {});

/// toJsonValue(scenario) pretty-printed (2 spaces) with a final newline.
std::string toJson(const Scenario& scenario);

/// Writes toJsonValue(scenario, directory of path) atomically: a temporary file in the
/// same directory is written, flushed with fsync and renamed over `path`; on any error
/// the previous file is untouched, the temporary file removed and ScenarioError thrown.
void saveScenario(const Scenario& scenario, const std::string& path);

/// The collision world of a scenario: the vehicle box vehicle.body.size and every obstacle
/// (meshes imported with importMesh(meshResolved, scale), all placed at their position and
/// orientation). Mesh import notes (e.g. an open surface) are appended to *warnings as
/// "obstacles[i].mesh: <note>". Throws ScenarioError (file = sourcePath) naming
/// "obstacles[i].mesh" with the importer's message for a missing, unreadable, empty or
/// degenerate mesh, and naming "obstacles[i]…" for anything else the world rejects.
CollisionWorld buildCollisionWorld(const Scenario& scenario,
                                   std::vector<std::string>* warnings = nullptr);

/// The resources root (containing scenarios/ and meshes/), the first of: the
/// CUBEPLAN_RESOURCES environment variable when set and non-empty; <directory of the
/// executable>/../share/cubeplan/resources when it exists (an installed binary); the
/// source tree's resources/ (compile definition CUBEPLAN_SOURCE_RESOURCES, else derived
/// from this library's source path).
std::string resourceDirectory();

/// Names of the built-in scenarios (resources/scenarios/<name>.json), sorted. Throws
/// ScenarioError when the directory does not exist.
std::vector<std::string> builtinScenarioNames();

/// Loads resources/scenarios/<name>.json. Throws ScenarioError for an unknown name (the
/// message lists the available ones) or an invalid file.
LoadResult loadBuiltinScenario(const std::string& name);

}  // namespace cubeplan::scene
