#include "scene/scenario.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>
#include <sstream>

#include "planner/cross_entropy.hpp"
#include "planner/errors.hpp"
#include "planner/inversion.hpp"
#include "planner/planar.hpp"
#include "planner/so3.hpp"
#include "planner/spline.hpp"
#include "scene/atomic_file.hpp"
#include "scene/collision_world.hpp"
#include "scene/mesh.hpp"
#include "scene/mesh_repository.hpp"

namespace cubeplan::scene {

namespace fs = std::filesystem;
using json = nlohmann::json;
using ojson = nlohmann::ordered_json;
using Eigen::Quaterniond;
using Eigen::Vector3d;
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
    : std::runtime_error(composeMessage(file, field, problem)),
      file_(file),
      field_(field),
      problem_(problem) {}

ScenarioError::ScenarioError(const std::string& file, int line, int column,
                             const std::string& problem)
    : std::runtime_error((file.empty() ? std::string("<scenario>") : file) + ":" +
                         std::to_string(line) + ":" + std::to_string(column) + ": " + problem),
      file_(file),
      problem_(problem),
      line_(line),
      column_(column) {}

namespace {

// ---------------------------------------------------------------------------------------
// Helpers

constexpr double kDegree = std::numbers::pi / 180.0;

std::string show(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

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

struct Context {
  std::string file;
  fs::path base;
  std::vector<std::string>& warnings;
};

[[noreturn]] void fail(const Context& c, const std::string& path, const std::string& problem) {
  throw ScenarioError(c.file, path, problem);
}

// Rethrows a planner validation error with the file, prefixing the field path.
[[noreturn]] void rethrow(const Context& c, const InvalidInput& e, const std::string& prefix,
                          const std::map<std::string, std::string>& rename = {}) {
  std::string field = e.field();
  std::string problem = e.what();
  if (problem.rfind(field + ": ", 0) == 0) {
    problem = problem.substr(field.size() + 2);
  }
  if (const auto it = rename.find(field); it != rename.end()) {
    field = it->second;
  } else if (!prefix.empty()) {
    field = prefix + "." + field;
  }
  fail(c, field, problem);
}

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
  try {
    v.body.validate("vehicle");
  } catch (const InvalidInput& e) {
    rethrow(c, e, "");
  }
  try {
    (void)v.layout();
  } catch (const InvalidInput& e) {
    rethrow(c, e, "vehicle.custom_layout");
  }
  return v;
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

fs::path resolvePath(const fs::path& base, const std::string& p) {
  fs::path path(p);
  if (path.is_relative()) {
    path = base / path;
  }
  std::error_code ec;
  fs::path abs = fs::absolute(path, ec);
  return (ec ? path : abs).lexically_normal();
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
  o.finish();

  planner::CrossEntropySettings ce;
  ce.samples = p.samples;
  ce.eliteFraction = p.eliteFraction;
  ce.maxIterations = p.iterations;
  ce.klTolerance = p.klTolerance;
  ce.smoothing = p.smoothing;
  ce.components = p.components;
  ce.maxComponents = p.maxComponents;
  ce.minElite = 1;  // not a scenario setting
  ce.seed = p.seed;
  ce.threads = p.threads;
  try {
    ce.validate();
    planner::SeedingSettings seed;
    seed.method = p.seeding;
    seed.iterations = p.seedingIterations;
    seed.paths = p.seedingPaths;
    seed.validate();
  } catch (const InvalidInput& e) {
    rethrow(c, e, "", {{"planner.max_iterations", "planner.iterations"}});
  }
  return p;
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

// Planar mode: the obstacles must have a footprint, start and goal must lie on the table,
// be planar, and the layout must control x, y and θ.
void checkAirTable(const Context& c, const Scenario& s) {
  const AirTableSpec& a = *s.airTable;
  bool dockFound = a.dockTarget.empty();
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    const ObstacleSpec& o = s.obstacles[i];
    if (o.shape == ObstacleSpec::Shape::Mesh) {
      fail(c, index("obstacles", i) + ".shape",
           "the air table takes spheres (pucks) and boxes (footprints), found a mesh");
    }
    if (o.shape == ObstacleSpec::Shape::Box &&
        std::abs(o.orientation.normalized().toRotationMatrix()(2, 2) - 1.0) > 1e-9) {
      fail(c, index("obstacles", i) + ".orientation",
           "on the air table a box may only be turned about z");
    }
    dockFound = dockFound || o.name == a.dockTarget;
  }
  if (!dockFound) {
    fail(c, "air_table.dock_target", "no obstacle is named " + jsonQuoted(a.dockTarget));
  }
  const Eigen::Vector2d lo = a.center - 0.5 * a.size, hi = a.center + 0.5 * a.size;
  auto onTable = [&](const Vector3d& x, const char* field) {
    if (x.x() - a.puckRadius < lo.x() || x.x() + a.puckRadius > hi.x() ||
        x.y() - a.puckRadius < lo.y() || x.y() + a.puckRadius > hi.y()) {
      std::ostringstream m;
      m << "outside the air table: the puck (radius " << a.puckRadius << " m) at (" << x.x() << ", "
        << x.y() << ") must lie within x ∈ [" << lo.x() << ", " << hi.x() << "], y ∈ [" << lo.y()
        << ", " << hi.y() << "] m";
      fail(c, field, m.str());
    }
  };
  onTable(s.start.x, "start.position");
  onTable(s.goal.position, "goal.position");
  if (!a.dockTarget.empty() && s.goal.velocity.norm() > a.maxContactSpeed) {
    std::ostringstream m;
    m << "the contact speed " << s.goal.velocity.norm()
      << " m/s exceeds air_table.max_contact_speed = " << a.maxContactSpeed << " m/s";
    fail(c, "goal.velocity", m.str());
  }
  try {
    planner::PlanningProblem p;
    p.layout = s.vehicle.layout();
    p.environment = s.environment;
    p.boundary.start = s.start;
    p.boundary.goalPosition = s.goal.position;
    p.boundary.goalVelocity = s.goal.velocity;
    p.boundary.goalRate = s.goal.angularVelocity;
    p.goalAttitudeFree = !s.goal.orientation.has_value();
    if (s.goal.orientation) {
      p.boundary.goalAttitude = s.goal.orientation->normalized().toRotationMatrix();
    }
    if (s.horizon.free) {
      p.freeHorizon = planner::HorizonRange{s.horizon.min, s.horizon.max};
    }
    planner::validatePlanar(p);
  } catch (const InvalidInput& e) {
    rethrow(c, e, "");
  }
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

  // Cross-field checks, with the planner's own messages.
  try {
    planner::BoundaryConditions bc;
    bc.start = s.start;
    bc.goalPosition = s.goal.position;
    bc.goalVelocity = s.goal.velocity;
    if (s.goal.orientation) {
      bc.goalAttitude = s.goal.orientation->toRotationMatrix();
    }
    bc.goalRate = s.goal.angularVelocity;
    bc.validate();
  } catch (const InvalidInput& e) {
    rethrow(c, e, "");
  }
  try {
    planner::GeneratorOptions g;
    g.horizon = s.horizon.free && s.horizon.min > 0.0 ? s.horizon.min : s.horizon.duration;
    g.waypoints = s.planner.waypoints;
    g.controlStep = s.planner.controlStep;
    g.validate();
  } catch (const InvalidInput& e) {
    rethrow(c, e, "",
            {{"horizon", s.horizon.free ? "horizon.min" : "horizon.duration"},
             {"waypoints", "planner.waypoints"},
             {"control_step", "planner.control_step"}});
  }
  if (s.airTable) {
    checkAirTable(c, s);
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

std::string sourceResources() {
#ifdef CUBEPLAN_SOURCE_RESOURCES
  return CUBEPLAN_SOURCE_RESOURCES;
#else
  // scene/scenario.cpp → <source>/resources
  return (fs::path(__FILE__).parent_path().parent_path() / "resources").lexically_normal().string();
#endif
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
    throw ScenarioError(path, e.field(), std::string(e.what()).substr(e.field().size() + 2));
  }
  text += "\n";
  try {
    writeFileAtomically(path, text);
  } catch (const FileWriteError& e) {
    throw ScenarioError(path, "", std::string(e.what()).substr(path.size() + 2));
  }
}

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

std::string resourceDirectory() {
  if (const char* env = std::getenv("CUBEPLAN_RESOURCES"); env && *env) {
    return env;
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed =
        (exe.parent_path() / ".." / "share" / "cubeplan" / "resources").lexically_normal();
    if (fs::is_directory(installed / "scenarios", ec)) {
      return installed.string();
    }
  }
  return sourceResources();
}

std::vector<std::string> builtinScenarioNames() {
  const fs::path dir = fs::path(resourceDirectory()) / "scenarios";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw ScenarioError(dir.string(), "",
                        "built-in scenario directory not found (set CUBEPLAN_RESOURCES to the "
                        "resources directory)");
  }
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.path().extension() == ".json" && entry.is_regular_file(ec)) {
      names.push_back(entry.path().stem().string());
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

LoadResult loadBuiltinScenario(const std::string& name) {
  const std::vector<std::string> names = builtinScenarioNames();
  const fs::path file = fs::path(resourceDirectory()) / "scenarios" / (name + ".json");
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string list;
    for (const auto& n : names) {
      list += (list.empty() ? "" : ", ") + n;
    }
    throw ScenarioError(
        file.string(), "",
        "unknown built-in scenario " + jsonQuoted(name) + " (available: " + list + ")");
  }
  return loadScenario(file.string());
}

}  // namespace cubeplan::scene
