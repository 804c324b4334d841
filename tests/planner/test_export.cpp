#include <gtest/gtest.h>

#include <numbers>
#include <sstream>

#include "planner/errors.hpp"
#include "planner/export.hpp"
#include "planner/so3.hpp"

namespace cp = cubeplan::planner;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

struct Example {
  std::unique_ptr<cp::TrajectoryGenerator> gen;
  cp::Motion motion;
};

Example example(const cp::ThrusterLayout& layout) {
  cp::BoundaryConditions bc;
  bc.goalPosition = Vector3d(1.0, 0.0, 0.0);
  cp::GeneratorOptions opt;
  opt.waypoints = 4;
  Example e;
  e.gen = std::make_unique<cp::TrajectoryGenerator>(cp::Vehicle{}, cp::Environment::hcw(), layout,
                                                    bc, opt);
  Eigen::Matrix3Xd wp(3, 4);
  std::vector<Matrix3d> att(4, Matrix3d::Identity());
  for (int i = 0; i < 4; ++i) {
    const double f = (i + 1) / 5.0;
    wp.col(i) = Vector3d(f * f * (3 - 2 * f), 0.0, 0.2 * std::sin(std::numbers::pi * f));
  }
  cp::SampledTrajectory traj;
  e.gen->generate(wp, att, e.motion, traj);
  return e;
}

std::vector<std::vector<double>> rows(const std::string& csv) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  std::vector<std::vector<double>> out;
  while (std::getline(in, line)) {
    std::vector<double> r;
    std::istringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ','))
      r.push_back(std::stod(cell));
    out.push_back(r);
  }
  return out;
}

}  // namespace

// The exported command sequence, executed as an actuator would (each row held until the
// next), from the first trajectory row, reaches the goal: within 1 cm and 1 mm/s.
TEST(Export, ZeroOrderHoldCommandsReachTheGoalOpenLoop) {
  for (const auto& layout : {cp::ThrusterLayout::acsPlusZ(), cp::ThrusterLayout::t10()}) {
    const Example e = example(layout);
    const std::string traj = cp::trajectoryCsv(*e.gen, e.motion, 10.0);
    const std::string cmds = cp::commandsCsv(*e.gen, e.motion, 10.0);
    const auto tr = rows(traj);
    ASSERT_EQ(tr.size(), 3001u);
    EXPECT_DOUBLE_EQ(tr.back()[0], 300.0);
    cp::State s;
    s.x = Vector3d(tr[0][1], tr[0][2], tr[0][3]);
    s.v = Vector3d(tr[0][4], tr[0][5], tr[0][6]);
    s.R = cp::so3::fromQuaternion(Eigen::Quaterniond(tr[0][7], tr[0][8], tr[0][9], tr[0][10]));
    s.w = Vector3d(tr[0][11], tr[0][12], tr[0][13]);
    const cp::CommandSequence seq = cp::parseCommandsCsv(cmds);
    ASSERT_EQ(seq.t.size(), 3001u);
    const cp::Integrator integ(cp::Vehicle{}, cp::Environment::hcw());
    // Integrate interval by interval so no RK4 step straddles a command change.
    for (std::size_t k = 0; k + 1 < seq.t.size(); ++k) {
      const cp::Wrench w = seq.wrench[k];
      s = integ.integrate(s, seq.t[k], seq.t[k + 1], 0.05,
                          [&](double, const cp::State&) { return w; });
    }
    EXPECT_LT((s.x - Vector3d(1, 0, 0)).norm(), 0.01) << layout.name();
    EXPECT_LT(s.v.norm(), 1e-3) << layout.name();
    // Header: force, torque, then one column per actuator.
    const std::string header = cmds.substr(0, cmds.find('\n'));
    EXPECT_EQ(header.rfind("t,force_x,force_y,force_z,torque_x,torque_y,torque_z,", 0), 0u);
    for (const std::string& name : layout.actuatorNames()) {
      EXPECT_NE(header.find(name), std::string::npos);
    }
  }
}

TEST(Export, MalformedCommandFilesNameTheLine) {
  try {
    cp::parseCommandsCsv("t,force_x,force_y,force_z,torque_x,torque_y,torque_z\n0,1,2\n");
    FAIL();
  } catch (const cp::InvalidInput& e) {
    EXPECT_EQ(e.field(), "commands.csv");
    EXPECT_NE(std::string(e.what()).find("line 2"), std::string::npos);
  }
  EXPECT_THROW(cp::parseCommandsCsv("time,a\n"), cp::InvalidInput);
}

TEST(Export, TrajectoryCsvReadsBackExactly) {
  const Example e = example(cp::ThrusterLayout::acsPlusZ());
  const std::string traj = cp::trajectoryCsv(*e.gen, e.motion, 10.0);
  const auto tr = rows(traj);
  const cp::TrajectoryRows back = cp::parseTrajectoryCsv(traj);
  ASSERT_EQ(back.t.size(), tr.size());
  for (std::size_t k = 0; k < tr.size(); k += 100) {
    EXPECT_EQ(back.t[k], tr[k][0]);
    EXPECT_EQ(back.states[k].x, Vector3d(tr[k][1], tr[k][2], tr[k][3]));
    EXPECT_EQ(back.states[k].w, Vector3d(tr[k][11], tr[k][12], tr[k][13]));
    const Eigen::Matrix3d R =
        cp::so3::fromQuaternion(Eigen::Quaterniond(tr[k][7], tr[k][8], tr[k][9], tr[k][10]));
    EXPECT_LT((back.states[k].R - R).norm(), 1e-15);
  }
}

TEST(Export, MalformedTrajectoryFilesNameTheLine) {
  const std::string header = "t,x,y,z,vx,vy,vz,qw,qx,qy,qz,wx,wy,wz\n";
  const std::string good = "0,1,2,3,0,0,0,1,0,0,0,0,0,0\n";
  const auto expectLine = [](const std::string& text, const std::string& fragment) {
    try {
      (void)cp::parseTrajectoryCsv(text, "dir/trajectory.csv");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const cp::InvalidInput& e) {
      EXPECT_EQ(e.field(), "dir/trajectory.csv");
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  EXPECT_NO_THROW((void)cp::parseTrajectoryCsv(header + good));
  expectLine("t,x\n" + good, "line 1");
  expectLine(header, "no data row");
  expectLine(header + good + "1,2,3\n", "line 3: expected 14");
  expectLine(header + good + good, "line 3: times must increase");
  expectLine(header + "0,1,2,3,0,0,0,1,0,0,0,0,0,0,7\n", "line 2: expected 14");
  expectLine(header + "0,nan,2,3,0,0,0,1,0,0,0,0,0,0\n", "line 2: expected 14");
  expectLine(header + "0,1,2,3,0,0,0,0,0,0,0,0,0,0\n", "line 2: the quaternion");
}

TEST(Export, PwmOnTimesCarryTheImpulseWithinOneMinimumBit) {
  // A VACCO-like valve set driven by a smooth plan (T10 here: ten one-way thrusters).
  const cp::ThrusterLayout layout = cp::ThrusterLayout::t10();
  cp::BoundaryConditions bc;
  bc.goalPosition = Vector3d(0.5, 0.2, -0.1);
  cp::GeneratorOptions opt;
  opt.horizon = 120.0;
  opt.waypoints = 1;
  auto gen = std::make_shared<const cp::TrajectoryGenerator>(cp::Vehicle{}, cp::Environment::hcw(),
                                                             layout, bc, opt);
  Eigen::Matrix3Xd wp(3, 1);
  wp.col(0) = Vector3d(0.25, 0.3, 0.0);
  std::vector<Matrix3d> att{Matrix3d::Identity()};
  cp::Motion motion;
  cp::SampledTrajectory traj;
  gen->generate(wp, att, motion, traj);
  const auto timeline = cp::makeSplineMotion(gen, motion);
  const double rate = 10.0, minOn = 0.02;
  const std::string plain = cp::commandsCsv(*timeline, rate);
  const std::string pwm = cp::commandsCsv(*timeline, rate, cp::PwmOptions{minOn});
  std::istringstream in(pwm);
  std::string line;
  std::getline(in, line);
  const auto nThr = layout.thrusters().size();
  const auto nAct = static_cast<std::size_t>(layout.actuatorCount());
  EXPECT_NE(line.find(layout.thrusters()[0].name + "_on_time"), std::string::npos);
  std::vector<double> commanded(nThr, 0.0), delivered(nThr, 0.0);
  int rows = 0;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::istringstream cells(line);
    for (std::string c; std::getline(cells, c, ',');) {
      v.push_back(std::stod(c));
    }
    ASSERT_EQ(v.size(), 7 + nAct + nThr);
    for (std::size_t i = 0; i < nThr; ++i) {
      const double uMax = layout.thrusters()[i].maxThrust;
      const double on = v[7 + nAct + i];
      EXPECT_TRUE(on == 0.0 || (on >= minOn - 1e-12 && on <= 1.0 / rate + 1e-12)) << on;
      commanded[i] += v[7 + i] / rate;
      delivered[i] += on * uMax;
      // On every prefix the delivered impulse trails the commanded one by < one bit.
      EXPECT_LE(delivered[i], commanded[i] + 1e-12);
      EXPECT_LT(commanded[i] - delivered[i], minOn * uMax + 1e-12);
    }
    ++rows;
  }
  EXPECT_EQ(rows, 1201);
  // The wrench columns are those of the plain export: replay reads them unchanged.
  EXPECT_EQ(cp::parseCommandsCsv(pwm).wrench.size(), cp::parseCommandsCsv(plain).wrench.size());
  EXPECT_THROW((void)cp::commandsCsv(*timeline, rate, cp::PwmOptions{0.0}), cp::InvalidInput);
}

TEST(Export, RowsEndAtTheHorizonEvenWhenItIsNotAWholeNumberOfRows) {
  EXPECT_EQ(cp::exportTimes(1.0, 10.0).size(), 11u);
  const std::vector<double> t = cp::exportTimes(1.05, 10.0);
  ASSERT_EQ(t.size(), 12u);
  EXPECT_DOUBLE_EQ(t[10], 1.0);
  EXPECT_EQ(t.back(), 1.05);  // exactly T: the last interval, [1.0, 1.05], is shorter
  EXPECT_THROW((void)cp::exportTimes(1.0, 0.0), cp::InvalidInput);
  // A plan over T = 120.05 s: both files end at T and the commands' impulse is complete.
  cp::BoundaryConditions bc;
  bc.goalPosition = Vector3d(0.3, 0.0, 0.0);
  cp::GeneratorOptions opt;
  opt.horizon = 120.05;
  opt.waypoints = 1;
  opt.controlStep = 0.05;
  auto gen = std::make_shared<const cp::TrajectoryGenerator>(cp::Vehicle{}, cp::Environment::none(),
                                                             cp::ThrusterLayout::t10(), bc, opt);
  Eigen::Matrix3Xd wp(3, 1);
  wp.col(0) = Vector3d(0.15, 0.05, 0.0);
  std::vector<Matrix3d> att{Matrix3d::Identity()};
  cp::Motion motion;
  cp::SampledTrajectory traj;
  gen->generate(wp, att, motion, traj);
  const auto timeline = cp::makeSplineMotion(gen, motion);
  const cp::CommandSequence seq = cp::parseCommandsCsv(cp::commandsCsv(*timeline, 10.0));
  EXPECT_EQ(seq.t.back(), 120.05);
  const cp::Integrator integrator(cp::Vehicle{}, cp::Environment::none());
  cp::State s = timeline->at(0.0).state;
  for (std::size_t k = 0; k + 1 < seq.t.size(); ++k) {
    const cp::Wrench w = seq.wrench[k];
    s = integrator.integrate(s, seq.t[k], seq.t[k + 1], 0.05,
                             [&w](double, const cp::State&) { return w; });
  }
  EXPECT_LT((s.x - bc.goalPosition).norm(), 1e-4);
  EXPECT_LT(s.v.norm(), 1e-5);
}
