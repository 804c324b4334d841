#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "planner/cross_entropy.hpp"
#include "planner/planning.hpp"
#include "planner/thrusters.hpp"

/// The numbers the plan plots draw, copied out of a planner::Plan (Qt-free, copyable, safe
/// to hand to another thread).
namespace cubeplan::widgets {

struct PlanSeries {
  std::vector<double> t;      ///< sample times, s
  Eigen::Matrix3Xd position;  ///< frame axes, m
  Eigen::Matrix3Xd velocity;  ///< frame axes, m/s
  Eigen::Matrix3Xd omega;     ///< body axes, rad/s
  Eigen::Matrix3Xd torque;    ///< control torque, body axes, N·m
  Eigen::Matrix3Xd force;     ///< control force, body axes, N
  Eigen::MatrixXd commands;   ///< actuators × samples: thrusters in N, then ACS in N·m
  std::vector<std::string> actuatorNames;  ///< one per row of `commands`
  int thrusterCount = 0;       ///< the first thrusterCount rows are thrusters, the rest ACS
  Eigen::Matrix3Xd waypoints;  ///< the plan's waypoints, frame axes, m
  std::vector<planner::CrossEntropyStatistics> iterations;  ///< one per optimizer iteration

  int sampleCount() const { return static_cast<int>(t.size()); }
  /// The layout has ACS torque channels.
  bool hasAcs() const { return static_cast<int>(actuatorNames.size()) > thrusterCount; }
  /// There is something to draw in a torque plot: ACS channels, or a control torque
  /// that is not zero at every sample (a layout steering with its thrusters).
  bool hasTorque() const;
};

/// Copies `plan.trajectory` (times, states, body wrench, actuator commands),
/// `plan.waypoints` and `plan.iterations`; `layout` names the actuators (it must be the
/// layout the plan was made with: InvalidInput "layout" when its actuator count does not
/// match the trajectory's commands). A plan without trajectory gives empty series and
/// keeps the iteration statistics.
PlanSeries planSeries(const planner::Plan& plan, const planner::ThrusterLayout& layout);

}  // namespace cubeplan::widgets
