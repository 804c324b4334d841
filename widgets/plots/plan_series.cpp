#include "widgets/plots/plan_series.hpp"

#include <string>

#include "planner/errors.hpp"

namespace cubeplan::widgets {

bool PlanSeries::hasTorque() const {
  return hasAcs() || (torque.size() > 0 && torque.cwiseAbs().maxCoeff() > 0.0);
}

PlanSeries planSeries(const planner::Plan& plan, const planner::ThrusterLayout& layout) {
  PlanSeries s;
  const planner::SampledTrajectory& traj = plan.trajectory;
  const int n = static_cast<int>(traj.points.size());
  s.actuatorNames = layout.actuatorNames();
  s.thrusterCount = static_cast<int>(layout.thrusters().size());
  s.iterations = plan.iterations;
  s.waypoints = plan.waypoints;
  if (n > 0 && traj.commands.rows() != layout.actuatorCount()) {
    throw planner::InvalidInput("layout", "layout '" + layout.name() + "' has " +
                                              std::to_string(layout.actuatorCount()) +
                                              " actuators but the plan's commands have " +
                                              std::to_string(traj.commands.rows()) + " rows");
  }
  s.t.resize(n);
  s.position.resize(3, n);
  s.velocity.resize(3, n);
  s.omega.resize(3, n);
  s.torque.resize(3, n);
  s.force.resize(3, n);
  for (int k = 0; k < n; ++k) {
    const planner::TrajectoryPoint& p = traj.points[k];
    s.t[k] = p.t;
    s.position.col(k) = p.state.x;
    s.velocity.col(k) = p.state.v;
    s.omega.col(k) = p.state.w;
    s.torque.col(k) = p.wrench.torque;
    s.force.col(k) = p.wrench.force;
  }
  if (n > 0 && traj.commands.cols() != n) {
    throw planner::InvalidInput("plan.trajectory", "has " + std::to_string(n) +
                                                       " samples but commands for " +
                                                       std::to_string(traj.commands.cols()));
  }
  if (n > 0) {
    s.commands = traj.commands;
  } else {
    s.commands.resize(layout.actuatorCount(), 0);
  }
  return s;
}

}  // namespace cubeplan::widgets
