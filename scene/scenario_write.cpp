#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "planner/errors.hpp"
#include "planner/so3.hpp"
#include "scene/atomic_file.hpp"
#include "scene/scenario.hpp"
#include "scene/scenario_detail.hpp"

// Writing scenario files: every field, shortest round-trip numbers, atomic save.

namespace cubeplan::scene {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using planner::InvalidInput;
using namespace detail;

namespace {

// ---------------------------------------------------------------------------------------
// Writing

double finite(double v, const std::string& field) {
  planner::requireFinite(v, field);
  return v;
}

ojson vec(const Vector3d& v, const std::string& field) {
  ojson a = ojson::array();
  for (int i = 0; i < 3; ++i) {
    a.push_back(finite(v[i], field + "[" + std::to_string(i) + "]"));
  }
  return a;
}

ojson quat(const Quaterniond& q, const std::string& field) {
  return ojson::array(
      {finite(q.w(), field), finite(q.x(), field), finite(q.y(), field), finite(q.z(), field)});
}

// A degree value d with d · (π/180) == rad exactly, preferring a short decimal, so the
// angle survives a write/read cycle bit for bit.
double degreesFor(double rad) {
  const double d = rad / kDegree;
  for (int digits : {12, 15}) {
    std::ostringstream s;
    s.precision(digits);
    s << d;
    const double candidate = std::strtod(s.str().c_str(), nullptr);
    if (candidate * kDegree == rad) {
      return candidate;
    }
  }
  double up = d;
  double down = d;
  for (int k = 0; k < 64; ++k) {
    if (up * kDegree == rad) {
      return up;
    }
    if (down * kDegree == rad) {
      return down;
    }
    up = std::nextafter(up, std::numeric_limits<double>::infinity());
    down = std::nextafter(down, -std::numeric_limits<double>::infinity());
  }
  return d;  // not representable exactly: the closest
}

ojson cone(const ConeSpec& c, const std::string& path, const std::string& axisKey) {
  ojson o = ojson::object();
  o[axisKey] = vec(c.axis, path + "." + axisKey);
  o["half_angle_deg"] = finite(degreesFor(c.halfAngle), path + ".half_angle");
  o["sensor"] = vec(c.sensor, path + ".sensor");
  return o;
}

// Pretty printer: objects one key per line, arrays of scalars on one line.
void pretty(const ojson& j, int indent, std::string& out) {
  const std::string pad(static_cast<std::size_t>(indent), ' ');
  if (j.is_object()) {
    if (j.empty()) {
      out += "{}";
      return;
    }
    out += "{\n";
    std::size_t n = 0;
    for (const auto& [key, value] : j.items()) {
      out += pad + "  " + ojson(key).dump() + ": ";
      pretty(value, indent + 2, out);
      out += ++n < j.size() ? ",\n" : "\n";
    }
    out += pad + "}";
  } else if (j.is_array()) {
    const bool flat =
        std::all_of(j.begin(), j.end(), [](const ojson& e) { return e.is_primitive(); });
    if (j.empty()) {
      out += "[]";
    } else if (flat) {
      out += "[";
      for (std::size_t i = 0; i < j.size(); ++i) {
        out += (i ? ", " : "") + j[i].dump();
      }
      out += "]";
    } else {
      out += "[\n";
      for (std::size_t i = 0; i < j.size(); ++i) {
        out += pad + "  ";
        pretty(j[i], indent + 2, out);
        out += i + 1 < j.size() ? ",\n" : "\n";
      }
      out += pad + "]";
    }
  } else {
    out += j.dump();
  }
}

}  // namespace

nlohmann::ordered_json toJsonValue(const Scenario& s, const std::string& relativeTo) {
  ojson j = ojson::object();
  j["cubeplan_scenario"] = kScenarioVersion;
  j["name"] = s.name;
  j["description"] = s.description;

  ojson v = ojson::object();
  v["thrusters"] = s.vehicle.thrusters;
  if (s.vehicle.thrusters == "custom") {
    ojson cl = ojson::object();
    ojson list = ojson::array();
    for (std::size_t i = 0; i < s.vehicle.custom.size(); ++i) {
      const planner::Thruster& t = s.vehicle.custom[i];
      const std::string p = "vehicle.custom_layout.thrusters[" + std::to_string(i) + "]";
      ojson o = ojson::object();
      o["name"] = t.name;
      o["position"] = vec(t.position, p + ".position");
      o["direction"] = vec(t.direction, p + ".direction");
      o["max_thrust"] = finite(t.maxThrust, p + ".max_thrust");
      o["min_thrust"] = finite(t.minThrust, p + ".min_thrust");
      list.push_back(o);
    }
    cl["thrusters"] = list;
    if (s.vehicle.customAcs) {
      cl["acs"] = {{"max_torque", finite(s.vehicle.customAcs->maxTorque, "acs.max_torque")},
                   {"max_rate", finite(s.vehicle.customAcs->maxRate, "acs.max_rate")}};
    }
    if (std::isfinite(s.vehicle.customMaxRate)) {
      cl["max_rate"] = s.vehicle.customMaxRate;
    }
    v["custom_layout"] = cl;
  }
  v["mass"] = finite(s.vehicle.body.mass, "vehicle.mass");
  v["inertia"] = vec(s.vehicle.body.inertia, "vehicle.inertia");
  v["size"] = vec(s.vehicle.body.size, "vehicle.size");
  j["vehicle"] = v;

  j["environment"] = {{"model", s.environment.modelName()},
                      {"orbit_rate", finite(s.environment.orbitRate, "environment.orbit_rate")},
                      {"gravity", vec(s.environment.gravity, "environment.gravity")}};
  if (s.environment.viscousFriction != 0.0) {
    j["environment"]["viscous_friction"] =
        finite(s.environment.viscousFriction, "environment.viscous_friction");
  }
  if (s.environment.tilt.squaredNorm() != 0.0) {
    j["environment"]["tilt"] = vec(s.environment.tilt, "environment.tilt");
  }
  if (s.environment.model == planner::Environment::Model::Polyhedron) {
    j["environment"]["body"] = s.environment.body;
    if (s.environment.gm != 0.0) {
      j["environment"]["gm"] = finite(s.environment.gm, "environment.gm");
    } else {
      j["environment"]["density"] = finite(s.environment.density, "environment.density");
    }
    if (s.environment.spin.squaredNorm() != 0.0) {
      j["environment"]["spin"] = vec(s.environment.spin, "environment.spin");
    }
  }

  ojson obstacles = ojson::array();
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    const ObstacleSpec& o = s.obstacles[i];
    const std::string p = "obstacles[" + std::to_string(i) + "]";
    ojson e = ojson::object();
    e["name"] = o.name;
    e["shape"] = toString(o.shape);
    switch (o.shape) {
      case ObstacleSpec::Shape::Box:
        e["size"] = vec(o.size, p + ".size");
        break;
      case ObstacleSpec::Shape::Sphere:
        e["radius"] = finite(o.radius, p + ".radius");
        break;
      case ObstacleSpec::Shape::Mesh: {
        std::string mesh = o.mesh;
        if (!relativeTo.empty() && !o.meshResolved.empty()) {
          // Relative to the file (portable: the folder can move with its meshes), unless
          // the two share nothing below the root; then absolute.
          const fs::path base = resolvePath(fs::current_path(), relativeTo);
          const fs::path target = fs::path(o.meshResolved).lexically_normal();
          const fs::path rel = target.lexically_relative(base);
          const auto up = std::count(rel.begin(), rel.end(), fs::path(".."));
          const fs::path below = base.relative_path();
          const auto depth = std::distance(below.begin(), below.end());
          mesh = !rel.empty() && up < depth ? rel.generic_string() : target.string();
        }
        e["mesh"] = mesh;
        e["scale"] = finite(o.scale, p + ".scale");
        break;
      }
    }
    e["position"] = vec(o.position, p + ".position");
    e["orientation"] = quat(o.orientation, p + ".orientation");
    obstacles.push_back(e);
  }
  j["obstacles"] = obstacles;

  j["start"] = {{"position", vec(s.start.x, "start.position")},
                {"orientation", quat(planner::so3::toQuaternion(s.start.R), "start.orientation")},
                {"velocity", vec(s.start.v, "start.velocity")},
                {"angular_velocity", vec(s.start.w, "start.angular_velocity")}};

  ojson g = ojson::object();
  g["position"] = vec(s.goal.position, "goal.position");
  g["velocity"] = vec(s.goal.velocity, "goal.velocity");
  if (s.goal.orientation) {
    g["orientation"] = quat(*s.goal.orientation, "goal.orientation");
  }
  g["angular_velocity"] = vec(s.goal.angularVelocity, "goal.angular_velocity");
  g["position_tolerance"] = finite(s.goal.positionTolerance, "goal.position_tolerance");
  g["velocity_tolerance"] = finite(s.goal.velocityTolerance, "goal.velocity_tolerance");
  j["goal"] = g;

  ojson h = ojson::object();
  if (s.horizon.free) {
    h["free"] = true;
    h["min"] = finite(s.horizon.min, "horizon.min");
    h["max"] = finite(s.horizon.max, "horizon.max");
  }
  h["duration"] = finite(s.horizon.duration, "horizon.duration");
  j["horizon"] = h;

  ojson k = ojson::object();
  if (std::isfinite(s.constraints.maxSpeed)) {
    k["max_speed"] = s.constraints.maxSpeed;
  }
  if (s.constraints.maxRate) {
    k["max_rate"] = finite(*s.constraints.maxRate, "constraints.max_rate");
  }
  k["clearance"] = finite(s.constraints.clearance, "constraints.clearance");
  if (s.constraints.fieldOfView) {
    k["field_of_view"] = cone(*s.constraints.fieldOfView, "constraints.field_of_view", "axis");
  }
  if (s.constraints.sunKeepOut) {
    k["sun_keep_out"] = cone(*s.constraints.sunKeepOut, "constraints.sun_keep_out", "direction");
  }
  j["constraints"] = k;

  j["cost"] = {{"model", toString(s.cost.model)}, {"lambda", finite(s.cost.lambda, "cost.lambda")}};

  ojson p = ojson::object();
  p["waypoints"] = s.planner.waypoints;
  p["samples"] = s.planner.samples;
  p["elite_fraction"] = finite(s.planner.eliteFraction, "planner.elite_fraction");
  p["iterations"] = s.planner.iterations;
  p["kl_tolerance"] = finite(s.planner.klTolerance, "planner.kl_tolerance");
  p["smoothing"] = finite(s.planner.smoothing, "planner.smoothing");
  if (s.planner.components == 0) {
    p["components"] = "adaptive";
  } else {
    p["components"] = s.planner.components;
  }
  p["max_components"] = s.planner.maxComponents;
  p["seed"] = s.planner.seed;
  p["threads"] = s.planner.threads;
  p["control_step"] = finite(s.planner.controlStep, "planner.control_step");
  p["seeding"] = planner::toString(s.planner.seeding);
  p["seeding_iterations"] = s.planner.seedingIterations;
  p["seeding_paths"] = s.planner.seedingPaths;
  p["descent_steps"] = s.planner.descentSteps;
  j["planner"] = p;
  if (s.airTable) {
    const AirTableSpec& a = *s.airTable;
    ojson t = ojson::object();
    t["size"] =
        ojson::array({finite(a.size.x(), "air_table.size"), finite(a.size.y(), "air_table.size")});
    t["center"] = ojson::array(
        {finite(a.center.x(), "air_table.center"), finite(a.center.y(), "air_table.center")});
    t["puck_radius"] = finite(a.puckRadius, "air_table.puck_radius");
    if (!a.dockTarget.empty()) {
      t["dock_target"] = a.dockTarget;
    }
    t["max_contact_speed"] = finite(a.maxContactSpeed, "air_table.max_contact_speed");
    j["air_table"] = t;
  }
  return j;
}

std::string toJson(const Scenario& scenario) {
  std::string out;
  pretty(toJsonValue(scenario), 0, out);
  out += "\n";
  return out;
}

void saveScenario(const Scenario& scenario, const std::string& path) {
  std::error_code ec;
  fs::path abs = fs::absolute(fs::path(path), ec);
  if (ec) {
    abs = fs::path(path);
  }
  std::string text;
  try {
    pretty(toJsonValue(scenario, abs.lexically_normal().parent_path().string()), 0, text);
  } catch (const InvalidInput& e) {
    throw ScenarioError(path, e.field(), e.problem());
  }
  text += "\n";
  try {
    writeFileAtomically(path, text);
  } catch (const FileWriteError& e) {
    throw ScenarioError(path, "", e.problem());
  }
}

}  // namespace cubeplan::scene
