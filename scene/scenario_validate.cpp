#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>
#include <sstream>

#include "planner/cross_entropy.hpp"
#include "planner/errors.hpp"
#include "planner/inversion.hpp"
#include "planner/planar.hpp"
#include "planner/spline.hpp"
#include "scene/problem.hpp"
#include "scene/scenario.hpp"
#include "scene/scenario_detail.hpp"

// scene::validate: every value rule of the scenario format, on a scenario in memory (read
// from a file, edited in the desktop app or built in code). The reader checks each value's
// type as it reads it; this checks what the values must satisfy, alone and together.

namespace cubeplan::scene {

namespace fs = std::filesystem;
using namespace detail;
using Eigen::Vector3d;
using planner::InvalidInput;

namespace {

class Checker {
 public:
  std::vector<ValidationIssue> issues;

  void add(std::string field, std::string problem) {
    issues.push_back({std::move(field), std::move(problem)});
  }

  bool finite(double v, const std::string& field) {
    if (!std::isfinite(v)) {
      add(field, "expected a finite number, found " + show(v));
      return false;
    }
    return true;
  }
  void positive(double v, const std::string& field, const std::string& unit) {
    if (!(v > 0.0) || std::isnan(v)) {
      add(field, "expected a positive number" + unit + ", found " + show(v));
    } else {
      (void)finite(v, field);
    }
  }
  void positiveOrInfinite(double v, const std::string& field, const std::string& unit) {
    if (!(v > 0.0)) {
      add(field, "expected a positive number" + unit + ", found " + show(v));
    }
  }
  void nonNegative(double v, const std::string& field, const std::string& unit) {
    if (!(v >= 0.0)) {
      add(field, "expected a non-negative number" + unit + ", found " + show(v));
    } else {
      (void)finite(v, field);
    }
  }
  bool finite(const Vector3d& v, const std::string& field) {
    bool ok = true;
    for (int i = 0; i < 3; ++i) {
      ok = finite(v[i], index(field, static_cast<std::size_t>(i))) && ok;
    }
    return ok;
  }
  void positive(const Vector3d& v, const std::string& field, const std::string& unit) {
    for (int i = 0; i < 3; ++i) {
      positive(v[i], index(field, static_cast<std::size_t>(i)), unit);
    }
  }
  void direction(const Vector3d& v, const std::string& field) {
    if (finite(v, field) && !(v.norm() > 1e-12)) {
      add(field, "expected a non-zero direction, found [0, 0, 0]");
    }
  }
  void quaternion(const Eigen::Quaterniond& q, const std::string& field) {
    if (!q.coeffs().allFinite()) {
      add(field, "expected a quaternion [qw, qx, qy, qz] of finite numbers");
    } else if (!(q.coeffs().norm() > 1e-12)) {
      add(field, "expected a non-zero quaternion [qw, qx, qy, qz]");
    }
  }
  /// A planner check: its InvalidInput as an issue, the field prefixed or renamed.
  template <typename F>
  void engine(F&& check, const std::string& prefix = {},
              const std::map<std::string, std::string>& rename = {}) {
    try {
      check();
    } catch (const InvalidInput& e) {
      add(fieldOf(e, prefix, rename), e.problem());
    }
  }
};

void checkVehicle(Checker& k, const VehicleSpec& v) {
  const auto presets = thrusterPresetNames();
  if (v.thrusters != "custom" &&
      std::find(presets.begin(), presets.end(), v.thrusters) == presets.end()) {
    k.add("vehicle.thrusters",
          "expected one of \"acs+z\", \"acs-x\", \"vacco\", \"t10\", \"airtable\", \"custom\", "
          "found " +
              jsonQuoted(v.thrusters));
    return;
  }
  k.engine([&] { v.body.validate("vehicle"); });
  if (v.thrusters == "custom") {
    k.engine([&] { (void)v.layout(); }, "vehicle.custom_layout");
  }
}

void checkObstacles(Checker& k, const std::vector<ObstacleSpec>& obstacles) {
  std::map<std::string, std::size_t> names;
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const ObstacleSpec& o = obstacles[i];
    const std::string p = index("obstacles", i);
    if (o.name.empty()) {
      k.add(p + ".name", "expected a non-empty name, found \"\"");
    } else if (const auto [it, inserted] = names.emplace(o.name, i); !inserted) {
      k.add(p + ".name", "expected a unique name, found " + jsonQuoted(o.name) +
                             " (also obstacles[" + std::to_string(it->second) + "])");
    }
    switch (o.shape) {
      case ObstacleSpec::Shape::Box:
        k.positive(o.size, p + ".size", " (m)");
        break;
      case ObstacleSpec::Shape::Sphere:
        k.positive(o.radius, p + ".radius", " (m)");
        break;
      case ObstacleSpec::Shape::Mesh: {
        k.positive(o.scale, p + ".scale", " (mesh units to m)");
        const std::string file = o.meshResolved.empty() ? o.mesh : o.meshResolved;
        std::error_code ec;
        if (file.empty()) {
          k.add(p + ".mesh", "expected the path of a mesh file, found \"\"");
        } else if (!fs::exists(file, ec)) {
          k.add(p + ".mesh", "mesh file not found: " + file);
        } else if (!fs::is_regular_file(file, ec)) {
          k.add(p + ".mesh", "expected a mesh file, found a directory or special file: " + file);
        }
        break;
      }
    }
    k.finite(o.position, p + ".position");
    k.quaternion(o.orientation, p + ".orientation");
  }
}

void checkHorizon(Checker& k, const HorizonSpec& h) {
  if (!h.free) {
    k.positive(h.duration, "horizon.duration", " (s)");
    return;
  }
  k.positive(h.max, "horizon.max", " (s)");
  k.nonNegative(h.min, "horizon.min", " (s)");
  if (h.min > h.max) {
    k.add("horizon.min",
          "expected at most horizon.max = " + show(h.max) + " s, found " + show(h.min));
  }
  if (!(h.duration > 0.0 && h.duration >= h.min && h.duration <= h.max)) {
    k.add("horizon.duration", "expected the initial guess within [min, max] = [" + show(h.min) +
                                  ", " + show(h.max) + "] s, found " + show(h.duration));
  }
}

void checkCone(Checker& k, const ConeSpec& c, const std::string& path, const std::string& axisKey) {
  k.direction(c.axis, path + "." + axisKey);
  if (!(c.halfAngle > 0.0 && c.halfAngle < std::numbers::pi)) {
    k.add(path + ".half_angle_deg",
          "expected a half-angle in degrees strictly between 0 and 180, found " +
              show(c.halfAngle / kDegree));
  }
  k.direction(c.sensor, path + ".sensor");
}

void checkPlanner(Checker& k, const PlannerSpec& p) {
  if (p.waypoints < 0 || p.waypoints > planner::PositionSplineModel::kMaxWaypoints) {
    k.add("planner.waypoints", "expected an integer from 0 to " +
                                   std::to_string(planner::PositionSplineModel::kMaxWaypoints) +
                                   ", found " + std::to_string(p.waypoints));
  }
  if (p.components < 0) {
    k.add("planner.components",
          "expected an integer ≥ 1 or \"adaptive\", found " + std::to_string(p.components));
  }
  k.positive(p.controlStep, "planner.control_step", " (s)");
  k.engine([&] { p.optimizerSettings().validate(); }, "",
           {{"planner.max_iterations", "planner.iterations"}});
  k.engine(
      [&] {
        planner::SeedingSettings seed;
        seed.method = p.seeding;
        seed.iterations = p.seedingIterations;
        seed.paths = p.seedingPaths;
        seed.validate();
      },
      "", {});
  k.engine(
      [&] {
        planner::DescentSettings descent;
        descent.maxSteps = p.descentSteps;
        descent.validate();
      },
      "", {});
}

// Planar mode: the obstacles must have a footprint, start and goal must lie on the table,
// be planar, and the layout must control x, y and θ.
void checkAirTable(Checker& k, const Scenario& s) {
  const AirTableSpec& a = *s.airTable;
  if (!(a.size.allFinite() && a.size.x() > 0.0 && a.size.y() > 0.0)) {
    k.add("air_table.size", "expected positive extents in m");
  }
  if (!a.center.allFinite()) {
    k.add("air_table.center", "expected finite numbers [x, y] in m");
  }
  k.positive(a.puckRadius, "air_table.puck_radius", " (m)");
  k.positive(a.maxContactSpeed, "air_table.max_contact_speed", " (m/s)");
  bool dockFound = a.dockTarget.empty();
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    const ObstacleSpec& o = s.obstacles[i];
    if (o.shape == ObstacleSpec::Shape::Mesh) {
      k.add(index("obstacles", i) + ".shape",
            "the air table takes spheres (pucks) and boxes (footprints), found a mesh");
    }
    if (o.shape == ObstacleSpec::Shape::Box &&
        std::abs(o.orientation.normalized().toRotationMatrix()(2, 2) - 1.0) > 1e-9) {
      k.add(index("obstacles", i) + ".orientation",
            "on the air table a box may only be turned about z");
    }
    dockFound = dockFound || o.name == a.dockTarget;
  }
  if (!dockFound) {
    k.add("air_table.dock_target", "no obstacle is named " + jsonQuoted(a.dockTarget));
  }
  const Eigen::Vector2d lo = a.center - 0.5 * a.size, hi = a.center + 0.5 * a.size;
  auto onTable = [&](const Vector3d& x, const char* field) {
    if (x.x() - a.puckRadius < lo.x() || x.x() + a.puckRadius > hi.x() ||
        x.y() - a.puckRadius < lo.y() || x.y() + a.puckRadius > hi.y()) {
      std::ostringstream m;
      m << "outside the air table: the puck (radius " << a.puckRadius << " m) at (" << x.x() << ", "
        << x.y() << ") must lie within x ∈ [" << lo.x() << ", " << hi.x() << "], y ∈ [" << lo.y()
        << ", " << hi.y() << "] m";
      k.add(field, m.str());
    }
  };
  onTable(s.start.x, "start.position");
  onTable(s.goal.position, "goal.position");
  if (!a.dockTarget.empty() && s.goal.velocity.norm() > a.maxContactSpeed) {
    std::ostringstream m;
    m << "the contact speed " << s.goal.velocity.norm()
      << " m/s exceeds air_table.max_contact_speed = " << a.maxContactSpeed << " m/s";
    k.add("goal.velocity", m.str());
  }
  k.engine([&] { planner::validatePlanar(missionProblem(s)); });
}

}  // namespace

std::vector<ValidationIssue> validate(const Scenario& s) {
  Checker k;
  if (s.version < 1 || s.version > kScenarioVersion) {
    k.add("cubeplan_scenario", "expected a format version from 1 to " +
                                   std::to_string(kScenarioVersion) + ", found " +
                                   std::to_string(s.version));
  }
  checkVehicle(k, s.vehicle);
  k.engine([&] { s.environment.validate("environment"); });
  checkObstacles(k, s.obstacles);
  k.finite(s.goal.position, "goal.position");
  if (s.goal.orientation) {
    k.quaternion(*s.goal.orientation, "goal.orientation");
  }
  k.positive(s.goal.positionTolerance, "goal.position_tolerance", " (m)");
  k.positive(s.goal.velocityTolerance, "goal.velocity_tolerance", " (m/s)");
  checkHorizon(k, s.horizon);
  k.positiveOrInfinite(s.constraints.maxSpeed, "constraints.max_speed", " (m/s)");
  if (s.constraints.maxRate) {
    k.positive(*s.constraints.maxRate, "constraints.max_rate", " (rad/s)");
  }
  k.nonNegative(s.constraints.clearance, "constraints.clearance", " (m)");
  if (s.constraints.fieldOfView) {
    checkCone(k, *s.constraints.fieldOfView, "constraints.field_of_view", "axis");
  }
  if (s.constraints.sunKeepOut) {
    checkCone(k, *s.constraints.sunKeepOut, "constraints.sun_keep_out", "direction");
  }
  k.positive(s.cost.lambda, "cost.lambda", " (weight of ‖u‖₁ against time)");
  checkPlanner(k, s.planner);

  // Cross-field checks, with the planner's own messages.
  k.engine([&] {
    planner::BoundaryConditions bc;
    bc.start = s.start;
    bc.goalPosition = s.goal.position;
    bc.goalVelocity = s.goal.velocity;
    if (s.goal.orientation) {
      bc.goalAttitude = s.goal.orientation->normalized().toRotationMatrix();
    }
    bc.goalRate = s.goal.angularVelocity;
    bc.validate();
  });
  k.engine(
      [&] {
        planner::GeneratorOptions g;
        g.horizon = s.horizon.free && s.horizon.min > 0.0 ? s.horizon.min : s.horizon.duration;
        g.waypoints = s.planner.waypoints;
        g.controlStep = s.planner.controlStep;
        g.validate();
      },
      "",
      {{"horizon", s.horizon.free ? "horizon.min" : "horizon.duration"},
       {"waypoints", "planner.waypoints"},
       {"control_step", "planner.control_step"}});
  if (s.airTable) {
    checkAirTable(k, s);
  }
  return std::move(k.issues);
}

void throwIfInvalid(const Scenario& s, const std::string& file) {
  const std::vector<ValidationIssue> issues = validate(s);
  if (!issues.empty()) {
    throw ScenarioError(file, issues.front().field, issues.front().problem);
  }
}

}  // namespace cubeplan::scene
