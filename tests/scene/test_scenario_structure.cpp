// scene::validate on scenarios in memory, operator== on the scenario types, the one
// PlannerSpec → CrossEntropySettings mapping, and the write/read round trip of the start
// attitude (a fuzz finding).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "planner/cross_entropy.hpp"
#include "scene/problem.hpp"
#include "scene/scenario.hpp"

namespace fs = std::filesystem;
namespace cs = cubeplan::scene;

namespace {

std::string data(const std::string& name) {
  return std::string(CUBEPLAN_TEST_DATA) + "/" + name;
}

cs::Scenario valid() {
  cs::Scenario s = cs::loadBuiltinScenario("reconfiguration-acsz").scenario;
  EXPECT_TRUE(cs::validate(s).empty());
  return s;
}

// The fields named by validate(s), in order.
std::vector<std::string> fields(const cs::Scenario& s) {
  std::vector<std::string> out;
  for (const cs::ValidationIssue& i : cs::validate(s)) {
    out.push_back(i.field);
  }
  return out;
}

bool names(const cs::Scenario& s, const std::string& field) {
  const auto f = fields(s);
  return std::find(f.begin(), f.end(), field) != f.end();
}

}  // namespace

TEST(ScenarioValidate, EveryBuiltinScenarioIsValid) {
  for (const std::string& name : cs::builtinScenarioNames()) {
    const cs::Scenario s = cs::loadBuiltinScenario(name).scenario;
    EXPECT_TRUE(cs::validate(s).empty()) << name << ": " << cs::validate(s).front().field;
  }
}

TEST(ScenarioValidate, NamesTheFieldOfAnEditedValueTheReaderWouldRefuse) {
  {
    cs::Scenario s = valid();
    s.vehicle.body.mass = -1.0;
    EXPECT_TRUE(names(s, "vehicle.mass"));
  }
  {
    cs::Scenario s = valid();
    s.planner.samples = 1;
    EXPECT_TRUE(names(s, "planner.samples"));
  }
  {
    cs::Scenario s = valid();
    s.planner.iterations = 0;  // the engine calls it max_iterations; the file, iterations
    EXPECT_TRUE(names(s, "planner.iterations"));
  }
  {
    cs::Scenario s = valid();
    s.horizon.free = true;
    s.horizon.min = 200.0;
    s.horizon.max = 100.0;
    s.horizon.duration = 150.0;
    EXPECT_TRUE(names(s, "horizon.min"));
    EXPECT_TRUE(names(s, "horizon.duration"));
  }
  {
    cs::Scenario s = valid();
    s.goal.positionTolerance = 0.0;
    s.constraints.clearance = std::nan("");
    EXPECT_EQ(fields(s),
              (std::vector<std::string>{"goal.position_tolerance", "constraints.clearance"}));
  }
  {
    cs::Scenario s = valid();
    cs::ObstacleSpec a;
    a.name = "rock";
    a.shape = cs::ObstacleSpec::Shape::Sphere;
    a.radius = 0.5;
    a.position = {5.0, 5.0, 5.0};
    cs::ObstacleSpec b = a;
    b.radius = 0.0;
    b.position = {-5.0, 5.0, 5.0};
    s.obstacles = {a, b};
    EXPECT_EQ(fields(s), (std::vector<std::string>{"obstacles[1].name", "obstacles[1].radius"}));
  }
  {
    cs::Scenario s = valid();
    cs::ObstacleSpec m;
    m.name = "rock";
    m.shape = cs::ObstacleSpec::Shape::Mesh;
    m.mesh = m.meshResolved = "/nonexistent/rock.stl";
    m.position = {5.0, 5.0, 5.0};
    s.obstacles = {m};
    const auto issues = cs::validate(s);
    ASSERT_EQ(issues.size(), 1u);
    EXPECT_EQ(issues[0].field, "obstacles[0].mesh");
    EXPECT_NE(issues[0].problem.find("not found"), std::string::npos);
  }
  {
    cs::Scenario s = valid();
    s.constraints.fieldOfView = cs::ConeSpec{};
    s.constraints.fieldOfView->halfAngle = 4.0;  // rad, > π
    EXPECT_EQ(fields(s), std::vector<std::string>{"constraints.field_of_view.half_angle_deg"});
  }
}

TEST(ScenarioValidate, TheReaderReportsTheFirstIssueWithTheFile) {
  cs::Scenario s = valid();
  s.planner.eliteFraction = 0.001;  // with 1000 samples the elite has one sample: valid
  EXPECT_TRUE(cs::validate(s).empty());
  s.planner.smoothing = 0.0;
  try {
    (void)cs::parseScenario(cs::toJson(s), "edited.json", "/");
    FAIL() << "smoothing 0 accepted";
  } catch (const cs::ScenarioError& e) {
    EXPECT_EQ(e.file(), "edited.json");
    EXPECT_EQ(e.field(), "planner.smoothing");
    EXPECT_EQ(e.field(), cs::validate(s).front().field);
  }
}

TEST(ScenarioEquality, EveryFieldCounts) {
  const cs::Scenario a = valid();
  EXPECT_EQ(a, a);
  cs::Scenario b = a;
  b.planner.threads = 3;
  EXPECT_NE(a, b);
  b = a;
  b.vehicle.body.inertia.x() += 1e-9;
  EXPECT_NE(a, b);
  b = a;
  b.goal.orientation = Eigen::Quaterniond::Identity();
  EXPECT_NE(a, b);
  b = a;
  b.environment.tilt.y() = 1e-6;
  EXPECT_NE(a, b);
  b = a;
  b.start.R = Eigen::AngleAxisd(1e-6, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_NE(a, b);
}

TEST(ScenarioEquality, QuaternionsCompareByCoefficientsSoMinusQIsAnotherValue) {
  cs::ObstacleSpec a;
  a.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()));
  cs::ObstacleSpec b = a;
  EXPECT_EQ(a, b);
  b.orientation.coeffs() = -a.orientation.coeffs();  // the same rotation, another value
  EXPECT_NE(a, b);
}

TEST(ScenarioEquality, SameSceneIgnoresNameAndOptimizerSettingsButNotTheAirTable) {
  const cs::Scenario a = valid();
  cs::Scenario b = a;
  b.name = "other";
  b.description = "other";
  b.planner.samples = 17;
  b.sourcePath = "/elsewhere.json";
  EXPECT_TRUE(cs::sameScene(a, b));
  b.airTable = cs::AirTableSpec{};
  EXPECT_FALSE(cs::sameScene(a, b));
}

TEST(PlannerSpec, OptimizerSettingsCarryEveryField) {
  cs::PlannerSpec p;
  p.samples = 321;
  p.eliteFraction = 0.25;
  p.iterations = 7;
  p.klTolerance = 0.5;
  p.smoothing = 0.3;
  p.components = 0;
  p.maxComponents = 6;
  p.seed = 99;
  p.threads = 2;
  const cubeplan::planner::CrossEntropySettings ce = p.optimizerSettings();
  EXPECT_EQ(ce.samples, 321);
  EXPECT_EQ(ce.eliteFraction, 0.25);
  EXPECT_EQ(ce.maxIterations, 7);
  EXPECT_EQ(ce.klTolerance, 0.5);
  EXPECT_EQ(ce.smoothing, 0.3);
  EXPECT_EQ(ce.components, 0);
  EXPECT_EQ(ce.maxComponents, 6);
  EXPECT_EQ(ce.minElite, std::min(cubeplan::planner::CrossEntropySettings{}.minElite, 81));
  EXPECT_EQ(ce.seed, 99u);
  EXPECT_EQ(ce.threads, 2);
  // The planning problem uses the same mapping.
  cs::Scenario s = valid();
  s.planner = p;
  const cs::ScenarioProblem sp = cs::makePlanningProblem(s);
  EXPECT_EQ(sp.problem.optimizer.samples, 321);
  EXPECT_EQ(sp.problem.optimizer.maxIterations, 7);
  EXPECT_EQ(sp.problem.optimizer.seed, 99u);
}

// Fuzz finding: a start quaternion that is not unit to full precision is normalised on
// reading and stored as a rotation matrix; the writer writes that matrix's quaternion,
// which reads back a few ulp away. The round trip is the same scene within the stated
// start-attitude tolerance (1e-14 per matrix entry).
TEST(ScenarioRoundTrip, StartQuaternionNotUnitToFullPrecision) {
  const cs::LoadResult first =
      cs::loadScenario(data("fuzz/scenario-start-quaternion-not-unit.json"));
  const cs::LoadResult again =
      cs::parseScenario(cs::toJson(first.scenario), "again.json", fs::path(data("fuzz")).string());
  EXPECT_TRUE(cs::sameScene(first.scenario, again.scenario));
  const double d = (first.scenario.start.R - again.scenario.start.R).cwiseAbs().maxCoeff();
  EXPECT_LE(d, cs::kStartAttitudeTolerance);
}

TEST(ScenarioRoundTrip, EveryBuiltinScenarioIsTheSameSceneAfterWriteAndRead) {
  for (const std::string& name : cs::builtinScenarioNames()) {
    const cs::Scenario s = cs::loadBuiltinScenario(name).scenario;
    const cs::Scenario t = cs::parseScenario(cs::toJson(s), s.sourcePath,
                                             fs::path(s.sourcePath).parent_path().string())
                               .scenario;
    EXPECT_TRUE(cs::sameScene(s, t)) << name;
  }
}
