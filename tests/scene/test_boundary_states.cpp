// Every built-in scenario's plan starts at the scenario's start state and ends at its goal:
// the exported commands, executed open loop with the equations of motion from the
// scenario's own start state, reach the goal position, velocity, rate and (where the goal
// gives one) attitude.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "planner/attitude_phases.hpp"
#include "planner/dynamics.hpp"
#include "planner/export.hpp"
#include "planner/inversion.hpp"
#include "planner/planning.hpp"
#include "planner/so3.hpp"
#include "scene/problem.hpp"
#include "scene/scenario.hpp"

namespace cp = cubeplan::planner;
namespace cs = cubeplan::scene;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Small {
  int samples;
  int iterations;
  std::uint64_t seed;
};

// Small settings that plan each scenario in a second or two (with these seeds they find a
// feasible plan).
Small smallSettings(const std::string& name) {
  if (name == "crater-acsz") {
    return {300, 10, 3};
  }
  if (name == "reconfiguration-vacco") {
    return {200, 5, 1};
  }
  if (name == "reconfiguration-acsz" || name == "reconfiguration-acsx") {
    return {200, 6, 1};
  }
  return {200, 6, 3};
}

class BoundaryStates : public testing::TestWithParam<std::string> {};

}  // namespace

TEST_P(BoundaryStates, ThePlanStartsAtTheStartAndItsCommandsEndAtTheGoal) {
  const std::string name = GetParam();
  {
    cs::Scenario s = cs::loadBuiltinScenario(name).scenario;
    const Small small = smallSettings(name);
    s.planner.samples = small.samples;
    s.planner.iterations = small.iterations;
    s.planner.seed = small.seed;
    s.planner.threads = 2;
    const cs::ScenarioProblem sp = cs::makePlanningProblem(s);
    const cp::Plan plan = cp::plan(sp.problem);
    ASSERT_EQ(plan.status, cp::PlanStatus::Planned) << cp::toString(plan.optimizerStatus);
    ASSERT_TRUE(plan.timeline);

    // The plan's first state is the start state (attitude and rate included).
    const cp::State first = plan.timeline->at(0.0).state;
    EXPECT_LT(cp::so3::angleBetween(first.R, s.start.R), 0.1 * kDeg);
    EXPECT_LT((first.w - s.start.w).norm(), 1e-5);
    EXPECT_LT((first.x - s.start.x).norm(), 1e-9);
    EXPECT_LT((first.v - s.start.v).norm(), 1e-9);
    const cp::TrajectoryPoint& row0 = plan.trajectory.points.front();
    EXPECT_LT(cp::so3::angleBetween(row0.state.R, s.start.R), 0.1 * kDeg);
    EXPECT_LT((row0.state.w - s.start.w).norm(), 1e-5);

    // commands.csv as `plan` writes it (10 Hz), executed open loop from the start state.
    const cp::CommandSequence seq = cp::parseCommandsCsv(cp::commandsCsv(*plan.timeline, 10.0));
    ASSERT_GE(seq.t.size(), 2u);
    EXPECT_NEAR(seq.t.back(), plan.timeline->duration(), 1e-9);
    const cp::Integrator integrator(s.vehicle.body, sp.problem.environment);
    cp::State x = s.start;
    for (std::size_t k = 0; k + 1 < seq.t.size(); ++k) {
      const cp::Wrench w = seq.wrench[k];
      x = integrator.integrate(x, seq.t[k], seq.t[k + 1], 0.05,
                               [&w](double, const cp::State&) { return w; });
    }
    EXPECT_LT((x.x - s.goal.position).norm(), s.goal.positionTolerance);
    EXPECT_LT((x.v - s.goal.velocity).norm(), s.goal.velocityTolerance);
    EXPECT_LE((x.w - s.goal.angularVelocity).norm(), 1e-4);
    if (s.goal.orientation) {
      EXPECT_LE(cp::so3::angleBetween(x.R, s.goal.orientation->normalized().toRotationMatrix()),
                0.5 * kDeg);
    }
    // The sampled plan (checks, cost, exports) ends at the goal at the plan's end, its
    // times increasing (an end slew shorter than the start slew included).
    const cp::TrajectoryPoint& end = plan.trajectory.points.back();
    EXPECT_NEAR(end.t, plan.timeline->duration(), 1e-9);
    EXPECT_LT((end.state.x - s.goal.position).norm(), 1e-6);
    for (std::size_t k = 1; k < plan.trajectory.points.size(); ++k) {
      ASSERT_GT(plan.trajectory.points[k].t, plan.trajectory.points[k - 1].t) << k;
    }
    // The plan itself ends at the goal rate (and attitude): the open-loop result is not luck.
    const cp::State last = plan.timeline->at(plan.timeline->duration()).state;
    EXPECT_LT((last.w - s.goal.angularVelocity).norm(), 1e-9);
    EXPECT_LT((last.x - s.goal.position).norm(), 1e-6);
    EXPECT_LT((last.v - s.goal.velocity).norm(), 1e-6);
    if (s.goal.orientation) {
      EXPECT_LT(cp::so3::angleBetween(last.R, s.goal.orientation->normalized().toRotationMatrix()),
                1e-6);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Builtin, BoundaryStates, testing::ValuesIn(cs::builtinScenarioNames()),
                         [](const testing::TestParamInfo<std::string>& info) {
                           std::string n = info.param;
                           for (char& c : n) {
                             c = c == '-' ? '_' : c;
                           }
                           return n;
                         });

TEST(AttitudePhases, SingleAxisSlewsArePartOfThePlanAndItsCost) {
  cs::Scenario s = cs::loadBuiltinScenario("reconfiguration-acsz").scenario;
  s.planner.samples = 200;
  s.planner.iterations = 6;
  s.planner.seed = 1;
  const cs::ScenarioProblem sp = cs::makePlanningProblem(s);
  const cp::Plan plan = cp::plan(sp.problem);
  ASSERT_EQ(plan.status, cp::PlanStatus::Planned);
  // Start slew + thrust phase + end slew; the slews hold no force.
  const double T = plan.generator->options().horizon;
  const double D = plan.timeline->duration();
  ASSERT_GT(D, T);
  EXPECT_EQ(plan.trajectory.points.back().t, D);
  EXPECT_NEAR(plan.metrics.duration, D, 1e-9);
  const double ts = 0.5 * (D - T);
  EXPECT_EQ(plan.timeline->at(0.5 * ts).wrench.force.norm(), 0.0);
  EXPECT_EQ(plan.timeline->at(D - 0.5 * ts).wrench.force.norm(), 0.0);
  EXPECT_GT(plan.timeline->at(0.5 * ts).wrench.torque.norm(), 0.0);
  // The cost (39) integrates the slews' torque too: more than the thrust phase alone.
  double thrustPhase = 0.0;
  const cp::SampledTrajectory& traj = plan.trajectory;
  for (std::size_t k = 1; k < traj.points.size(); ++k) {
    const double t = traj.points[k - 1].t;
    if (t >= ts - 1e-9 && t < ts + T - 1e-9) {
      const auto i = static_cast<Eigen::Index>(k);
      thrustPhase += 0.5 * (traj.points[k].t - t) *
                     (traj.commands(0, i) + traj.commands.col(i).tail(3).norm() +
                      traj.commands(0, i - 1) + traj.commands.col(i - 1).tail(3).norm());
    }
  }
  EXPECT_GT(plan.cost, thrustPhase);
  EXPECT_LT(plan.cost, thrustPhase + 0.05);
  EXPECT_LE(plan.metrics.peakRate, sp.problem.layout.maxRate());
}

// Found by `bench --study` (placement 6, N = 1000): a sample whose thrust phase ends at a
// singular point (the thrust axis half a turn from the desired one) made the end slew's
// fit throw "R0: must be a rotation matrix" out of the evaluator, which stopped the whole
// optimization: the inversion's attitude there was not a rotation. It now is (a half turn,
// inversion.hpp), so the slews meet it and the sample stays what its singular point makes
// it: infeasible. The thrust phase here is a real one: an ACS+Z vehicle held upright
// (R_d = I) and pushed straight down, singular while it accelerates downwards.
TEST(AttitudePhases, ASingularThrustPhaseEndIsFittedNotThrown) {
  const cs::Scenario s = cs::loadBuiltinScenario("reconfiguration-acsz").scenario;
  const cs::ScenarioProblem sp = cs::makePlanningProblem(s);
  const cp::PlanningProblem& p = sp.problem;
  const cp::AttitudePhases phases(p.vehicle, p.environment, p.layout, p.boundary,
                                  p.goalAttitudeFree, p.generator.controlStep);
  ASSERT_TRUE(phases.active());

  cp::BoundaryConditions down;
  down.goalPosition = Eigen::Vector3d(0.0, 0.0, -1.0);
  cp::GeneratorOptions o;
  o.waypoints = 2;
  const cp::TrajectoryGenerator gen(p.vehicle, cp::Environment::none(), p.layout, down, o);
  Eigen::Matrix3Xd positions(3, 2);
  positions.col(0) = Eigen::Vector3d(0.0, 0.0, -0.1);
  positions.col(1) = Eigen::Vector3d(0.0, 0.0, -0.9);
  cp::Motion motion;
  cp::SampledTrajectory traj;
  gen.generate(positions, std::vector<Eigen::Matrix3d>(2, Eigen::Matrix3d::Identity()), motion,
               traj);
  const cp::TrajectoryPoint* last = nullptr;
  for (const cp::TrajectoryPoint& q : traj.points) {
    if (q.singular) {
      last = &q;
    }
  }
  ASSERT_NE(last, nullptr);
  cp::TrajectoryPoint first;
  first.state.R = phases.thrustBoundary().start.R;
  cp::PhaseCurves curves;
  ASSERT_NO_THROW(phases.fit(first, *last, curves));
  const cp::TrajectoryPoint end = phases.endAt(curves, 0.0);
  EXPECT_TRUE(cp::so3::isRotation(end.state.R));
}
