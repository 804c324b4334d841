#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "planner/errors.hpp"
#include "planner/so3.hpp"
#include "scene/collision_world.hpp"
#include "scene/mesh.hpp"
#include "scene/scenario.hpp"

namespace fs = std::filesystem;
using cubeplan::scene::CostModel;
using cubeplan::scene::LoadResult;
using cubeplan::scene::ObstacleSpec;
using cubeplan::scene::Scenario;
using cubeplan::scene::ScenarioError;
using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using json = nlohmann::json;

namespace {

const std::string kFile = "test.json";
const double kInf = std::numeric_limits<double>::infinity();

// A scratch directory holding "rock.stl" (a unit box), the base of relative mesh paths.
const fs::path& scratch() {
  static const fs::path dir = [] {
    const fs::path d =
        fs::temp_directory_path() / ("cubeplan_scenario_test_" + std::to_string(::getpid()));
    fs::create_directories(d);
    cubeplan::scene::writeBinaryStl(cubeplan::scene::makeBoxMesh(Vector3d::Ones()),
                                    (d / "rock.stl").string());
    return d;
  }();
  static const struct Remover {
    fs::path path;
    ~Remover() {
      std::error_code ignored;
      fs::remove_all(path, ignored);
    }
  } remover{dir};
  return dir;
}

json minimal() {
  return {{"cubeplan_scenario", 1},
          {"start", {{"position", {0.0, 0.0, 0.0}}}},
          {"goal", {{"position", {1.0, 0.0, 0.0}}}}};
}

// Every field, non-default values.
json full() {
  return json::parse(R"({
    "cubeplan_scenario": 1,
    "name": "full",
    "description": "every field",
    "vehicle": {
      "thrusters": "custom",
      "custom_layout": {
        "thrusters": [
          {"name": "a", "position": [0, 0, -0.15], "direction": [0, 0, 2], "max_thrust": 0.05,
           "min_thrust": 0.001},
          {"name": "b", "position": [0, 0, 0.15], "direction": [0, 0, -1], "max_thrust": 0.04}
        ],
        "acs": {"max_torque": 0.002, "max_rate": 0.4},
        "max_rate": 0.3
      },
      "mass": 4.5, "inertia": [0.04, 0.05, 0.02], "size": [0.1, 0.2, 0.3]
    },
    "environment": {"model": "gravity", "orbit_rate": 0.002, "gravity": [0, 0, -2e-4]},
    "obstacles": [
      {"name": "box", "shape": "box", "size": [1, 2, 3], "position": [5, 0, 0],
       "orientation": [0.9, 0.1, 0.2, 0.3]},
      {"name": "ball", "shape": "sphere", "radius": 0.7, "position": [0, 5, 0]},
      {"name": "rock", "shape": "mesh", "mesh": "rock.stl", "scale": 1000,
       "position": [0, 0, -5000], "orientation": [0, 0, 0, 1]}
    ],
    "start": {"position": [0.1, 0.2, 0.3], "orientation": [0.5, 0.5, 0.5, 0.5],
              "velocity": [0.01, 0, 0], "angular_velocity": [0, 0.01, 0]},
    "goal": {"position": [1, 2, 3], "velocity": [0, 0.002, 0], "orientation": [0.8, 0, 0.6, 0],
             "angular_velocity": [0.001, 0, 0], "position_tolerance": 0.02,
             "velocity_tolerance": 0.003},
    "horizon": {"free": true, "min": 60, "max": 600, "duration": 120},
    "constraints": {"max_speed": 0.07, "max_rate": 0.2, "clearance": 0.05,
                    "field_of_view": {"axis": [1, 1, 0], "half_angle_deg": 30, "sensor": [1, 0, 0]},
                    "sun_keep_out": {"direction": [0, 0, 1], "half_angle_deg": 20.5,
                                     "sensor": [0, 1, 0]}},
    "cost": {"model": "time_fuel", "lambda": 2.5},
    "planner": {"waypoints": 5, "samples": 500, "elite_fraction": 0.2, "iterations": 11,
                "kl_tolerance": 0.01, "smoothing": 0.5, "components": "adaptive",
                "max_components": 3, "seed": 18446744073709551615, "threads": 2,
                "control_step": 0.25, "descent_steps": 7}
  })");
}

LoadResult parse(const json& j) {
  return cubeplan::scene::parseScenario(j.dump(2), kFile, scratch().string());
}

json with(json j, const std::string& pointer, const json& value) {
  j[json::json_pointer(pointer)] = value;
  return j;
}

json without(json j, const std::string& pointer) {
  const json::json_pointer p(pointer);
  j[p.parent_pointer()].erase(p.back());
  return j;
}

// Parsing `text` must fail with a message "test.json: <field>: …" containing `fragment`.
void expectError(const std::string& text, const std::string& field, const std::string& fragment) {
  SCOPED_TRACE(field + " / " + fragment);
  try {
    (void)cubeplan::scene::parseScenario(text, kFile, scratch().string());
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.file(), kFile);
    EXPECT_EQ(e.field(), field) << msg;
    EXPECT_EQ(msg.rfind(kFile + ": " + (field.empty() ? "" : field + ": "), 0), 0U) << msg;
    EXPECT_NE(msg.find(fragment), std::string::npos) << msg;
  }
}

void expectError(const json& j, const std::string& field, const std::string& fragment) {
  expectError(j.dump(2), field, fragment);
}

bool hasWarning(const LoadResult& r, const std::string& text) {
  for (const auto& w : r.warnings) {
    if (w == text) {
      return true;
    }
  }
  return false;
}

std::string allWarnings(const LoadResult& r) {
  std::string s;
  for (const auto& w : r.warnings) {
    s += "\n  " + w;
  }
  return s;
}

#define EXPECT_SAME(a, b) EXPECT_TRUE((a) == (b)) << #a " differs: " << (a) << " vs " << (b)

void expectSameCone(const std::optional<cubeplan::scene::ConeSpec>& a,
                    const std::optional<cubeplan::scene::ConeSpec>& b) {
  ASSERT_EQ(a.has_value(), b.has_value());
  if (a) {
    EXPECT_SAME(a->axis, b->axis);
    EXPECT_EQ(a->halfAngle, b->halfAngle);
    EXPECT_SAME(a->sensor, b->sensor);
  }
}

// Field-by-field equality; start.R is rebuilt from a quaternion on every read, so it is
// compared to 1e-15.
void expectSame(const Scenario& a, const Scenario& b) {
  EXPECT_EQ(a.version, b.version);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.description, b.description);
  EXPECT_EQ(a.vehicle.thrusters, b.vehicle.thrusters);
  ASSERT_EQ(a.vehicle.custom.size(), b.vehicle.custom.size());
  for (std::size_t i = 0; i < a.vehicle.custom.size(); ++i) {
    EXPECT_EQ(a.vehicle.custom[i].name, b.vehicle.custom[i].name);
    EXPECT_SAME(a.vehicle.custom[i].position, b.vehicle.custom[i].position);
    EXPECT_SAME(a.vehicle.custom[i].direction, b.vehicle.custom[i].direction);
    EXPECT_EQ(a.vehicle.custom[i].maxThrust, b.vehicle.custom[i].maxThrust);
    EXPECT_EQ(a.vehicle.custom[i].minThrust, b.vehicle.custom[i].minThrust);
  }
  ASSERT_EQ(a.vehicle.customAcs.has_value(), b.vehicle.customAcs.has_value());
  if (a.vehicle.customAcs) {
    EXPECT_EQ(a.vehicle.customAcs->maxTorque, b.vehicle.customAcs->maxTorque);
    EXPECT_EQ(a.vehicle.customAcs->maxRate, b.vehicle.customAcs->maxRate);
  }
  EXPECT_EQ(a.vehicle.customMaxRate, b.vehicle.customMaxRate);
  EXPECT_EQ(a.vehicle.body.mass, b.vehicle.body.mass);
  EXPECT_SAME(a.vehicle.body.inertia, b.vehicle.body.inertia);
  EXPECT_SAME(a.vehicle.body.size, b.vehicle.body.size);
  EXPECT_EQ(a.environment.model, b.environment.model);
  EXPECT_EQ(a.environment.orbitRate, b.environment.orbitRate);
  EXPECT_SAME(a.environment.gravity, b.environment.gravity);
  ASSERT_EQ(a.obstacles.size(), b.obstacles.size());
  for (std::size_t i = 0; i < a.obstacles.size(); ++i) {
    const ObstacleSpec& x = a.obstacles[i];
    const ObstacleSpec& y = b.obstacles[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.shape, y.shape);
    EXPECT_SAME(x.size, y.size);
    EXPECT_EQ(x.radius, y.radius);
    EXPECT_EQ(x.mesh, y.mesh);
    EXPECT_EQ(x.meshResolved, y.meshResolved);
    EXPECT_EQ(x.scale, y.scale);
    EXPECT_SAME(x.position, y.position);
    EXPECT_SAME(x.orientation.coeffs(), y.orientation.coeffs());
  }
  EXPECT_LE((a.start.R - b.start.R).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_SAME(a.start.x, b.start.x);
  EXPECT_SAME(a.start.v, b.start.v);
  EXPECT_SAME(a.start.w, b.start.w);
  EXPECT_SAME(a.goal.position, b.goal.position);
  EXPECT_SAME(a.goal.velocity, b.goal.velocity);
  ASSERT_EQ(a.goal.orientation.has_value(), b.goal.orientation.has_value());
  if (a.goal.orientation) {
    EXPECT_SAME(a.goal.orientation->coeffs(), b.goal.orientation->coeffs());
  }
  EXPECT_SAME(a.goal.angularVelocity, b.goal.angularVelocity);
  EXPECT_EQ(a.goal.positionTolerance, b.goal.positionTolerance);
  EXPECT_EQ(a.goal.velocityTolerance, b.goal.velocityTolerance);
  EXPECT_EQ(a.horizon.free, b.horizon.free);
  EXPECT_EQ(a.horizon.duration, b.horizon.duration);
  EXPECT_EQ(a.horizon.min, b.horizon.min);
  EXPECT_EQ(a.horizon.max, b.horizon.max);
  EXPECT_EQ(a.constraints.maxSpeed, b.constraints.maxSpeed);
  EXPECT_EQ(a.constraints.maxRate, b.constraints.maxRate);
  EXPECT_EQ(a.constraints.clearance, b.constraints.clearance);
  expectSameCone(a.constraints.fieldOfView, b.constraints.fieldOfView);
  expectSameCone(a.constraints.sunKeepOut, b.constraints.sunKeepOut);
  EXPECT_EQ(a.cost.model, b.cost.model);
  EXPECT_EQ(a.cost.lambda, b.cost.lambda);
  EXPECT_EQ(a.planner.waypoints, b.planner.waypoints);
  EXPECT_EQ(a.planner.samples, b.planner.samples);
  EXPECT_EQ(a.planner.eliteFraction, b.planner.eliteFraction);
  EXPECT_EQ(a.planner.iterations, b.planner.iterations);
  EXPECT_EQ(a.planner.klTolerance, b.planner.klTolerance);
  EXPECT_EQ(a.planner.smoothing, b.planner.smoothing);
  EXPECT_EQ(a.planner.components, b.planner.components);
  EXPECT_EQ(a.planner.maxComponents, b.planner.maxComponents);
  EXPECT_EQ(a.planner.seed, b.planner.seed);
  EXPECT_EQ(a.planner.threads, b.planner.threads);
  EXPECT_EQ(a.planner.controlStep, b.planner.controlStep);
  EXPECT_EQ(a.planner.descentSteps, b.planner.descentSteps);
}

void writeText(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f << text;
}

std::string readText(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

const std::vector<std::string> kBuiltins = {"crater-acsz",          "crater-t10",
                                            "reconfiguration-acsx", "reconfiguration-acsz",
                                            "reconfiguration-t10",  "reconfiguration-vacco"};

// Distance from a point to an oriented box (0 inside).
double pointToBox(const Vector3d& p, const ObstacleSpec& box) {
  const Matrix3d R = box.orientation.toRotationMatrix();
  const Vector3d local = R.transpose() * (p - box.position);
  const Vector3d half = 0.5 * box.size;
  return (local.cwiseAbs() - half).cwiseMax(0.0).norm();
}

// Smallest distance from a polyline (sampled every millimetre) to the box.
double polylineToBox(const std::vector<Vector3d>& points, const ObstacleSpec& box) {
  double best = kInf;
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    const int n = std::max(1, static_cast<int>((points[i + 1] - points[i]).norm() / 1e-3));
    for (int k = 0; k <= n; ++k) {
      best = std::min(best, pointToBox(points[i] + (points[i + 1] - points[i]) * k / n, box));
    }
  }
  return best;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// Reading

TEST(ScenarioLoad, MinimalFileGetsTheDocumentedDefaults) {
  const LoadResult r = parse(minimal());
  EXPECT_TRUE(r.warnings.empty()) << allWarnings(r);
  const Scenario& s = r.scenario;
  EXPECT_EQ(s.version, 1);
  EXPECT_EQ(s.name, "test");
  EXPECT_EQ(s.description, "");
  EXPECT_EQ(s.sourcePath, kFile);
  EXPECT_EQ(s.vehicle.thrusters, "acs+z");
  EXPECT_EQ(s.vehicle.layout().name(), cubeplan::planner::ThrusterLayout::acsPlusZ().name());
  const cubeplan::planner::Vehicle v;
  EXPECT_EQ(s.vehicle.body.mass, v.mass);
  EXPECT_SAME(s.vehicle.body.inertia, v.inertia);
  EXPECT_SAME(s.vehicle.body.size, v.size);
  EXPECT_EQ(s.environment.model, cubeplan::planner::Environment::Model::Hcw);
  EXPECT_EQ(s.environment.orbitRate, 0.00107154);
  EXPECT_TRUE(s.obstacles.empty());
  EXPECT_SAME(s.start.R, Matrix3d::Identity());
  EXPECT_SAME(s.start.v, Vector3d::Zero());
  EXPECT_SAME(s.goal.position, Vector3d(1, 0, 0));
  EXPECT_FALSE(s.goal.orientation.has_value());
  EXPECT_EQ(s.goal.positionTolerance, 0.01);
  EXPECT_EQ(s.goal.velocityTolerance, 0.001);
  EXPECT_FALSE(s.horizon.free);
  EXPECT_EQ(s.horizon.duration, 300.0);
  EXPECT_EQ(s.constraints.maxSpeed, kInf);
  EXPECT_FALSE(s.constraints.maxRate.has_value());
  EXPECT_EQ(s.constraints.clearance, 0.0);
  EXPECT_FALSE(s.constraints.fieldOfView.has_value());
  EXPECT_FALSE(s.constraints.sunKeepOut.has_value());
  EXPECT_EQ(s.cost.model, CostModel::ThrustTorque);
  EXPECT_EQ(s.cost.lambda, 1.0);
  const cubeplan::scene::PlannerSpec p;
  EXPECT_EQ(s.planner.waypoints, p.waypoints);
  EXPECT_EQ(s.planner.samples, 1000);
  EXPECT_EQ(s.planner.eliteFraction, 0.1);
  EXPECT_EQ(s.planner.iterations, 20);
  EXPECT_EQ(s.planner.components, 1);
  EXPECT_EQ(s.planner.seed, 1U);
  EXPECT_EQ(s.planner.controlStep, 0.5);
  EXPECT_EQ(s.planner.descentSteps, 14);
}

TEST(ScenarioLoad, FullFileReadsEveryField) {
  const LoadResult r = parse(full());
  EXPECT_TRUE(r.warnings.empty()) << allWarnings(r);
  const Scenario& s = r.scenario;
  EXPECT_EQ(s.name, "full");
  EXPECT_EQ(s.vehicle.thrusters, "custom");
  ASSERT_EQ(s.vehicle.custom.size(), 2U);
  EXPECT_SAME(s.vehicle.custom[0].direction, Vector3d(0, 0, 2));  // as written
  EXPECT_EQ(s.vehicle.custom[0].minThrust, 0.001);
  EXPECT_EQ(s.vehicle.custom[1].minThrust, 0.0);
  ASSERT_TRUE(s.vehicle.customAcs.has_value());
  EXPECT_EQ(s.vehicle.customAcs->maxTorque, 0.002);
  EXPECT_EQ(s.vehicle.customMaxRate, 0.3);
  const auto layout = s.vehicle.layout();
  EXPECT_EQ(layout.actuatorCount(), 5);
  EXPECT_EQ(s.vehicle.body.mass, 4.5);
  EXPECT_EQ(s.environment.model, cubeplan::planner::Environment::Model::Gravity);
  EXPECT_SAME(s.environment.gravity, Vector3d(0, 0, -2e-4));
  ASSERT_EQ(s.obstacles.size(), 3U);
  EXPECT_EQ(s.obstacles[0].shape, ObstacleSpec::Shape::Box);
  EXPECT_SAME(s.obstacles[0].size, Vector3d(1, 2, 3));
  EXPECT_NEAR(s.obstacles[0].orientation.norm(), 1.0, 1e-15);
  EXPECT_EQ(s.obstacles[1].shape, ObstacleSpec::Shape::Sphere);
  EXPECT_EQ(s.obstacles[1].radius, 0.7);
  EXPECT_EQ(s.obstacles[2].shape, ObstacleSpec::Shape::Mesh);
  EXPECT_EQ(s.obstacles[2].mesh, "rock.stl");
  EXPECT_EQ(s.obstacles[2].meshResolved, (scratch() / "rock.stl").string());
  EXPECT_EQ(s.obstacles[2].scale, 1000.0);
  EXPECT_SAME(s.start.x, Vector3d(0.1, 0.2, 0.3));
  EXPECT_TRUE(s.start.R.isApprox(Quaterniond(0.5, 0.5, 0.5, 0.5).toRotationMatrix(), 1e-15));
  ASSERT_TRUE(s.goal.orientation.has_value());
  EXPECT_SAME(s.goal.orientation->coeffs(), Quaterniond(0.8, 0, 0.6, 0).coeffs());
  EXPECT_EQ(s.goal.positionTolerance, 0.02);
  EXPECT_TRUE(s.horizon.free);
  EXPECT_EQ(s.horizon.min, 60.0);
  EXPECT_EQ(s.horizon.max, 600.0);
  EXPECT_EQ(s.horizon.duration, 120.0);
  EXPECT_EQ(s.constraints.maxSpeed, 0.07);
  EXPECT_EQ(s.constraints.maxRate, 0.2);
  ASSERT_TRUE(s.constraints.fieldOfView.has_value());
  EXPECT_TRUE(s.constraints.fieldOfView->axis.isApprox(Vector3d(1, 1, 0).normalized(), 1e-15));
  EXPECT_NEAR(s.constraints.fieldOfView->halfAngle, std::numbers::pi / 6, 1e-15);
  ASSERT_TRUE(s.constraints.sunKeepOut.has_value());
  EXPECT_SAME(s.constraints.sunKeepOut->axis, Vector3d(0, 0, 1));
  EXPECT_EQ(s.cost.model, CostModel::TimeFuel);
  EXPECT_EQ(s.cost.lambda, 2.5);
  EXPECT_EQ(s.planner.components, 0);
  EXPECT_EQ(s.planner.seed, 18446744073709551615ULL);
  EXPECT_EQ(s.planner.threads, 2);
  EXPECT_EQ(s.planner.controlStep, 0.25);
  EXPECT_EQ(s.planner.descentSteps, 7);
}

TEST(ScenarioLoad, QuaternionsAreNormalisedAndNullMeansAbsent) {
  json j = with(minimal(), "/goal/orientation", {0.0, 0.0, 0.0, 3.0});
  j = with(j, "/start/orientation", {2.0, 0.0, 0.0, 0.0});
  const Scenario s = parse(j).scenario;
  EXPECT_SAME(s.goal.orientation->coeffs(), Eigen::Vector4d(0, 0, 1, 0));  // x, y, z, w
  EXPECT_SAME(s.start.R, Matrix3d::Identity());
  EXPECT_FALSE(
      parse(with(minimal(), "/goal/orientation", nullptr)).scenario.goal.orientation.has_value());
}

TEST(ScenarioLoad, FreeHorizonDefaultsItsInitialGuessIntoRange) {
  const json h = {{"free", true}, {"min", 400}, {"max", 900}};
  const Scenario s = parse(with(minimal(), "/horizon", h)).scenario;
  EXPECT_TRUE(s.horizon.free);
  EXPECT_EQ(s.horizon.duration, 400.0);
  const json h2 = {{"free", true}, {"max", 200}};
  EXPECT_EQ(parse(with(minimal(), "/horizon", h2)).scenario.horizon.duration, 200.0);
}

// ---------------------------------------------------------------------------------------
// Warnings

TEST(ScenarioWarnings, UnknownFieldsAnywhereAreReportedNotFatal) {
  json j = full();
  j["colour"] = "red";
  j["obstacles"][2]["colour"] = "grey";
  j["vehicle"]["custom_layout"]["thrusters"][0]["isp"] = 60;
  j["planner"]["popsize"] = 3;
  j["constraints"]["field_of_view"]["fov"] = 1;
  const LoadResult r = parse(j);
  EXPECT_EQ(r.warnings.size(), 5U) << allWarnings(r);
  EXPECT_TRUE(hasWarning(r, "colour: unknown field (ignored)")) << allWarnings(r);
  EXPECT_TRUE(hasWarning(r, "obstacles[2].colour: unknown field (ignored)")) << allWarnings(r);
  EXPECT_TRUE(hasWarning(r, "vehicle.custom_layout.thrusters[0].isp: unknown field (ignored)"))
      << allWarnings(r);
  EXPECT_TRUE(hasWarning(r, "planner.popsize: unknown field (ignored)")) << allWarnings(r);
  EXPECT_TRUE(hasWarning(r, "constraints.field_of_view.fov: unknown field (ignored)"))
      << allWarnings(r);
}

TEST(ScenarioWarnings, FieldsTheSettingsDoNotUse) {
  json j = minimal();
  j["obstacles"] = json::array(
      {{{"shape", "box"}, {"size", {1, 1, 1}}, {"radius", 2}, {"position", {5, 5, 5}}}});
  j["vehicle"] = {{"thrusters", "t10"}, {"custom_layout", json::object()}};
  j["horizon"] = {{"duration", 100}, {"min", 10}};
  const LoadResult r = parse(j);
  EXPECT_EQ(r.warnings.size(), 3U) << allWarnings(r);
  EXPECT_TRUE(hasWarning(r, "obstacles[0].radius: not used by a box (ignored)")) << allWarnings(r);
  EXPECT_TRUE(
      hasWarning(r, "vehicle.custom_layout: used only with \"thrusters\": \"custom\" (ignored)"))
      << allWarnings(r);
  EXPECT_TRUE(hasWarning(r, "horizon.min: used only with \"free\": true (ignored)"))
      << allWarnings(r);
  EXPECT_EQ(r.scenario.obstacles[0].radius, 0.0);
  EXPECT_EQ(r.scenario.obstacles[0].name, "obstacle_0");
}

TEST(ScenarioWarnings, DuplicateKeysKeepTheLastValue) {
  const std::string text = R"({"cubeplan_scenario": 1,
    "start": {"position": [0, 0, 0]},
    "goal": {"position": [1, 0, 0], "position": [2, 0, 0]},
    "planner": {"seed": 3, "seed": 4}})";
  const LoadResult r = cubeplan::scene::parseScenario(text, kFile, "");
  EXPECT_EQ(r.scenario.goal.position.x(), 2.0);
  EXPECT_EQ(r.scenario.planner.seed, 4U);
  EXPECT_TRUE(hasWarning(r, "goal: duplicate key \"position\" (the last value is used)"))
      << allWarnings(r);
  EXPECT_TRUE(hasWarning(r, "planner: duplicate key \"seed\" (the last value is used)"))
      << allWarnings(r);
}

// ---------------------------------------------------------------------------------------
// Errors: each names the file and the field path

TEST(ScenarioErrors, JsonSyntaxGivesLineAndColumn) {
  const std::string text =
      "{\n  \"cubeplan_scenario\": 1,\n  \"start\": {\"position\": [0, 0, 0]},\n"
      "  \"goal\": }\n";
  try {
    (void)cubeplan::scene::parseScenario(text, kFile, "");
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.line(), 4);
    EXPECT_EQ(e.column(), 11);
    EXPECT_EQ(msg.rfind("test.json:4:11: invalid JSON: ", 0), 0U) << msg;
    EXPECT_NE(msg.find("unexpected '}'"), std::string::npos) << msg;
    EXPECT_EQ(e.file(), kFile);
    EXPECT_EQ(e.field(), "");
  }
  // A missing comma on line 2, a bare NaN, a truncated file.
  for (const auto& [bad, line] : std::vector<std::pair<std::string, int>>{
           {"{\"cubeplan_scenario\": 1\n \"start\": {}}", 2},
           {"{\"cubeplan_scenario\": 1,\n\n \"x\": NaN}", 3},
           {"{\"cubeplan_scenario\": 1, \"start\": {\"position\": [0, 0", 1}}) {
    try {
      (void)cubeplan::scene::parseScenario(bad, kFile, "");
      ADD_FAILURE() << "no error for " << bad;
    } catch (const ScenarioError& e) {
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_EQ(std::string(e.what()).rfind("test.json:" + std::to_string(line) + ":", 0), 0U)
          << e.what();
    }
  }
}

TEST(ScenarioErrors, EmptyOrNonObjectDocument) {
  try {
    (void)cubeplan::scene::parseScenario("  \n", kFile, "");
    ADD_FAILURE();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("test.json:"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("empty"), std::string::npos) << e.what();
  }
  expectError(std::string("[1, 2]"), "", "expected a JSON object at the top level, found an array");
}

TEST(ScenarioErrors, VersionMissingNewerOrInvalid) {
  expectError(without(minimal(), "/cubeplan_scenario"), "cubeplan_scenario",
              "required field is missing");
  expectError(with(minimal(), "/cubeplan_scenario", 2), "cubeplan_scenario",
              "format version 2 is newer than the newest supported (1)");
  expectError(with(minimal(), "/cubeplan_scenario", 0), "cubeplan_scenario",
              "expected a format version ≥ 1, found 0");
  expectError(with(minimal(), "/cubeplan_scenario", "1"), "cubeplan_scenario",
              "expected an integer, found string \"1\"");
}

TEST(ScenarioErrors, MissingRequiredFields) {
  expectError(without(minimal(), "/start"), "start", "required field is missing");
  expectError(without(minimal(), "/start/position"), "start.position",
              "required field is missing (expected an array of 3 numbers [x, y, z] in m)");
  expectError(without(minimal(), "/goal/position"), "goal.position", "required field is missing");
  json j = minimal();
  j["obstacles"] = json::array({{{"shape", "sphere"}, {"radius", 1}, {"position", {5, 0, 0}}},
                                {{"size", {1, 1, 1}}, {"position", {9, 0, 0}}}});
  expectError(j, "obstacles[1].shape", "required field is missing");
  j["obstacles"][1]["shape"] = "box";
  expectError(without(j, "/obstacles/1/size"), "obstacles[1].size", "required field is missing");
  expectError(without(j, "/obstacles/0/radius"), "obstacles[0].radius",
              "required field is missing");
  expectError(without(j, "/obstacles/1/position"), "obstacles[1].position",
              "required field is missing");
  expectError(with(j, "/obstacles/1", {{"shape", "mesh"}, {"position", {0, 0, 0}}}),
              "obstacles[1].mesh", "required field is missing");
  expectError(with(minimal(), "/horizon", {{"free", true}}), "horizon.max",
              "required field is missing");
  expectError(without(full(), "/vehicle/custom_layout/thrusters/0/direction"),
              "vehicle.custom_layout.thrusters[0].direction", "required field is missing");
  expectError(without(full(), "/vehicle/custom_layout"), "vehicle.custom_layout",
              "required field is missing");
  expectError(without(full(), "/constraints/sun_keep_out/direction"),
              "constraints.sun_keep_out.direction", "required field is missing");
}

TEST(ScenarioErrors, WrongTypes) {
  expectError(with(minimal(), "/start/position", "origin"), "start.position",
              "expected an array of 3 numbers [x, y, z] in m, found string \"origin\"");
  expectError(with(minimal(), "/start/position", {0, 0}), "start.position",
              "found an array of 2 elements");
  expectError(with(minimal(), "/goal/position/1", true), "goal.position[1]",
              "expected a number, found true");
  expectError(with(minimal(), "/vehicle", {{"mass", "3"}}), "vehicle.mass",
              "expected a number, found string \"3\"");
  expectError(with(minimal(), "/planner", {{"samples", 10.5}}), "planner.samples",
              "expected an integer, found number 10.5");
  expectError(with(minimal(), "/planner", {{"samples", 1e10}}), "planner.samples",
              "expected a 32-bit integer");
  expectError(with(minimal(), "/planner", {{"seed", -1}}), "planner.seed",
              "expected an integer from 0 to 18446744073709551615, found number -1");
  expectError(with(minimal(), "/horizon", {{"free", "yes"}}), "horizon.free",
              "expected true or false, found string \"yes\"");
  expectError(with(minimal(), "/obstacles", json::object()), "obstacles",
              "expected an array of obstacles, found an object");
  expectError(with(minimal(), "/goal", 5), "goal", "expected an object, found number 5");
  expectError(with(minimal(), "/name", 5), "name", "expected a string, found number 5");
  expectError(
      with(minimal(), "/vehicle", {{"thrusters", "custom"}, {"custom_layout", {{"thrusters", 1}}}}),
      "vehicle.custom_layout.thrusters", "expected an array of thrusters, found number 1");
}

TEST(ScenarioErrors, NanInfinityAndOverflow) {
  // JSON has no NaN: strings are rejected as such.
  json j = minimal();
  j["obstacles"] =
      json::array({{{"shape", "box"}, {"size", {1, "nan", 1}}, {"position", {5, 0, 0}}}});
  expectError(j, "obstacles[0].size[1]", "expected a number, found string \"nan\"");
  expectError(with(minimal(), "/goal/velocity", {0, "inf", 0}), "goal.velocity[1]",
              "expected a number, found string \"inf\"");
  // Numbers beyond the range of a double, located by the streaming parser.
  const std::string overflow =
      R"({"cubeplan_scenario": 1, "start": {"position": [0, 0, 0]},
          "goal": {"position": [1, 0, 0]},
          "obstacles": [{"shape": "sphere", "radius": 1, "position": [3, 0, 0]},
                        {"shape": "box", "size": [1, 1, 1e400], "position": [0, 5, 0]}]})";
  expectError(overflow, "obstacles[1].size[2]", "expected a finite number, found 1e400");
  const std::string overflow2 =
      R"({"cubeplan_scenario": 1, "start": {"position": [0, 0, 0]},
          "goal": {"position": [1, 0, 0]}, "planner": {"control_step": -1e999}})";
  expectError(overflow2, "planner.control_step", "expected a finite number, found -1e999");
}

TEST(ScenarioErrors, NonPositiveSizesAndMasses) {
  json j = minimal();
  j["obstacles"] = json::array({{{"shape", "box"}, {"size", {1, 0, 1}}, {"position", {5, 0, 0}}}});
  expectError(j, "obstacles[0].size[1]", "expected a positive number (m), found 0");
  j["obstacles"][0] = {{"shape", "sphere"}, {"radius", -1}, {"position", {5, 0, 0}}};
  expectError(j, "obstacles[0].radius", "expected a positive number (m), found -1");
  j["obstacles"][0] = {
      {"shape", "mesh"}, {"mesh", "rock.stl"}, {"scale", 0}, {"position", {5, 0, 0}}};
  expectError(j, "obstacles[0].scale", "expected a positive number");
  expectError(with(minimal(), "/vehicle", {{"mass", 0}}), "vehicle.mass",
              "expected a positive number (kg), found 0");
  expectError(with(minimal(), "/vehicle", {{"inertia", {0.03, 0.03, -0.01}}}), "vehicle.inertia[2]",
              "expected a positive number");
  expectError(with(minimal(), "/vehicle", {{"size", {0, 0.1, 0.3}}}), "vehicle.size[0]",
              "expected a positive number (m), found 0");
  // The planner's own check, with the file and path.
  expectError(with(minimal(), "/vehicle", {{"inertia", {0.01, 0.01, 0.05}}}), "vehicle.inertia",
              "principal moments violate the triangle inequality");
}

TEST(ScenarioErrors, ThrusterPresetsAndCustomLayouts) {
  expectError(
      with(minimal(), "/vehicle", {{"thrusters", "acs+y"}}), "vehicle.thrusters",
      "expected one of \"acs+z\", \"acs-x\", \"vacco\", \"t10\", \"airtable\", \"custom\", found "
      "\"acs+y\"");
  // ThrusterLayout's messages, prefixed with the JSON path.
  expectError(with(full(), "/vehicle/custom_layout/thrusters/1/direction", {0, 0, 0}),
              "vehicle.custom_layout.thrusters[1].direction", "");
  expectError(with(full(), "/vehicle/custom_layout/thrusters/0/max_thrust", -1),
              "vehicle.custom_layout.thrusters[0].max_thrust", "");
  expectError(with(full(), "/vehicle/custom_layout/thrusters/1/name", "a"),
              "vehicle.custom_layout.thrusters[1].name", "");
  expectError(with(full(), "/vehicle/custom_layout/acs/max_torque", 0),
              "vehicle.custom_layout.acs.max_torque", "");
  expectError(with(full(), "/vehicle/custom_layout/max_rate", 0), "vehicle.custom_layout.max_rate",
              "");
}

TEST(ScenarioErrors, ZeroQuaternions) {
  const json zero = {0, 0, 0, 0};
  expectError(with(minimal(), "/start/orientation", zero), "start.orientation",
              "expected a non-zero quaternion [qw, qx, qy, qz], found [0,0,0,0]");
  expectError(with(minimal(), "/goal/orientation", zero), "goal.orientation",
              "expected a non-zero quaternion");
  json j = minimal();
  j["obstacles"] = json::array(
      {{{"shape", "box"}, {"size", {1, 1, 1}}, {"position", {5, 0, 0}}, {"orientation", zero}}});
  expectError(j, "obstacles[0].orientation", "expected a non-zero quaternion");
  expectError(with(minimal(), "/goal/orientation", {1, 0, 0}), "goal.orientation",
              "expected a quaternion [qw, qx, qy, qz] (4 numbers), found an array of 3 elements");
}

TEST(ScenarioErrors, GoalTolerancesAndBoundaryConditions) {
  expectError(with(minimal(), "/goal/position_tolerance", 0), "goal.position_tolerance",
              "expected a positive number (m), found 0");
  expectError(with(minimal(), "/goal/velocity_tolerance", -0.1), "goal.velocity_tolerance",
              "expected a positive number (m/s), found -0.1");
  // The planner's check of the boundary conditions.
  json j = with(minimal(), "/goal/position", {0, 0, 0});
  expectError(with(j, "/goal/velocity", {0.01, 0, 0}), "goal.position",
              "equals the start position");
}

TEST(ScenarioErrors, Horizon) {
  expectError(with(minimal(), "/horizon", {{"duration", 0}}), "horizon.duration",
              "expected a positive number (s), found 0");
  expectError(with(minimal(), "/horizon", {{"free", true}, {"min", 700}, {"max", 600}}),
              "horizon.min", "expected at most horizon.max = 600 s, found 700");
  expectError(
      with(minimal(), "/horizon", {{"free", true}, {"min", 60}, {"max", 600}, {"duration", 30}}),
      "horizon.duration", "within [min, max] = [60, 600] s, found 30");
  expectError(with(minimal(), "/horizon", {{"free", true}, {"min", -1}, {"max", 600}}),
              "horizon.min", "expected a non-negative number");
}

TEST(ScenarioErrors, Constraints) {
  expectError(with(minimal(), "/constraints", {{"max_speed", 0}}), "constraints.max_speed",
              "expected a positive number (m/s), found 0");
  expectError(with(minimal(), "/constraints", {{"max_rate", -1}}), "constraints.max_rate",
              "expected a positive number");
  expectError(with(minimal(), "/constraints", {{"clearance", -0.1}}), "constraints.clearance",
              "expected a non-negative number (m), found -0.1");
  expectError(with(full(), "/constraints/field_of_view/half_angle_deg", 180),
              "constraints.field_of_view.half_angle_deg", "strictly between 0 and 180, found 180");
  expectError(with(full(), "/constraints/field_of_view/axis", {0, 0, 0}),
              "constraints.field_of_view.axis", "expected a non-zero direction");
  expectError(with(full(), "/constraints/sun_keep_out/sensor", {0, 0, 0}),
              "constraints.sun_keep_out.sensor", "expected a non-zero direction");
}

TEST(ScenarioErrors, CostAndEnvironment) {
  expectError(with(minimal(), "/cost", {{"model", "energy"}}), "cost.model",
              "expected one of \"thrust_torque\", \"fuel\", \"time_fuel\", found "
              "\"energy\"");
  expectError(with(minimal(), "/cost", {{"model", "time_fuel"}, {"lambda", 0}}), "cost.lambda",
              "expected a positive number");
  expectError(with(minimal(), "/environment", {{"model", "j2"}}), "environment.model",
              "expected one of \"hcw\", \"gravity\", \"polyhedron\", \"none\", found \"j2\"");
  // The engine's Environment::validate message.
  expectError(with(minimal(), "/environment", {{"model", "hcw"}, {"orbit_rate", 0}}),
              "environment.orbit_rate", "must be positive, got 0");
}

TEST(ScenarioErrors, PlannerValuesReuseThePlannerMessages) {
  const auto planner = [](const std::string& key, const json& value) {
    return with(minimal(), "/planner/" + key, value);
  };
  expectError(planner("samples", 1), "planner.samples", "must be at least 2, got 1");
  expectError(planner("elite_fraction", 1.5), "planner.elite_fraction", "must not exceed 1");
  expectError(planner("elite_fraction", 0), "planner.elite_fraction", "must be positive, got 0");
  expectError(planner("iterations", 0), "planner.iterations", "must be at least 1, got 0");
  expectError(planner("descent_steps", -1), "planner.descent_steps", "expected an integer ≥ 0");
  expectError(planner("kl_tolerance", -1), "planner.kl_tolerance", "must not be negative");
  expectError(planner("smoothing", 0), "planner.smoothing", "must be positive");
  expectError(planner("smoothing", 2), "planner.smoothing", "must not exceed 1");
  expectError(planner("components", 0), "planner.components",
              "expected an integer ≥ 1 or \"adaptive\", found 0");
  expectError(planner("components", "auto"), "planner.components",
              "expected an integer ≥ 1 or \"adaptive\", found string \"auto\"");
  expectError(planner("components", 500), "planner.components",
              "must not exceed the elite size ⌈ρN⌉ = 100, got 500");
  expectError(planner("max_components", 0), "planner.max_components", "must be at least 1");
  expectError(planner("threads", -1), "planner.threads", "must be between 0 (all cores) and 1024");
  expectError(planner("threads", 5000), "planner.threads", "got 5000");
  expectError(planner("waypoints", 300), "planner.waypoints",
              "expected an integer from 0 to 256, found 300");
  expectError(planner("waypoints", -1), "planner.waypoints", "found -1");
  expectError(planner("control_step", 0), "planner.control_step", "expected a positive number");
  expectError(planner("control_step", 500), "planner.control_step", "must not exceed the horizon");
}

TEST(ScenarioErrors, Obstacles) {
  json j = minimal();
  j["obstacles"] = json::array({{{"shape", "cube"}, {"position", {5, 0, 0}}}});
  expectError(j, "obstacles[0].shape", "expected \"box\", \"sphere\" or \"mesh\", found \"cube\"");
  j["obstacles"] =
      json::array({{{"name", "a"}, {"shape", "sphere"}, {"radius", 1}, {"position", {5, 0, 0}}},
                   {{"name", "b"}, {"shape", "sphere"}, {"radius", 1}, {"position", {9, 0, 0}}},
                   {{"name", "a"}, {"shape", "sphere"}, {"radius", 1}, {"position", {0, 9, 0}}}});
  expectError(j, "obstacles[2].name", "expected a unique name, found \"a\" (also obstacles[0])");
  j["obstacles"][2]["name"] = "";
  expectError(j, "obstacles[2].name", "expected a non-empty name");
  j["obstacles"][2] = {{"shape", "mesh"}, {"mesh", "no/such/rock.obj"}, {"position", {0, 9, 0}}};
  expectError(j, "obstacles[2].mesh",
              "mesh file not found: " + (scratch() / "no/such/rock.obj").string());
  j["obstacles"][2]["mesh"] = scratch().string();  // a directory
  expectError(j, "obstacles[2].mesh", "expected a mesh file, found a directory");
  j["obstacles"][2] = 7;
  expectError(j, "obstacles[2]", "expected an object, found number 7");
}

// ---------------------------------------------------------------------------------------
// Files

TEST(ScenarioFiles, LoadNamesTheFileAndResolvesMeshesFromItsDirectory) {
  const fs::path dir = scratch() / "sub";
  fs::create_directories(dir);
  json j = minimal();
  j["obstacles"] =
      json::array({{{"shape", "mesh"}, {"mesh", "../rock.stl"}, {"position", {0, 0, -3}}}});
  writeText(dir / "good.json", j.dump());
  const LoadResult r = cubeplan::scene::loadScenario((dir / "good.json").string());
  EXPECT_EQ(r.scenario.name, "good");
  EXPECT_EQ(r.scenario.sourcePath, (dir / "good.json").string());
  EXPECT_EQ(r.scenario.obstacles[0].meshResolved, (scratch() / "rock.stl").string());

  j["obstacles"][0]["mesh"] = "rock.stl";  // not next to sub/bad.json
  writeText(dir / "bad.json", j.dump());
  try {
    (void)cubeplan::scene::loadScenario((dir / "bad.json").string());
    ADD_FAILURE();
  } catch (const ScenarioError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(
        msg.rfind((dir / "bad.json").string() + ": obstacles[0].mesh: mesh file not found", 0), 0U)
        << msg;
  }
}

TEST(ScenarioFiles, UnreadableFile) {
  const std::string missing = (scratch() / "missing.json").string();
  try {
    (void)cubeplan::scene::loadScenario(missing);
    ADD_FAILURE();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(missing + ": cannot open: ", 0), 0U) << e.what();
    EXPECT_EQ(e.file(), missing);
  }
  EXPECT_THROW((void)cubeplan::scene::loadScenario(scratch().string()), ScenarioError);
}

TEST(ScenarioFiles, SaveIsAtomic) {
  const fs::path dir = scratch() / "save";
  fs::create_directories(dir);
  const fs::path file = dir / "s.json";
  Scenario s = parse(full()).scenario;
  cubeplan::scene::saveScenario(s, file.string());
  const std::string before = readText(file);
  expectSame(cubeplan::scene::loadScenario(file.string()).scenario, [&] {
    Scenario t = s;
    t.sourcePath = file.string();
    t.obstacles[2].mesh = "../rock.stl";  // written relative to s.json
    return t;
  }());

  // A value JSON cannot hold: nothing is written, the old file stays.
  s.vehicle.body.mass = std::nan("");
  try {
    cubeplan::scene::saveScenario(s, file.string());
    ADD_FAILURE();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.field(), "vehicle.mass") << e.what();
  }
  EXPECT_EQ(readText(file), before);

  // The rename fails (the target is a non-empty directory): the temporary file is removed.
  const fs::path blocked = dir / "blocked.json";
  fs::create_directories(blocked / "x");
  s.vehicle.body.mass = 3.0;
  EXPECT_THROW(cubeplan::scene::saveScenario(s, blocked.string()), ScenarioError);
  EXPECT_TRUE(fs::is_directory(blocked / "x"));
  // A directory that does not exist.
  EXPECT_THROW(cubeplan::scene::saveScenario(s, (dir / "nope" / "s.json").string()), ScenarioError);
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    ++files;
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  }
  EXPECT_EQ(files, 2);  // s.json and blocked.json
}

TEST(ScenarioFiles, SaveElsewhereKeepsMeshesReachable) {
  const Scenario s = parse(full()).scenario;  // mesh "rock.stl" relative to scratch()
  const fs::path same = scratch() / "same.json";
  cubeplan::scene::saveScenario(s, same.string());
  EXPECT_EQ(cubeplan::scene::loadScenario(same.string()).scenario.obstacles[2].mesh, "rock.stl");
  const fs::path other = scratch() / "elsewhere";
  fs::create_directories(other);
  cubeplan::scene::saveScenario(s, (other / "moved.json").string());
  const Scenario moved = cubeplan::scene::loadScenario((other / "moved.json").string()).scenario;
  EXPECT_EQ(moved.obstacles[2].mesh, "../rock.stl");  // relative to the file: portable
  EXPECT_EQ(moved.obstacles[2].meshResolved, s.obstacles[2].meshResolved);
}

TEST(ScenarioFiles, AnAbsoluteMeshPathIsSavedRelativeToTheFile) {
  Scenario s = parse(full()).scenario;
  s.obstacles[2].mesh = s.obstacles[2].meshResolved;  // as the mesh import dialog sets it
  ASSERT_TRUE(fs::path(s.obstacles[2].mesh).is_absolute());
  const fs::path dir = scratch() / "project" / "scenarios";
  fs::create_directories(dir);
  cubeplan::scene::saveScenario(s, (dir / "s.json").string());
  const std::string text = readText(dir / "s.json");
  EXPECT_NE(text.find("\"mesh\": \"../../rock.stl\""), std::string::npos) << text;
  EXPECT_EQ(
      cubeplan::scene::loadScenario((dir / "s.json").string()).scenario.obstacles[2].meshResolved,
      s.obstacles[2].meshResolved);
}

// ---------------------------------------------------------------------------------------
// Round trips

TEST(ScenarioRoundTrip, FullScenario) {
  const Scenario a = parse(full()).scenario;
  const std::string text = cubeplan::scene::toJson(a);
  const LoadResult b = cubeplan::scene::parseScenario(text, kFile, scratch().string());
  EXPECT_TRUE(b.warnings.empty()) << allWarnings(b);
  expectSame(b.scenario, a);
  // A second cycle is the identity on the text.
  EXPECT_EQ(cubeplan::scene::toJson(b.scenario), text);
  // Vectors stay on one line.
  EXPECT_NE(text.find("\"size\": [0.1, 0.2, 0.3]"), std::string::npos) << text;
}

TEST(ScenarioRoundTrip, ProgrammaticScenarioWithOddAngles) {
  Scenario a = parse(minimal()).scenario;
  cubeplan::scene::ConeSpec cone;
  cone.axis = Vector3d(0.3, -0.4, 0.5).normalized();
  cone.sensor = Vector3d(0, 0, 1);
  for (double angle : {0.1, 0.7853981633974483, 1.0, 1.2345678901234567, 3.0}) {
    cone.halfAngle = angle;
    a.constraints.fieldOfView = cone;
    a.constraints.sunKeepOut = cone;
    const Scenario b =
        cubeplan::scene::parseScenario(cubeplan::scene::toJson(a), kFile, "").scenario;
    EXPECT_EQ(b.constraints.fieldOfView->halfAngle, angle);
    EXPECT_EQ(b.constraints.sunKeepOut->halfAngle, angle);
  }
  a.start.R = cubeplan::planner::so3::exp(Vector3d(0.3, -1.2, 2.9));
  a.goal.orientation = Quaterniond(cubeplan::planner::so3::exp(Vector3d(1, 2, 0.5)));
  a.vehicle.thrusters = "vacco";
  a.environment = cubeplan::planner::Environment::none();
  a.planner.seed = 12345678901234ULL;
  a.cost.model = CostModel::Fuel;
  const Scenario b = cubeplan::scene::parseScenario(cubeplan::scene::toJson(a), kFile, "").scenario;
  expectSame(b, a);
}

TEST(ScenarioRoundTrip, NonFiniteValuesCannotBeWritten) {
  Scenario a = parse(minimal()).scenario;
  a.goal.position.y() = kInf;
  EXPECT_THROW((void)cubeplan::scene::toJson(a), cubeplan::planner::InvalidInput);
}

// ---------------------------------------------------------------------------------------
// Built-in scenarios

TEST(ScenarioBuiltin, AllSixLoadWithoutWarningsAndRoundTrip) {
  const auto names = cubeplan::scene::builtinScenarioNames();
  for (const auto& n : kBuiltins) {
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  }
  for (const auto& n : names) {
    SCOPED_TRACE(n);
    const LoadResult r = cubeplan::scene::loadBuiltinScenario(n);
    EXPECT_TRUE(r.warnings.empty()) << allWarnings(r);
    EXPECT_EQ(r.scenario.name, n);
    EXPECT_FALSE(r.scenario.description.empty());
    const fs::path dir = fs::path(r.scenario.sourcePath).parent_path();
    const LoadResult back =
        cubeplan::scene::parseScenario(cubeplan::scene::toJson(r.scenario), n, dir.string());
    EXPECT_TRUE(back.warnings.empty()) << allWarnings(back);
    expectSame(back.scenario, r.scenario);
    (void)r.scenario.vehicle.layout();
  }
}

TEST(ScenarioBuiltin, SettingsAsSpecified) {
  const auto load = [](const std::string& n) {
    return cubeplan::scene::loadBuiltinScenario(n).scenario;
  };
  const Scenario acsz = load("reconfiguration-acsz");
  EXPECT_EQ(acsz.vehicle.thrusters, "acs+z");
  EXPECT_EQ(acsz.environment.model, cubeplan::planner::Environment::Model::Hcw);
  EXPECT_SAME(acsz.start.x, Vector3d::Zero());
  EXPECT_SAME(acsz.goal.position, Vector3d(1, 0, 0));
  EXPECT_SAME(acsz.goal.velocity, Vector3d::Zero());
  EXPECT_FALSE(acsz.goal.orientation.has_value());
  EXPECT_EQ(acsz.horizon.duration, 300.0);
  EXPECT_EQ(acsz.planner.waypoints, 4);
  EXPECT_EQ(acsz.planner.samples, 1000);
  EXPECT_EQ(acsz.planner.controlStep, 0.5);
  EXPECT_EQ(acsz.planner.components, 1);
  EXPECT_EQ(acsz.cost.model, CostModel::ThrustTorque);
  EXPECT_EQ(acsz.constraints.maxSpeed, 0.05);
  EXPECT_GE(acsz.obstacles.size(), 4U);
  const Scenario t10 = load("reconfiguration-t10");
  EXPECT_EQ(t10.vehicle.thrusters, "t10");
  EXPECT_EQ(t10.horizon.duration, 120.0);
  EXPECT_EQ(t10.cost.model, CostModel::Fuel);
  EXPECT_EQ(load("reconfiguration-acsx").vehicle.thrusters, "acs-x");
  EXPECT_EQ(load("reconfiguration-vacco").vehicle.thrusters, "vacco");
  for (const char* n : {"reconfiguration-t10", "reconfiguration-acsx", "reconfiguration-vacco"}) {
    const Scenario s = load(n);
    ASSERT_EQ(s.obstacles.size(), acsz.obstacles.size()) << n;
    for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
      EXPECT_SAME(s.obstacles[i].position, acsz.obstacles[i].position);
    }
  }
  for (const char* n : {"crater-acsz", "crater-t10"}) {
    const Scenario s = load(n);
    EXPECT_EQ(s.environment.model, cubeplan::planner::Environment::Model::Gravity) << n;
    EXPECT_SAME(s.environment.gravity, Vector3d(0, 0, -1e-4));
    ASSERT_EQ(s.obstacles.size(), 1U);
    EXPECT_EQ(s.obstacles[0].shape, ObstacleSpec::Shape::Mesh);
    EXPECT_EQ(fs::path(s.obstacles[0].meshResolved),
              fs::path(cubeplan::scene::resourceDirectory()) / "meshes" / "crater.stl");
    EXPECT_SAME(s.goal.velocity, Vector3d::Zero());
    EXPECT_EQ(s.horizon.duration, 300.0);
    EXPECT_EQ(s.planner.waypoints, 4);
  }
  EXPECT_EQ(load("crater-acsz").vehicle.thrusters, "acs+z");
  EXPECT_EQ(load("crater-t10").vehicle.thrusters, "t10");
}

TEST(ScenarioBuiltin, StartAndGoalAreClearOfEveryObstacle) {
  for (const auto& n : kBuiltins) {
    SCOPED_TRACE(n);
    const Scenario s = cubeplan::scene::loadBuiltinScenario(n).scenario;
    std::vector<std::string> warnings;
    const cubeplan::scene::CollisionWorld world =
        cubeplan::scene::buildCollisionWorld(s, &warnings);
    EXPECT_EQ(world.obstacleCount(), s.obstacles.size());
    if (n.rfind("crater", 0) == 0) {
      ASSERT_EQ(warnings.size(), 1U);  // the crater is an open surface
      EXPECT_EQ(warnings[0].rfind("obstacles[0].mesh: ", 0), 0U) << warnings[0];
    } else {
      EXPECT_TRUE(warnings.empty());
    }
    const Matrix3d goalR =
        s.goal.orientation ? s.goal.orientation->toRotationMatrix() : Matrix3d::Identity();
    const double margin = s.constraints.clearance + 0.02;
    EXPECT_FALSE(world.intersects(s.start.R, s.start.x, margin));
    EXPECT_FALSE(world.intersects(goalR, s.goal.position, margin));
    EXPECT_GT(world.clearance(s.start.R, s.start.x), margin);
    EXPECT_GT(world.clearance(goalR, s.goal.position), margin);
    // Whatever the attitude, the vehicle does not touch anything at the start or the goal.
    for (const Vector3d& r : {Vector3d(0.5, 0, 0), Vector3d(0, -0.5, 0), Vector3d(1.57, 0, 0),
                              Vector3d(0, 1.57, 0), Vector3d(0.3, 0.4, 0.5)}) {
      const Matrix3d R = cubeplan::planner::so3::exp(r);
      EXPECT_GT(world.clearance(R, s.start.x), s.constraints.clearance) << r.transpose();
      EXPECT_GT(world.clearance(R, s.goal.position), s.constraints.clearance) << r.transpose();
    }
  }
}

TEST(ScenarioBuiltin, CraterGoalIsAFewCentimetresAboveTheFloor) {
  const Scenario s = cubeplan::scene::loadBuiltinScenario("crater-acsz").scenario;
  const cubeplan::scene::CollisionWorld world = cubeplan::scene::buildCollisionWorld(s);
  // Upright (thrust axis up, as hovering in gravity demands).
  const double c = world.clearance(Matrix3d::Identity(), s.goal.position);
  EXPECT_GT(c, 0.03);
  EXPECT_LT(c, 0.15);
  // The start hovers about 3 m above the rim.
  const double above = world.clearance(Matrix3d::Identity(), s.start.x);
  EXPECT_GT(above, 2.5);
  EXPECT_LT(above, 3.5);
}

TEST(ScenarioBuiltin, ReconfigurationLeavesAWayAroundTheServicer) {
  const Scenario s = cubeplan::scene::loadBuiltinScenario("reconfiguration-acsz").scenario;
  const double r = 0.5 * s.vehicle.body.size.norm();  // bounding sphere of the vehicle
  ASSERT_EQ(s.obstacles[0].name, "servicer");
  const ObstacleSpec& servicer = s.obstacles[0];
  EXPECT_SAME(servicer.position, Vector3d(0.5, 0, 0));
  EXPECT_SAME(servicer.size, Vector3d(0.5, 0.6, 0.4));
  // The straight line runs through the servicer.
  EXPECT_EQ(pointToBox(Vector3d(0.5, 0, 0), servicer), 0.0);
  // Cubesats: near the path, but at least 0.15 m beyond the straight line's swept volume.
  int cubesats = 0;
  for (std::size_t i = 1; i < s.obstacles.size(); ++i) {
    const ObstacleSpec& o = s.obstacles[i];
    SCOPED_TRACE(o.name);
    EXPECT_SAME(o.size, Vector3d(0.1, 0.1, 0.3));
    const double d = polylineToBox({s.start.x, s.goal.position}, o);
    EXPECT_GE(d, r + 0.15);
    EXPECT_LE(d, r + 0.6);  // close to the path
    ++cubesats;
  }
  EXPECT_GE(cubesats, 3);
  // Detours whose every point keeps the whole vehicle (any attitude) ≥ 0.05 m from all
  // obstacles: around −y, and over the top between the servicer and the upper cubesat.
  const std::vector<std::vector<Vector3d>> detours = {
      {s.start.x, Vector3d(0, -0.55, 0), Vector3d(1, -0.55, 0), s.goal.position},
      {s.start.x, Vector3d(0, 0, 0.45), Vector3d(1, 0, 0.45), s.goal.position}};
  for (const auto& path : detours) {
    for (const ObstacleSpec& o : s.obstacles) {
      EXPECT_GE(polylineToBox(path, o), r + 0.05) << o.name << " via " << path[1].transpose();
    }
  }
}

TEST(ScenarioBuiltin, UnknownNameListsTheAvailableOnes) {
  try {
    (void)cubeplan::scene::loadBuiltinScenario("reconfiguration");
    ADD_FAILURE();
  } catch (const ScenarioError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("unknown built-in scenario \"reconfiguration\""), std::string::npos) << msg;
    EXPECT_NE(msg.find("reconfiguration-acsz"), std::string::npos) << msg;
  }
  EXPECT_THROW((void)cubeplan::scene::loadBuiltinScenario("../scenarios/crater-acsz"),
               ScenarioError);
}

TEST(ScenarioBuiltin, ResourceDirectoryFromTheEnvironment) {
  const fs::path dir = scratch() / "resources";
  fs::create_directories(dir / "scenarios");
  writeText(dir / "scenarios" / "only.json", minimal().dump());
  ::setenv("CUBEPLAN_RESOURCES", dir.c_str(), 1);
  const auto names = cubeplan::scene::builtinScenarioNames();
  const LoadResult r = cubeplan::scene::loadBuiltinScenario("only");
  ::unsetenv("CUBEPLAN_RESOURCES");
  EXPECT_EQ(names, std::vector<std::string>{"only"});
  EXPECT_EQ(r.scenario.name, "only");
  EXPECT_NE(cubeplan::scene::resourceDirectory(), dir.string());
}

TEST(ScenarioWorld, CorruptMeshIsAScenarioErrorNamingTheField) {
  json j = minimal();
  j["obstacles"] =
      json::array({{{"shape", "sphere"}, {"radius", 0.5}, {"position", {5, 0, 0}}},
                   {{"shape", "mesh"},
                    {"mesh", std::string(CUBEPLAN_TEST_DATA) + "/Spider_binary_truncated.stl"},
                    {"position", {0, 0, -5}}}});
  const Scenario s = parse(j).scenario;  // exists: loading does not open it
  try {
    (void)cubeplan::scene::buildCollisionWorld(s);
    ADD_FAILURE();
  } catch (const ScenarioError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.field(), "obstacles[1].mesh");
    EXPECT_EQ(msg.rfind(kFile + ": obstacles[1].mesh: ", 0), 0U) << msg;
    EXPECT_NE(msg.find("Spider_binary_truncated.stl"), std::string::npos) << msg;
  }
}

TEST(ScenarioWorld, NamesAndShapesReachTheWorld) {
  const Scenario s = parse(full()).scenario;
  const cubeplan::scene::CollisionWorld w = cubeplan::scene::buildCollisionWorld(s);
  EXPECT_EQ(w.obstacleNames(), (std::vector<std::string>{"box", "ball", "rock"}));
  EXPECT_SAME(w.vehicleSize(), Vector3d(0.1, 0.2, 0.3));
  // The 1 m rock scaled by 1000 and centred 5 km below: its top face is at z = −4500.
  EXPECT_NEAR(w.clearance(Matrix3d::Identity(), Vector3d(0, 0, -4400)), 100 - 0.15, 1e-6);
}
