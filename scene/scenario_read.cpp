#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "planner/errors.hpp"
#include "planner/spline.hpp"
#include "scene/scenario.hpp"
#include "scene/scenario_detail.hpp"

// Reading scenario files: JSON syntax (with line and column), types and ranges (with the
// field path), then the cross-field checks.

namespace cubeplan::scene {

namespace fs = std::filesystem;
using json = nlohmann::json;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using planner::InvalidInput;
using namespace detail;

namespace {

// ---------------------------------------------------------------------------------------
// Helpers

// "found …" part of a message.
std::string found(const json& v) {
  switch (v.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::boolean:
      return v.get<bool>() ? "true" : "false";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float:
      return "number " + v.dump();
    case json::value_t::string:
      return "string " + jsonQuoted(v.get<std::string>());
    case json::value_t::array:
      return "an array of " + std::to_string(v.size()) + (v.size() == 1 ? " element" : " elements");
    case json::value_t::object:
      return "an object";
    default:
      return v.type_name();
  }
}

// Normalises a vector unless it is already unit to 1e-15, so that normalising twice (a
// file written from normalised values, then read again) leaves the bits unchanged.
template <typename V>
void normaliseIdempotent(V& v) {
  const double n = v.norm();
  if (std::abs(n - 1.0) > 1e-15) {
    v /= n;
  }
}

// ---------------------------------------------------------------------------------------
// SAX parser that builds the document, reports duplicate keys and knows the field path of
// a number that overflows a double (nlohmann's own DOM parser gives no position for it).

class DocumentBuilder {
 public:
  explicit DocumentBuilder(std::vector<std::string>& warnings) : warnings_(warnings) {}

  json root;
  bool failed = false;
  std::size_t errorPosition = 0;
  int errorId = 0;
  std::string errorMessage;
  std::string errorToken;
  std::string errorPath;

  bool null() { return add(nullptr); }
  bool boolean(bool v) { return add(v); }
  bool number_integer(json::number_integer_t v) { return add(v); }
  bool number_unsigned(json::number_unsigned_t v) { return add(v); }
  bool number_float(json::number_float_t v, const json::string_t&) { return add(v); }
  bool string(json::string_t& v) { return add(std::move(v)); }
  bool binary(json::binary_t& v) { return add(json::binary(std::move(v))); }
  bool start_object(std::size_t) { return open(json::object(), true); }
  bool end_object() {
    stack_.pop_back();
    return true;
  }
  bool start_array(std::size_t) { return open(json::array(), false); }
  bool end_array() {
    stack_.pop_back();
    return true;
  }
  bool key(json::string_t& k) {
    Level& top = stack_.back();
    if (top.value->contains(k)) {
      const std::string where = containerPath();
      warnings_.push_back((where.empty() ? std::string("(top level)") : where) +
                          ": duplicate key \"" + k + "\" (the last value is used)");
    }
    top.key = k;
    return true;
  }
  bool parse_error(std::size_t position, const std::string& lastToken, const json::exception& ex) {
    failed = true;
    errorPosition = position;
    errorId = ex.id;
    errorMessage = ex.what();
    errorToken = lastToken;
    errorPath = valuePath();
    return false;
  }

 private:
  struct Level {
    json* value;
    bool object;
    std::string key;
  };
  std::vector<Level> stack_;
  std::vector<std::string>& warnings_;

  json* place(json&& v) {
    if (stack_.empty()) {
      root = std::move(v);
      return &root;
    }
    Level& top = stack_.back();
    if (top.object) {
      json& slot = (*top.value)[top.key];
      slot = std::move(v);
      return &slot;
    }
    top.value->push_back(std::move(v));
    return &top.value->back();
  }
  bool add(json&& v) {
    place(std::move(v));
    return true;
  }
  bool open(json&& v, bool object) {
    json* p = place(std::move(v));
    stack_.push_back({p, object, {}});
    return true;
  }
  // Path of the child currently open (or being parsed, for the last level) at level i.
  std::string childPath(std::string path, std::size_t i, bool last) const {
    const Level& l = stack_[i];
    if (l.object) {
      return join(path, l.key);
    }
    const std::size_t n = l.value->size();
    return index(path, last ? n : (n == 0 ? 0 : n - 1));
  }
  std::string containerPath() const {
    std::string p;
    for (std::size_t i = 0; i + 1 < stack_.size(); ++i) {
      p = childPath(p, i, false);
    }
    return p;
  }
  std::string valuePath() const {
    if (stack_.empty()) {
      return {};
    }
    return childPath(containerPath(), stack_.size() - 1, true);
  }
};

// 1-based line and column of the character at 0-based offset `offset`.
std::pair<int, int> lineColumn(const std::string& text, std::size_t offset) {
  offset = std::min(offset, text.size());
  int line = 1;
  std::size_t lineStart = 0;
  for (std::size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++line;
      lineStart = i + 1;
    }
  }
  return {line, static_cast<int>(offset - lineStart) + 1};
}

json parseDocument(const std::string& text, const std::string& file,
                   std::vector<std::string>& warnings) {
  DocumentBuilder builder(warnings);
  const bool ok = json::sax_parse(text, &builder);
  if (ok && !builder.failed) {
    return std::move(builder.root);
  }
  if (builder.errorId == 406) {  // number overflow
    throw ScenarioError(file,
                        builder.errorPath.empty() ? std::string("(top level)") : builder.errorPath,
                        "expected a finite number, found " + builder.errorToken +
                            " (outside the range of a double)");
  }
  // nlohmann's position is the count of characters read, the offending one included.
  const std::size_t offset = builder.errorPosition == 0 ? 0 : builder.errorPosition - 1;
  const auto [line, column] = lineColumn(text, offset);
  std::string detail = builder.errorMessage;
  const std::size_t col = detail.find("column ");
  const std::size_t colon = detail.find(": ", col == std::string::npos ? 0 : col);
  if (colon != std::string::npos) {
    detail = detail.substr(colon + 2);
  } else if (const std::size_t b = detail.find("] "); b != std::string::npos) {
    detail = detail.substr(b + 2);
  }
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
    detail = "the file is empty";
  }
  throw ScenarioError(file, line, column, "invalid JSON: " + detail);
}

// ---------------------------------------------------------------------------------------
// Typed readers. Every failure names the field path and says what was expected and found.

double readNumber(const Context& c, const json& v, const std::string& path) {
  if (!v.is_number()) {
    fail(c, path, "expected a number, found " + found(v));
  }
  const double d = v.get<double>();
  if (!std::isfinite(d)) {
    fail(c, path, "expected a finite number, found " + found(v));
  }
  return d;
}

double readPositive(const Context& c, const json& v, const std::string& path,
                    const std::string& unit) {
  const double d = readNumber(c, v, path);
  if (!(d > 0.0)) {
    fail(c, path, "expected a positive number" + unit + ", found " + v.dump());
  }
  return d;
}

double readNonNegative(const Context& c, const json& v, const std::string& path,
                       const std::string& unit) {
  const double d = readNumber(c, v, path);
  if (d < 0.0) {
    fail(c, path, "expected a non-negative number" + unit + ", found " + v.dump());
  }
  return d;
}

long long readInteger(const Context& c, const json& v, const std::string& path) {
  if (v.is_number_unsigned()) {
    const auto u = v.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(std::numeric_limits<long long>::max())) {
      fail(c, path, "expected an integer, found " + v.dump() + " (too large)");
    }
    return static_cast<long long>(u);
  }
  if (v.is_number_integer()) {
    return v.get<long long>();
  }
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (std::isfinite(d) && d == std::floor(d) && std::abs(d) < 9.0e15) {
      return static_cast<long long>(d);
    }
  }
  fail(c, path, "expected an integer, found " + found(v));
}

int readInt(const Context& c, const json& v, const std::string& path) {
  const long long i = readInteger(c, v, path);
  if (i < std::numeric_limits<int>::min() || i > std::numeric_limits<int>::max()) {
    fail(c, path, "expected a 32-bit integer, found " + v.dump());
  }
  return static_cast<int>(i);
}

std::uint64_t readUnsigned64(const Context& c, const json& v, const std::string& path) {
  if (v.is_number_unsigned()) {
    return v.get<std::uint64_t>();
  }
  if (v.is_number_integer() && v.get<long long>() >= 0) {
    return static_cast<std::uint64_t>(v.get<long long>());
  }
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (d >= 0.0 && d < 1.8e19 && d == std::floor(d)) {
      return static_cast<std::uint64_t>(d);
    }
  }
  fail(c, path, "expected an integer from 0 to 18446744073709551615, found " + found(v));
}

std::string readString(const Context& c, const json& v, const std::string& path) {
  if (!v.is_string()) {
    fail(c, path, "expected a string, found " + found(v));
  }
  return v.get<std::string>();
}

bool readBool(const Context& c, const json& v, const std::string& path) {
  if (!v.is_boolean()) {
    fail(c, path, "expected true or false, found " + found(v));
  }
  return v.get<bool>();
}

Vector3d readVector(const Context& c, const json& v, const std::string& path,
                    const std::string& what) {
  if (!v.is_array() || v.size() != 3) {
    fail(c, path, "expected an array of 3 numbers " + what + ", found " + found(v));
  }
  Vector3d r;
  for (std::size_t i = 0; i < 3; ++i) {
    r[static_cast<Eigen::Index>(i)] = readNumber(c, v[i], index(path, i));
  }
  return r;
}

Vector3d readPositiveVector(const Context& c, const json& v, const std::string& path,
                            const std::string& what, const std::string& unit) {
  const Vector3d r = readVector(c, v, path, what);
  for (std::size_t i = 0; i < 3; ++i) {
    if (!(r[static_cast<Eigen::Index>(i)] > 0.0)) {
      fail(c, index(path, i), "expected a positive number (" + unit + "), found " + v[i].dump());
    }
  }
  return r;
}

Vector3d readDirection(const Context& c, const json& v, const std::string& path,
                       const std::string& frame) {
  Vector3d r = readVector(c, v, path, "(a direction in " + frame + " axes)");
  if (!(r.norm() > 1e-12)) {
    fail(c, path, "expected a non-zero direction, found [0, 0, 0]");
  }
  normaliseIdempotent(r);
  return r;
}

Quaterniond readQuaternion(const Context& c, const json& v, const std::string& path) {
  if (!v.is_array() || v.size() != 4) {
    fail(c, path, "expected a quaternion [qw, qx, qy, qz] (4 numbers), found " + found(v));
  }
  double q[4];
  for (std::size_t i = 0; i < 4; ++i) {
    q[i] = readNumber(c, v[i], index(path, i));
  }
  Eigen::Vector4d coeffs(q[1], q[2], q[3], q[0]);  // Eigen order x, y, z, w
  const double n = coeffs.norm();
  if (!(n > 1e-12)) {
    fail(c, path, "expected a non-zero quaternion [qw, qx, qy, qz], found " + v.dump());
  }
  normaliseIdempotent(coeffs);
  Quaterniond r;
  r.coeffs() = coeffs;
  return r;
}

// An object being read: remembers which keys were used, reports the others.
class Object {
 public:
  Object(Context& c, const json& j, std::string path) : c_(c), j_(j), path_(std::move(path)) {
    if (!j.is_object()) {
      fail(c, path_.empty() ? std::string("(top level)") : path_,
           "expected an object, found " + found(j));
    }
  }

  std::string at(const std::string& key) const { return join(path_, key); }
  const std::string& path() const { return path_; }

  /// The value, or nullptr when absent or null.
  const json* optional(const std::string& key) {
    used_.insert(key);
    const auto it = j_.find(key);
    if (it == j_.end() || it->is_null()) {
      return nullptr;
    }
    return &*it;
  }
  const json& required(const std::string& key, const std::string& expected) {
    used_.insert(key);
    const auto it = j_.find(key);
    if (it == j_.end()) {
      fail(c_, at(key), "required field is missing (expected " + expected + ")");
    }
    return *it;
  }
  /// A known field that the current settings do not use: a warning.
  void unused(const std::string& key, const std::string& why) {
    if (j_.contains(key)) {
      used_.insert(key);
      c_.warnings.push_back(at(key) + ": " + why + " (ignored)");
    }
  }
  void finish() {
    for (const auto& [key, value] : j_.items()) {
      if (!used_.contains(key)) {
        c_.warnings.push_back(at(key) + ": unknown field (ignored)");
      }
    }
  }

  double number(const std::string& key, double fallback) {
    const json* v = optional(key);
    return v ? readNumber(c_, *v, at(key)) : fallback;
  }
  double positive(const std::string& key, double fallback, const std::string& unit) {
    const json* v = optional(key);
    return v ? readPositive(c_, *v, at(key), unit) : fallback;
  }
  double nonNegative(const std::string& key, double fallback, const std::string& unit) {
    const json* v = optional(key);
    return v ? readNonNegative(c_, *v, at(key), unit) : fallback;
  }
  int integer(const std::string& key, int fallback) {
    const json* v = optional(key);
    return v ? readInt(c_, *v, at(key)) : fallback;
  }
  std::string string(const std::string& key, const std::string& fallback) {
    const json* v = optional(key);
    return v ? readString(c_, *v, at(key)) : fallback;
  }
  Vector3d vector(const std::string& key, const Vector3d& fallback, const std::string& what) {
    const json* v = optional(key);
    return v ? readVector(c_, *v, at(key), what) : fallback;
  }
  Vector3d requiredVector(const std::string& key, const std::string& what) {
    return readVector(c_, required(key, "an array of 3 numbers " + what), at(key), what);
  }

 private:
  Context& c_;
  const json& j_;
  std::string path_;
  std::set<std::string> used_;
};

// ---------------------------------------------------------------------------------------
// Sections

VehicleSpec readVehicle(Context& c, const json& j) {
  Object o(c, j, "vehicle");
  VehicleSpec v;
  v.thrusters = o.string("thrusters", v.thrusters);
  const auto presets = thrusterPresetNames();
  if (v.thrusters != "custom" &&
      std::find(presets.begin(), presets.end(), v.thrusters) == presets.end()) {
    fail(c, o.at("thrusters"),
         "expected one of \"acs+z\", \"acs-x\", \"vacco\", \"t10\", \"airtable\", \"custom\", "
         "found " +
             jsonQuoted(v.thrusters));
  }
  if (v.thrusters == "custom") {
    Object cl(c,
              o.required("custom_layout",
                         "an object with \"thrusters\" (and optionally "
                         "\"acs\", \"max_rate\") for \"thrusters\": \"custom\""),
              o.at("custom_layout"));
    const json& list = cl.required("thrusters", "an array of thrusters");
    if (!list.is_array()) {
      fail(c, cl.at("thrusters"), "expected an array of thrusters, found " + found(list));
    }
    for (std::size_t i = 0; i < list.size(); ++i) {
      Object t(c, list[i], index(cl.at("thrusters"), i));
      planner::Thruster th;
      th.name = t.string("name", "thruster_" + std::to_string(i + 1));
      th.position = t.requiredVector("position", "[x, y, z] in m, body axes");
      th.direction = t.requiredVector("direction", "[x, y, z], the push direction, body axes");
      th.maxThrust =
          readNumber(c, t.required("max_thrust", "a positive number in N"), t.at("max_thrust"));
      th.minThrust = t.number("min_thrust", 0.0);
      t.finish();
      v.custom.push_back(th);
    }
    if (const json* acs = cl.optional("acs")) {
      Object a(c, *acs, cl.at("acs"));
      planner::AttitudeControl ac;
      ac.maxTorque =
          readNumber(c, a.required("max_torque", "a positive number in N·m"), a.at("max_torque"));
      ac.maxRate =
          readNumber(c, a.required("max_rate", "a positive number in rad/s"), a.at("max_rate"));
      a.finish();
      v.customAcs = ac;
    }
    v.customMaxRate = cl.number("max_rate", v.customMaxRate);
    cl.finish();
  } else {
    o.unused("custom_layout", "used only with \"thrusters\": \"custom\"");
  }
  v.body.mass = o.positive("mass", v.body.mass, " (kg)");
  if (const json* in = o.optional("inertia")) {
    v.body.inertia = readPositiveVector(c, *in, o.at("inertia"), "[Jx, Jy, Jz] in kg·m²", "kg·m²");
  }
  if (const json* s = o.optional("size")) {
    v.body.size = readPositiveVector(c, *s, o.at("size"), "[dx, dy, dz] in m", "m");
  }
  o.finish();
  return v;  // the values' rules: scene::validate
}

planner::Environment readEnvironment(Context& c, const json& j) {
  Object o(c, j, "environment");
  planner::Environment e;
  const std::string model = o.string("model", "hcw");
  if (model == "hcw") {
    e.model = planner::Environment::Model::Hcw;
  } else if (model == "gravity") {
    e.model = planner::Environment::Model::Gravity;
  } else if (model == "none") {
    e.model = planner::Environment::Model::None;
  } else if (model == "polyhedron") {
    e.model = planner::Environment::Model::Polyhedron;
  } else {
    fail(c, o.at("model"),
         "expected one of \"hcw\", \"gravity\", \"polyhedron\", \"none\", found " +
             jsonQuoted(model));
  }
  e.orbitRate = o.number("orbit_rate", e.orbitRate);
  e.gravity = o.vector("gravity", e.gravity, "[gx, gy, gz] in m/s²");
  e.viscousFriction = o.number("viscous_friction", e.viscousFriction);
  e.tilt = o.vector("tilt", e.tilt, "[ax, ay, 0] in m/s², the in-plane gravity of the tilt");
  // Polyhedron: the mesh obstacle's name (checked against the obstacles when the problem
  // is built), its density or G M, and the body's spin in frame axes.
  e.body = o.string("body", e.body);
  e.density = o.number("density", e.density);
  e.gm = o.number("gm", e.gm);
  e.spin = o.vector("spin", e.spin, "[ωx, ωy, ωz] in rad/s, the body's rotation in frame axes");
  o.finish();
  try {
    e.validate("environment");
  } catch (const InvalidInput& ex) {
    rethrow(c, ex, "");
  }
  return e;
}

ObstacleSpec readObstacle(Context& c, const json& j, std::size_t i) {
  Object o(c, j, index("obstacles", i));
  ObstacleSpec s;
  if (const json* n = o.optional("name")) {
    s.name = readString(c, *n, o.at("name"));
    if (s.name.empty()) {
      fail(c, o.at("name"), "expected a non-empty name, found \"\"");
    }
  } else {
    s.name = "obstacle_" + std::to_string(i);
  }
  const json& shape = o.required("shape", "\"box\", \"sphere\" or \"mesh\"");
  const std::string kind = readString(c, shape, o.at("shape"));
  if (kind == "box") {
    s.shape = ObstacleSpec::Shape::Box;
    s.size = readPositiveVector(c, o.required("size", "the full extents [dx, dy, dz] in m"),
                                o.at("size"), "(the full extents [dx, dy, dz] in m)", "m");
  } else if (kind == "sphere") {
    s.shape = ObstacleSpec::Shape::Sphere;
    s.radius =
        readPositive(c, o.required("radius", "a positive number in m"), o.at("radius"), " (m)");
  } else if (kind == "mesh") {
    s.shape = ObstacleSpec::Shape::Mesh;
    s.mesh = readString(c, o.required("mesh", "the path of a mesh file"), o.at("mesh"));
    if (s.mesh.empty()) {
      fail(c, o.at("mesh"), "expected the path of a mesh file, found \"\"");
    }
    s.scale = o.positive("scale", 1.0, " (mesh units to m)");
    const fs::path resolved = resolvePath(c.base, s.mesh);
    s.meshResolved = resolved.string();
    std::error_code ec;
    if (!fs::exists(resolved, ec)) {
      fail(
          c, o.at("mesh"),
          "mesh file not found: " + s.meshResolved +
              (fs::path(s.mesh).is_relative() ? " (relative paths start at " + c.base.string() + ")"
                                              : std::string()));
    }
    if (!fs::is_regular_file(resolved, ec)) {
      fail(c, o.at("mesh"),
           "expected a mesh file, found a directory or special file: " + s.meshResolved);
    }
  } else {
    fail(c, o.at("shape"), "expected \"box\", \"sphere\" or \"mesh\", found " + jsonQuoted(kind));
  }
  const std::string notUsed = std::string("not used by a ") + kind;
  if (s.shape != ObstacleSpec::Shape::Box) {
    o.unused("size", notUsed);
  }
  if (s.shape != ObstacleSpec::Shape::Sphere) {
    o.unused("radius", notUsed);
  }
  if (s.shape != ObstacleSpec::Shape::Mesh) {
    o.unused("mesh", notUsed);
    o.unused("scale", notUsed);
  }
  s.position = o.requiredVector("position", "[x, y, z] in m");
  if (const json* q = o.optional("orientation")) {
    s.orientation = readQuaternion(c, *q, o.at("orientation"));
  }
  o.finish();
  return s;
}

planner::State readStart(Context& c, const json& j) {
  Object o(c, j, "start");
  planner::State s;
  s.x = o.requiredVector("position", "[x, y, z] in m");
  if (const json* q = o.optional("orientation")) {
    s.R = readQuaternion(c, *q, o.at("orientation")).toRotationMatrix();
  }
  s.v = o.vector("velocity", s.v, "[vx, vy, vz] in m/s");
  s.w = o.vector("angular_velocity", s.w, "[wx, wy, wz] in rad/s, body axes");
  o.finish();
  return s;
}

GoalSpec readGoal(Context& c, const json& j) {
  Object o(c, j, "goal");
  GoalSpec g;
  g.position = o.requiredVector("position", "[x, y, z] in m");
  g.velocity = o.vector("velocity", g.velocity, "[vx, vy, vz] in m/s");
  if (const json* q = o.optional("orientation")) {
    g.orientation = readQuaternion(c, *q, o.at("orientation"));
  }
  g.angularVelocity =
      o.vector("angular_velocity", g.angularVelocity, "[wx, wy, wz] in rad/s, body axes");
  g.positionTolerance = o.positive("position_tolerance", g.positionTolerance, " (m)");
  g.velocityTolerance = o.positive("velocity_tolerance", g.velocityTolerance, " (m/s)");
  o.finish();
  return g;
}

HorizonSpec readHorizon(Context& c, const json& j) {
  Object o(c, j, "horizon");
  HorizonSpec h;
  if (const json* f = o.optional("free")) {
    h.free = readBool(c, *f, o.at("free"));
  }
  if (!h.free) {
    h.duration = o.positive("duration", h.duration, " (s)");
    o.unused("min", "used only with \"free\": true");
    o.unused("max", "used only with \"free\": true");
  } else {
    h.max = readPositive(c, o.required("max", "the longest horizon in s"), o.at("max"), " (s)");
    h.min = o.nonNegative("min", 0.0, " (s)");
    if (h.min > h.max) {
      fail(c, o.at("min"),
           "expected at most horizon.max = " + show(h.max) + " s, found " + show(h.min));
    }
    if (const json* d = o.optional("duration")) {
      h.duration = readPositive(c, *d, o.at("duration"), " (s)");
      if (h.duration < h.min || h.duration > h.max) {
        fail(c, o.at("duration"),
             "expected the initial guess within [min, max] = [" + show(h.min) + ", " + show(h.max) +
                 "] s, found " + show(h.duration));
      }
    } else {
      h.duration = std::clamp(300.0, h.min, h.max);
    }
  }
  o.finish();
  return h;
}

ConeSpec readCone(Context& c, const json& j, const std::string& path, const std::string& axisKey) {
  Object o(c, j, path);
  ConeSpec cone;
  cone.axis =
      readDirection(c, o.required(axisKey, "a frame direction [x, y, z]"), o.at(axisKey), "frame");
  const double deg =
      readNumber(c, o.required("half_angle_deg", "the half-angle in degrees, in (0, 180)"),
                 o.at("half_angle_deg"));
  if (!(deg > 0.0 && deg < 180.0)) {
    fail(c, o.at("half_angle_deg"),
         "expected a half-angle in degrees strictly between 0 and 180, found " + show(deg));
  }
  cone.halfAngle = deg * kDegree;
  cone.sensor =
      readDirection(c, o.required("sensor", "a body direction [x, y, z]"), o.at("sensor"), "body");
  o.finish();
  return cone;
}

ConstraintSpec readConstraints(Context& c, const json& j) {
  Object o(c, j, "constraints");
  ConstraintSpec s;
  s.maxSpeed = o.positive("max_speed", s.maxSpeed, " (m/s)");
  if (const json* r = o.optional("max_rate")) {
    s.maxRate = readPositive(c, *r, o.at("max_rate"), " (rad/s)");
  }
  s.clearance = o.nonNegative("clearance", s.clearance, " (m)");
  if (const json* f = o.optional("field_of_view")) {
    s.fieldOfView = readCone(c, *f, o.at("field_of_view"), "axis");
  }
  if (const json* f = o.optional("sun_keep_out")) {
    s.sunKeepOut = readCone(c, *f, o.at("sun_keep_out"), "direction");
  }
  o.finish();
  return s;
}

CostSpec readCost(Context& c, const json& j) {
  Object o(c, j, "cost");
  CostSpec s;
  const std::string model = o.string("model", "thrust_torque");
  if (model == "thrust_torque") {
    s.model = CostModel::ThrustTorque;
  } else if (model == "fuel") {
    s.model = CostModel::Fuel;
  } else if (model == "time_fuel") {
    s.model = CostModel::TimeFuel;
  } else {
    fail(c, o.at("model"),
         "expected one of \"thrust_torque\", \"fuel\", \"time_fuel\", found " + jsonQuoted(model));
  }
  s.lambda = o.positive("lambda", s.lambda, " (weight of ‖u‖₁ against time)");
  o.finish();
  return s;
}

PlannerSpec readPlanner(Context& c, const json& j) {
  Object o(c, j, "planner");
  PlannerSpec p;
  p.waypoints = o.integer("waypoints", p.waypoints);
  if (p.waypoints < 0 || p.waypoints > planner::PositionSplineModel::kMaxWaypoints) {
    fail(c, o.at("waypoints"),
         "expected an integer from 0 to " +
             std::to_string(planner::PositionSplineModel::kMaxWaypoints) + ", found " +
             std::to_string(p.waypoints));
  }
  p.samples = o.integer("samples", p.samples);
  p.eliteFraction = o.number("elite_fraction", p.eliteFraction);
  p.iterations = o.integer("iterations", p.iterations);
  p.klTolerance = o.number("kl_tolerance", p.klTolerance);
  p.smoothing = o.number("smoothing", p.smoothing);
  if (const json* k = o.optional("components")) {
    if (k->is_string()) {
      if (k->get<std::string>() != "adaptive") {
        fail(c, o.at("components"), "expected an integer ≥ 1 or \"adaptive\", found " + found(*k));
      }
      p.components = 0;
    } else {
      if (!k->is_number()) {
        fail(c, o.at("components"), "expected an integer ≥ 1 or \"adaptive\", found " + found(*k));
      }
      p.components = readInt(c, *k, o.at("components"));
      if (p.components < 1) {
        fail(c, o.at("components"),
             "expected an integer ≥ 1 or \"adaptive\", found " + std::to_string(p.components));
      }
    }
  }
  p.maxComponents = o.integer("max_components", p.maxComponents);
  if (const json* s = o.optional("seed")) {
    p.seed = readUnsigned64(c, *s, o.at("seed"));
  }
  p.threads = o.integer("threads", p.threads);
  p.controlStep = o.positive("control_step", p.controlStep, " (s)");
  const std::string seeding = o.string("seeding", planner::toString(p.seeding));
  if (seeding == "none") {
    p.seeding = planner::SeedingMethod::None;
  } else if (seeding == "rrt_star") {
    p.seeding = planner::SeedingMethod::RrtStar;
  } else {
    fail(c, o.at("seeding"), "expected \"none\" or \"rrt_star\", found " + jsonQuoted(seeding));
  }
  p.seedingIterations = o.integer("seeding_iterations", p.seedingIterations);
  p.seedingPaths = o.integer("seeding_paths", p.seedingPaths);
  p.descentSteps = o.integer("descent_steps", p.descentSteps);
  o.finish();
  return p;  // the values' rules: scene::validate
}

Eigen::Vector2d readPair(const Context& c, const json& v, const std::string& path,
                         const std::string& what) {
  if (!v.is_array() || v.size() != 2) {
    fail(c, path, "expected an array of 2 numbers " + what + ", found " + found(v));
  }
  return Eigen::Vector2d(readNumber(c, v[0], path + "[0]"), readNumber(c, v[1], path + "[1]"));
}

AirTableSpec readAirTable(Context& c, const json& j) {
  Object o(c, j, "air_table");
  AirTableSpec a;
  if (const json* v = o.optional("size")) {
    a.size = readPair(c, *v, o.at("size"), "[dx, dy] in m");
    if (!(a.size.x() > 0.0 && a.size.y() > 0.0)) {
      fail(c, o.at("size"), "expected positive extents in m");
    }
  }
  if (const json* v = o.optional("center")) {
    a.center = readPair(c, *v, o.at("center"), "[x, y] in m");
  }
  a.puckRadius = o.positive("puck_radius", a.puckRadius, " (m)");
  a.dockTarget = o.string("dock_target", "");
  a.maxContactSpeed = o.positive("max_contact_speed", a.maxContactSpeed, " (m/s)");
  o.finish();
  return a;
}

Scenario readScenario(Context& c, const json& root, const std::string& defaultName) {
  if (!root.is_object()) {
    fail(c, "", "expected a JSON object at the top level, found " + found(root));
  }
  Object top(c, root, "");
  Scenario s;
  {
    const json* v = top.optional("cubeplan_scenario");
    if (!v) {
      fail(c, "cubeplan_scenario",
           "required field is missing (a scenario file starts with \"cubeplan_scenario\": " +
               std::to_string(kScenarioVersion) + ", the format version)");
    }
    s.version = readInt(c, *v, "cubeplan_scenario");
    if (s.version < 1) {
      fail(c, "cubeplan_scenario",
           "expected a format version ≥ 1, found " + std::to_string(s.version));
    }
    if (s.version > kScenarioVersion) {
      fail(c, "cubeplan_scenario",
           "format version " + std::to_string(s.version) + " is newer than the newest supported (" +
               std::to_string(kScenarioVersion) + "); update CubePlan");
    }
  }
  s.name = top.string("name", defaultName);
  s.description = top.string("description", "");
  if (const json* v = top.optional("vehicle")) {
    s.vehicle = readVehicle(c, *v);
  }
  if (const json* e = top.optional("environment")) {
    s.environment = readEnvironment(c, *e);
  }
  if (const json* list = top.optional("obstacles")) {
    if (!list->is_array()) {
      fail(c, "obstacles", "expected an array of obstacles, found " + found(*list));
    }
    std::map<std::string, std::size_t> names;
    for (std::size_t i = 0; i < list->size(); ++i) {
      ObstacleSpec ob = readObstacle(c, (*list)[i], i);
      const auto [it, inserted] = names.emplace(ob.name, i);
      if (!inserted) {
        fail(c, index("obstacles", i) + ".name",
             "expected a unique name, found " + jsonQuoted(ob.name) + " (also obstacles[" +
                 std::to_string(it->second) + "])");
      }
      s.obstacles.push_back(std::move(ob));
    }
  }
  s.start = readStart(c, top.required("start", "an object with at least \"position\""));
  s.goal = readGoal(c, top.required("goal", "an object with at least \"position\""));
  if (const json* h = top.optional("horizon")) {
    s.horizon = readHorizon(c, *h);
  }
  if (const json* k = top.optional("constraints")) {
    s.constraints = readConstraints(c, *k);
  }
  if (const json* k = top.optional("cost")) {
    s.cost = readCost(c, *k);
  }
  if (const json* p = top.optional("planner")) {
    s.planner = readPlanner(c, *p);
  }
  if (const json* a = top.optional("air_table")) {
    s.airTable = readAirTable(c, *a);
  }
  top.finish();

  // Every rule about the values, alone and together: the first issue, with the file.
  const std::vector<ValidationIssue> issues = validate(s);
  if (!issues.empty()) {
    fail(c, issues.front().field, issues.front().problem);
  }
  return s;
}

LoadResult parseWithContext(const std::string& text, const std::string& sourceName,
                            const fs::path& base, const std::string& defaultName) {
  LoadResult r;
  Context c{sourceName, base, r.warnings};
  const json doc = parseDocument(text, sourceName, r.warnings);
  r.scenario = readScenario(c, doc, defaultName);
  r.scenario.sourcePath = sourceName;
  return r;
}

// ---------------------------------------------------------------------------------------
// Files

std::string readFile(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    throw ScenarioError(path, "", "cannot read: is a directory");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int err = errno;
    throw ScenarioError(
        path, "", std::string("cannot open: ") + (err ? std::strerror(err) : "unknown error"));
  }
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) {
    throw ScenarioError(path, "", "cannot read the file");
  }
  return s.str();
}

}  // namespace

// ---------------------------------------------------------------------------------------
// Public API

LoadResult parseScenario(const std::string& jsonText, const std::string& sourceName,
                         const std::string& baseDirectory) {
  std::error_code ec;
  fs::path base = baseDirectory.empty() ? fs::current_path(ec) : fs::path(baseDirectory);
  return parseWithContext(jsonText, sourceName, base, fs::path(sourceName).stem().string());
}

LoadResult loadScenario(const std::string& path) {
  const std::string text = readFile(path);
  std::error_code ec;
  fs::path abs = fs::absolute(fs::path(path), ec);
  if (ec) {
    abs = fs::path(path);
  }
  abs = abs.lexically_normal();
  LoadResult r = parseWithContext(text, path, abs.parent_path(), abs.stem().string());
  r.scenario.sourcePath = abs.string();
  return r;
}

}  // namespace cubeplan::scene
