#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "planner/dynamics.hpp"
#include "planner/planar.hpp"
#include "planner/planning.hpp"
#include "scene/problem.hpp"
#include "scene/scenario.hpp"

namespace {

using namespace cubeplan;

// Plans a built-in air-table scenario and flies the plan's own controls forward from the
// scenario's start with the engine's integrator (RK4, 10 ms): the motion must end at the
// goal pose and velocity, stay in the plane, and match the plan along the way.
void planAndFly(const std::string& name) {
  scene::Scenario s = scene::loadBuiltinScenario(name).scenario;
  s.planner.samples = 150;
  s.planner.iterations = 8;
  s.planner.threads = 1;
  const scene::ScenarioProblem sp = scene::makePlanningProblem(s);
  ASSERT_TRUE(sp.problem.planar);
  const planner::Plan p = planner::plan(sp.problem);
  ASSERT_EQ(p.status, planner::PlanStatus::Planned) << name;
  EXPECT_EQ(p.method, planner::PlanMethod::Planar);
  EXPECT_EQ(p.metrics.allocationFailures, 0);
  EXPECT_EQ(p.metrics.thrustViolations, 0);
  EXPECT_GE(p.minClearance, s.constraints.clearance - 1e-9);
  const planner::Integrator integrator(s.vehicle.body, s.environment);
  const auto& motion = *p.timeline;
  planner::State x = s.start;
  double worst = 0.0;
  const double T = motion.duration();
  for (double t = 0.0; t < T - 1e-9; t += 1.0) {
    x = integrator.integrate(
        x, t, std::min(t + 1.0, T), 0.01,
        [&motion](double tt, const planner::State&) { return motion.at(tt).wrench; });
    worst = std::max(worst, (x.x - motion.at(std::min(t + 1.0, T)).state.x).norm());
  }
  EXPECT_LT(worst, 1e-4) << name;
  EXPECT_LT((x.x - s.goal.position).norm(), 1e-4) << name;
  EXPECT_LT((x.v - s.goal.velocity).norm(), 1e-6) << name;
  const Eigen::Matrix3d Rg = s.goal.orientation->toRotationMatrix();
  EXPECT_LT(
      std::abs(std::remainder(planner::yawOf(x.R) - planner::yawOf(Rg), 2 * std::numbers::pi)),
      1e-5)
      << name;
  EXPECT_NEAR(x.R(2, 2), 1.0, 1e-9);  // still a rotation about z
  EXPECT_NEAR(x.x.z(), s.start.x.z(), 1e-12);
  EXPECT_LT(x.w.norm(), 1e-6);
  // Time reversal is not what the fans do: one fan of each opposite pair is off.
  for (int k = 0; k < p.trajectory.commands.cols(); ++k) {
    EXPECT_EQ(std::min(p.trajectory.commands(0, k), p.trajectory.commands(2, k)), 0.0);
    EXPECT_EQ(std::min(p.trajectory.commands(4, k), p.trajectory.commands(5, k)), 0.0);
  }
}

TEST(AirTable, DockingPlanFliesToTheGoal) {
  planAndFly("airtable-docking");
}
TEST(AirTable, ObstaclesPlanFliesToTheGoal) {
  planAndFly("airtable-obstacles");
}

std::string field(const nlohmann::json& j) {
  try {
    scene::parseScenario(j.dump(), "t.json", "");
  } catch (const scene::ScenarioError& e) {
    return e.field();
  }
  return "";
}

TEST(AirTable, BadInputNamesTheField) {
  const nlohmann::json base =
      nlohmann::json::parse(scene::toJson(scene::loadBuiltinScenario("airtable-docking").scenario));
  EXPECT_EQ(field(base), "");
  nlohmann::json j = base;
  j["start"]["orientation"] = {0.9961946980917455, 0.0, 0.08715574274765817, 0.0};
  EXPECT_EQ(field(j), "start.orientation");
  j = base;
  j["goal"]["position"][2] = 0.01;
  EXPECT_EQ(field(j), "goal.position");
  j = base;
  j["goal"]["position"][0] = 0.95;  // the puck (r = 0.1) would overhang the edge at x = 1
  EXPECT_EQ(field(j), "goal.position");
  j = base;
  j["vehicle"]["thrusters"] = "acs+z";
  EXPECT_EQ(field(j), "vehicle.thrusters");
  j = base;  // a custom layout of fans that push only along +x and turn one way
  j["vehicle"]["thrusters"] = "custom";
  j["vehicle"]["custom_layout"] = {{"thrusters",
                                    {{{"name", "a"},
                                      {"position", {-0.05, 0.05, 0}},
                                      {"direction", {1, 0, 0}},
                                      {"max_thrust", 0.01}},
                                     {{"name", "b"},
                                      {"position", {0, -0.05, 0}},
                                      {"direction", {0, 1, 0}},
                                      {"max_thrust", 0.01}},
                                     {{"name", "c"},
                                      {"position", {0, 0.05, 0}},
                                      {"direction", {0, -1, 0}},
                                      {"max_thrust", 0.01}}}}};
  EXPECT_EQ(field(j), "vehicle.thrusters");
  j = base;
  j["goal"]["velocity"] = {0.006, 0, 0};
  EXPECT_EQ(field(j), "goal.velocity");  // above max_contact_speed
  j = base;
  j["air_table"]["dock_target"] = "nothing";
  EXPECT_EQ(field(j), "air_table.dock_target");
  j = base;
  j["environment"]["model"] = "hcw";
  EXPECT_EQ(field(j), "environment.model");
}

TEST(AirTable, ScenarioRoundTripsWithTheAirTableFields) {
  scene::Scenario s = scene::loadBuiltinScenario("airtable-docking").scenario;
  s.environment.viscousFriction = 0.01;
  s.environment.tilt = Eigen::Vector3d(1e-4, -2e-4, 0.0);
  const scene::Scenario r = scene::parseScenario(scene::toJson(s), "r.json", "").scenario;
  ASSERT_TRUE(r.airTable);
  EXPECT_EQ(r.airTable->dockTarget, "target");
  EXPECT_EQ(r.airTable->size, s.airTable->size);
  EXPECT_EQ(r.airTable->puckRadius, s.airTable->puckRadius);
  EXPECT_EQ(r.environment.viscousFriction, 0.01);
  EXPECT_EQ(r.environment.tilt, s.environment.tilt);
}

TEST(AirTable, PlanarWorldDistances) {
  const planner::PlanarWorld w({-1, -1}, {1, 1}, 0.1,
                               {{"p", planner::PlanarShape::Kind::Circle, {0.5, 0}, 0.1, {}, false},
                                {"b",
                                 planner::PlanarShape::Kind::Polygon,
                                 {},
                                 0,
                                 {{-0.6, -0.1}, {-0.4, -0.1}, {-0.4, 0.1}, {-0.6, 0.1}},
                                 false}});
  EXPECT_NEAR(w.wallClearance({0.85, 0}), 0.05, 1e-12);
  EXPECT_NEAR(w.shapeClearance(0, {0.2, 0}), 0.1, 1e-12);
  EXPECT_NEAR(w.shapeClearance(1, {-0.2, 0}), 0.1, 1e-12);
  EXPECT_NEAR(w.shapeClearance(1, {-0.5, 0}), -0.2, 1e-12);  // inside by 0.1, minus r
  EXPECT_NEAR(w.shapeClearance(1, {-0.2, 0.2}), std::hypot(0.2, 0.1) - 0.1, 1e-12);  // a corner
  EXPECT_TRUE(w.intersects(Eigen::Vector2d(0.25, 0), 0.06));
  EXPECT_FALSE(w.intersects(Eigen::Vector2d(0.25, 0), 0.04));
}

}  // namespace
