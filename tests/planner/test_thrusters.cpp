#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "planner/errors.hpp"
#include "planner/thrusters.hpp"

using cubeplan::planner::ActuationMode;
using cubeplan::planner::AttitudeControl;
using cubeplan::planner::InvalidInput;
using cubeplan::planner::Thruster;
using cubeplan::planner::ThrusterLayout;
using Eigen::Vector3d;
using Eigen::VectorXd;

namespace {

bool contains(const std::vector<std::string>& list, const std::string& item) {
  return std::find(list.begin(), list.end(), item) != list.end();
}

std::string fieldOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidInput& e) {
    return e.field();
  }
  return "<no throw>";
}

std::vector<Thruster> goodThrusters() {
  return {{"a", {0.0, 0.0, -0.1}, {0.0, 0.0, 1.0}, 0.05, 0.0},
          {"b", {0.05, 0.0, 0.0}, {-1.0, 0.0, 0.0}, 0.05, 0.0},
          {"c", {0.0, 0.05, 0.0}, {0.0, -1.0, 0.0}, 0.05, 0.0},
          {"d", {0.0, -0.05, 0.0}, {0.0, 1.0, 0.0}, 0.05, 0.0}};
}

}  // namespace

TEST(ThrusterLayout, VaccoMatrixMatchesThePaper) {
  const ThrusterLayout v = ThrusterLayout::vacco();
  const double a = 15.0 * std::numbers::pi / 180.0;
  const double c = std::cos(a);
  const double s = std::sin(a);
  const double rx = 0.04;
  const double ry = 0.04;
  const double rz = 0.15;
  Eigen::Matrix<double, 6, 5> paper;
  paper << -ry * s, -ry * s, ry * s, ry * s, 0,                                 //
      rz * c + rx * s, -rz * c - rx * s, -rz * c - rx * s, rz * c + rx * s, 0,  //
      ry * c, -ry * c, ry * c, -ry * c, 0,                                      //
      -c, c, c, -c, 0,  // the OCR prints "-r_α" in column 4: it is -cα
      0, 0, 0, 0, 0,    //
      -s, -s, -s, -s, 1;
  ASSERT_EQ(v.B().cols(), 5);
  EXPECT_LE((v.B() - paper).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(v.rank(), 4);
  EXPECT_EQ(v.B().row(4).norm(), 0.0);
  // Rows 2 and 4 (1-based) are proportional.
  const double ratio = v.B()(1, 0) / v.B()(3, 0);
  EXPECT_LE((v.B().row(1) - ratio * v.B().row(3)).norm(), 1e-15);
}

TEST(ThrusterLayout, T10GeometryRankAndPositiveNullVector) {
  const ThrusterLayout t = ThrusterLayout::t10();
  ASSERT_EQ(t.actuatorCount(), 10);
  EXPECT_EQ(t.rank(), 6);
  EXPECT_LE((t.B() * VectorXd::Ones(10)).norm(), 1e-15);
  EXPECT_TRUE(t.positivelySpans());
  EXPECT_EQ(t.mode(), ActuationMode::FullyActuated);
  EXPECT_TRUE(t.limitations().empty());
  EXPECT_FALSE(t.acs().has_value());
  EXPECT_EQ(t.maxRate(), 0.5);
  // Every thruster sits on the 0.1 × 0.1 × 0.3 m box surface and pushes inwards.
  for (const Thruster& th : t.thrusters()) {
    const Vector3d p = th.position;
    EXPECT_LE(std::abs(p.x()), 0.05 + 1e-15);
    EXPECT_LE(std::abs(p.y()), 0.05 + 1e-15);
    EXPECT_LE(std::abs(p.z()), 0.15 + 1e-15);
    EXPECT_LT(p.dot(th.direction), 0.0) << th.name;
    EXPECT_EQ(th.maxThrust, 0.02);
  }
  // Thruster 3: face +x, tangent +y: at (0.05, 0.04, 0.1) pushing -x.
  EXPECT_LE((t.thrusters()[2].position - Vector3d(0.05, 0.04, 0.1)).norm(), 1e-15);
  EXPECT_LE((t.thrusters()[3].position - Vector3d(0.05, -0.04, -0.1)).norm(), 1e-15);
  EXPECT_LE((t.thrusters()[2].direction - Vector3d(-1, 0, 0)).norm(), 1e-15);
}

TEST(ThrusterLayout, Ranks) {
  EXPECT_EQ(ThrusterLayout::acsPlusZ().rank(), 4);
  EXPECT_EQ(ThrusterLayout::acsPlusMinusX().rank(), 4);
  EXPECT_EQ(ThrusterLayout::vacco().rank(), 4);
  EXPECT_EQ(ThrusterLayout::t10().rank(), 6);
}

TEST(ThrusterLayout, ModesAndSpanning) {
  EXPECT_EQ(ThrusterLayout::acsPlusZ().mode(), ActuationMode::SingleAxis);
  EXPECT_EQ(ThrusterLayout::acsPlusMinusX().mode(), ActuationMode::SingleAxis);
  EXPECT_EQ(ThrusterLayout::vacco().mode(), ActuationMode::Underactuated);
  EXPECT_EQ(ThrusterLayout::t10().mode(), ActuationMode::FullyActuated);
  EXPECT_FALSE(ThrusterLayout::acsPlusZ().positivelySpans());
  EXPECT_FALSE(ThrusterLayout::acsPlusMinusX().positivelySpans());
  EXPECT_FALSE(ThrusterLayout::vacco().positivelySpans());
  EXPECT_TRUE(ThrusterLayout::t10().positivelySpans());
  EXPECT_STREQ(cubeplan::planner::toString(ActuationMode::FullyActuated), "fully_actuated");
}

TEST(ThrusterLayout, ActuatorsBoundsAndColumns) {
  const ThrusterLayout z = ThrusterLayout::acsPlusZ();
  EXPECT_EQ(z.actuatorCount(), 4);
  EXPECT_EQ(z.actuatorNames(), (std::vector<std::string>{"thruster_z", "acs_x", "acs_y", "acs_z"}));
  EXPECT_EQ(z.lowerBounds(), (VectorXd(4) << 0.0, -1e-3, -1e-3, -1e-3).finished());
  EXPECT_EQ(z.upperBounds(), (VectorXd(4) << 0.05, 1e-3, 1e-3, 1e-3).finished());
  Eigen::Matrix<double, 6, 4> expected = Eigen::Matrix<double, 6, 4>::Zero();
  expected(5, 0) = 1.0;
  expected(0, 1) = expected(1, 2) = expected(2, 3) = 1.0;
  EXPECT_EQ(z.B(), expected);
  EXPECT_EQ(z.maxRate(), 0.5);

  VectorXd u(4);
  u << 0.01, 1e-4, 2e-4, 3e-4;
  const auto w = cubeplan::planner::wrenchOf(z, u);
  EXPECT_EQ(w, (ThrusterLayout::WrenchVector() << 1e-4, 2e-4, 3e-4, 0, 0, 0.01).finished());
  EXPECT_EQ(fieldOf([&] { cubeplan::planner::wrenchOf(z, VectorXd::Zero(3)); }), "u");
}

TEST(ThrusterLayout, SingleAxisData) {
  const ThrusterLayout z = ThrusterLayout::acsPlusZ();
  EXPECT_EQ(z.thrustAxis(), Vector3d::UnitZ());
  EXPECT_FALSE(z.bidirectional());
  EXPECT_EQ(z.maxAxialThrust(+1), 0.05);
  EXPECT_EQ(z.maxAxialThrust(-1), 0.0);
  EXPECT_EQ(z.minAxialThrust(+1), 0.0);
  EXPECT_EQ(fieldOf([&] { (void)z.maxAxialThrust(0); }), "sense");

  const ThrusterLayout x = ThrusterLayout::acsPlusMinusX();
  EXPECT_EQ(x.thrustAxis(), Vector3d::UnitX());
  EXPECT_TRUE(x.bidirectional());
  EXPECT_EQ(x.maxAxialThrust(+1), 0.05);
  EXPECT_EQ(x.maxAxialThrust(-1), 0.05);

  EXPECT_THROW((void)ThrusterLayout::vacco().thrustAxis(), std::logic_error);
  EXPECT_THROW((void)ThrusterLayout::t10().bidirectional(), std::logic_error);
}

TEST(ThrusterLayout, CustomSingleAxisAndUnderactuatedLayouts) {
  const AttitudeControl acs{2e-3, 0.3};
  // Two +z thrusters on the z axis, different min thrust, unnormalised directions.
  const ThrusterLayout two("twin",
                           {{"z1", {0, 0, -0.15}, {0, 0, 3}, 0.02, 0.001},
                            {"z2", {0, 0, -0.12}, {0, 0, 0.5}, 0.03, 0.004}},
                           acs);
  EXPECT_EQ(two.mode(), ActuationMode::SingleAxis);
  EXPECT_EQ(two.thrusters()[0].direction, Vector3d::UnitZ());
  EXPECT_FALSE(two.bidirectional());
  EXPECT_DOUBLE_EQ(two.maxAxialThrust(+1), 0.05);
  EXPECT_EQ(two.minAxialThrust(+1), 0.001);
  EXPECT_EQ(two.maxRate(), 0.3);

  // An axis that is not a coordinate axis, pushing both ways.
  const Vector3d d = Vector3d(1, 1, 0).normalized();
  const ThrusterLayout diag("diag", {{"p", -0.05 * d, d, 0.02, 0.0}, {"m", 0.05 * d, -d, 0.01}},
                            acs);
  EXPECT_EQ(diag.mode(), ActuationMode::SingleAxis);
  EXPECT_TRUE(diag.bidirectional());
  EXPECT_LE((diag.thrustAxis() - d).norm(), 1e-15);
  EXPECT_EQ(diag.maxAxialThrust(-1), 0.01);

  // Off the CoM line: the thruster makes torque, so it is no longer single-axis.
  const ThrusterLayout off("off", {{"z", {0.01, 0, -0.15}, {0, 0, 1}, 0.02}}, acs);
  EXPECT_EQ(off.mode(), ActuationMode::Underactuated);
  EXPECT_EQ(off.rank(), 4);
  EXPECT_THROW((void)off.thrustAxis(), std::logic_error);

  // Without ACS a single-axis geometry is underactuated.
  const ThrusterLayout bare("bare", {{"z", {0, 0, -0.15}, {0, 0, 1}, 0.02}}, std::nullopt);
  EXPECT_EQ(bare.mode(), ActuationMode::Underactuated);
  EXPECT_EQ(bare.maxRate(), std::numeric_limits<double>::infinity());

  // T10 plus ACS is fully actuated.
  std::vector<Thruster> t10 = ThrusterLayout::t10().thrusters();
  const ThrusterLayout both("t10+acs", t10, acs);
  EXPECT_EQ(both.mode(), ActuationMode::FullyActuated);
  EXPECT_EQ(both.actuatorCount(), 13);

  // Only ACS: rank 3, no force at all.
  const ThrusterLayout wheels("wheels", {}, acs);
  EXPECT_EQ(wheels.rank(), 3);
  EXPECT_EQ(wheels.mode(), ActuationMode::Underactuated);
  EXPECT_TRUE(contains(wheels.limitations(), "no force along body x"));
}

TEST(ThrusterLayout, Limitations) {
  const auto vacco = ThrusterLayout::vacco().limitations();
  EXPECT_FALSE(vacco.empty());
  EXPECT_TRUE(contains(vacco, "no force along body y"));
  EXPECT_TRUE(contains(vacco,
                       "torque about body y and force along body x are coupled (rows 2 "
                       "and 4 of B are dependent)"));
  EXPECT_TRUE(contains(
      vacco, "only 4 of the 6 wrench components can be commanded independently (rank B = 4)"));
  EXPECT_EQ(vacco.size(), 3u) << ::testing::PrintToString(vacco);

  const auto z = ThrusterLayout::acsPlusZ().limitations();
  EXPECT_TRUE(contains(z, "force only along +z"));
  EXPECT_TRUE(contains(z, "no force along body x"));
  EXPECT_TRUE(contains(z, "no force along body y"));

  const auto x = ThrusterLayout::acsPlusMinusX().limitations();
  EXPECT_TRUE(contains(x, "no force along body y"));
  EXPECT_TRUE(contains(x, "no force along body z"));
  EXPECT_FALSE(contains(x, "force only along +x"));

  EXPECT_TRUE(ThrusterLayout::t10().limitations().empty());

  // Full rank but one-way: T10 without thruster t2 (no -z force without torque).
  std::vector<Thruster> t = ThrusterLayout::t10().thrusters();
  t.erase(t.begin() + 1);
  const ThrusterLayout nine("t9", t, std::nullopt);
  EXPECT_EQ(nine.rank(), 6);
  EXPECT_FALSE(nine.positivelySpans());
  EXPECT_EQ(nine.mode(), ActuationMode::Underactuated);
  EXPECT_TRUE(contains(nine.limitations(), "force only along +z"))
      << ::testing::PrintToString(nine.limitations());
}

TEST(ThrusterValidation, BadInputsNameTheField) {
  const AttitudeControl acs{1e-3, 0.5};
  auto build = [&](std::vector<Thruster> t, std::optional<AttitudeControl> a = std::nullopt,
                   double rate = std::numeric_limits<double>::infinity()) {
    return [t, a, rate] { ThrusterLayout("x", t, a, rate); };
  };
  EXPECT_EQ(fieldOf(build(goodThrusters())), "<no throw>");

  auto t = goodThrusters();
  t[3].direction = Vector3d::Zero();
  EXPECT_EQ(fieldOf(build(t)), "thrusters[3].direction");
  t = goodThrusters();
  t[2].direction.x() = std::nan("");
  EXPECT_EQ(fieldOf(build(t)), "thrusters[2].direction");
  t = goodThrusters();
  t[1].position.y() = std::nan("");
  EXPECT_EQ(fieldOf(build(t)), "thrusters[1].position");
  t = goodThrusters();
  t[0].maxThrust = 0.0;
  EXPECT_EQ(fieldOf(build(t)), "thrusters[0].max_thrust");
  t = goodThrusters();
  t[2].maxThrust = -1.0;
  EXPECT_EQ(fieldOf(build(t)), "thrusters[2].max_thrust");
  t = goodThrusters();
  t[1].minThrust = 0.06;
  EXPECT_EQ(fieldOf(build(t)), "thrusters[1].min_thrust");
  t = goodThrusters();
  t[3].minThrust = -0.001;
  EXPECT_EQ(fieldOf(build(t)), "thrusters[3].min_thrust");
  t = goodThrusters();
  t[2].name = "";
  EXPECT_EQ(fieldOf(build(t)), "thrusters[2].name");
  t = goodThrusters();
  t[3].name = "a";
  EXPECT_EQ(fieldOf(build(t)), "thrusters[3].name");

  EXPECT_EQ(fieldOf(build(goodThrusters(), AttitudeControl{-1e-3, 0.5})), "acs.max_torque");
  EXPECT_EQ(fieldOf(build(goodThrusters(), AttitudeControl{0.0, 0.5})), "acs.max_torque");
  EXPECT_EQ(fieldOf(build(goodThrusters(), AttitudeControl{1e-3, 0.0})), "acs.max_rate");
  EXPECT_EQ(fieldOf(build({})), "thrusters");
  EXPECT_EQ(fieldOf(build({}, acs)), "<no throw>");
  EXPECT_EQ(fieldOf(build(goodThrusters(), std::nullopt, 0.0)), "max_rate");
  EXPECT_EQ(fieldOf(build(goodThrusters(), std::nullopt, std::nan(""))), "max_rate");
}
