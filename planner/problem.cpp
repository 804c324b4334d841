#include "planner/problem.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "planner/errors.hpp"

namespace cubeplan::planner {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

void requireUnit(const Vector3d& v, const std::string& field) {
  if (!v.allFinite() || v.norm() < 1e-9) {
    throw InvalidInput(field, "must be a finite non-zero direction");
  }
}

void validateCone(const ConeConstraint& c, const std::string& field) {
  requireUnit(c.axis, field + ".axis");
  requireUnit(c.sensor, field + ".sensor");
  requireFinite(c.halfAngle, field + ".half_angle");
  if (c.halfAngle <= 0.0 || c.halfAngle >= std::acos(-1.0)) {
    throw InvalidInput(field + ".half_angle", "must lie strictly between 0 and 180 degrees");
  }
}
std::string seconds(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g s", v);
  return buf;
}
}  // namespace

void PlanningConstraints::validate() const {
  if (std::isnan(maxSpeed) || maxSpeed <= 0.0) {
    throw InvalidInput("constraints.max_speed", "must be positive");
  }
  if (std::isnan(maxRate) || maxRate <= 0.0) {
    throw InvalidInput("constraints.max_rate", "must be positive");
  }
  requireNonNegative(clearance, "constraints.clearance");
  if (fieldOfView) {
    validateCone(*fieldOfView, "constraints.field_of_view");
  }
  if (keepOut) {
    validateCone(*keepOut, "constraints.sun_keep_out");
  }
}

void SeedingSettings::validate() const {
  if (iterations < 1) {
    throw InvalidInput("planner.seeding_iterations",
                       "must be at least 1, got " + std::to_string(iterations));
  }
  if (paths < 1 || paths > 16) {
    throw InvalidInput("planner.seeding_paths",
                       "must be between 1 and 16, got " + std::to_string(paths));
  }
}

const char* toString(SeedingMethod method) {
  switch (method) {
    case SeedingMethod::None:
      return "none";
    case SeedingMethod::RrtStar:
      return "rrt_star";
  }
  return "unknown";
}

void PlanningProblem::validate() const {
  vehicle.validate();
  environment.validate();
  boundary.validate();
  generator.validate();
  constraints.validate();
  optimizer.validate();
  seeding.validate();
  descent.validate();
  if (seeding.method != SeedingMethod::None &&
      (planar || layout.mode() == ActuationMode::Underactuated)) {
    throw InvalidInput("planner.seeding",
                       std::string("RRT* seeding is available for the spline planners (fully "
                                   "actuated and single-axis layouts), not for ") +
                           (planar ? "the air table" : "burn-coast planning (this layout)") +
                           "; use \"none\"");
  }
  requireNonNegative(positionSpread, "planner.position_spread");
  requirePositive(attitudeSpread, "planner.attitude_spread");
  if (cost == CostModel::TimeFuel) {
    requireNonNegative(lambda, "cost.lambda");
  }
  if (generator.waypoints < 1) {
    throw InvalidInput("planner.waypoints", "planning needs at least one waypoint");
  }
  if (freeHorizon) {
    const HorizonRange& r = *freeHorizon;
    requireNonNegative(r.min, "horizon.min");
    requirePositive(r.max, "horizon.max");
    if (r.min > r.max) {
      throw InvalidInput("horizon.min", "must not exceed horizon.max = " + seconds(r.max) +
                                            ", got " + seconds(r.min));
    }
    if (generator.horizon < r.min || generator.horizon > r.max) {
      throw InvalidInput("horizon.duration", "the initial guess must lie within [min, max] = [" +
                                                 seconds(r.min) + ", " + seconds(r.max) +
                                                 "], got " + seconds(generator.horizon));
    }
    if (HorizonGrid(r, generator.controlStep).empty()) {
      throw InvalidInput(
          "horizon.max",
          "the range [min, max] = [" + seconds(r.min) + ", " + seconds(r.max) +
              "] holds no whole number of control steps (h = " + seconds(generator.controlStep) +
              "); widen it or shorten planner.control_step");
    }
  }
}

const char* toString(PlanStatus status) {
  switch (status) {
    case PlanStatus::Planned:
      return "planned";
    case PlanStatus::NoFeasiblePlan:
      return "no_feasible_plan";
    case PlanStatus::Cancelled:
      return "cancelled";
  }
  return "unknown";
}

const char* toString(PlanMethod method) {
  switch (method) {
    case PlanMethod::Flatness:
      return "flatness";
    case PlanMethod::Inversion:
      return "inversion";
    case PlanMethod::BurnCoast:
      return "burn_coast";
    case PlanMethod::Planar:
      return "planar";
  }
  return "unknown";
}

void checkStartAndGoal(const PlanningProblem& problem, const Matrix3d& goalAttitude) {
  if (!problem.collision) {
    return;
  }
  const BoundaryConditions& boundary = problem.boundary;
  const double c0 = problem.collision->clearance(boundary.start.R, boundary.start.x);
  if (c0 < problem.constraints.clearance) {
    throw InvalidInput("start.position",
                       c0 < 0.0 ? "the vehicle at the start intersects an obstacle"
                                : "the vehicle at the start is closer to an obstacle than "
                                  "constraints.clearance");
  }
  // At the goal attitude as given (for a single-axis vehicle the desired one; the
  // trajectory check covers the attitude the plan actually reaches).
  const double cg = problem.collision->clearance(goalAttitude, boundary.goalPosition) -
                    problem.constraints.clearance;
  if (cg < 0.0) {
    throw InvalidInput("goal.position",
                       "the vehicle at the goal intersects an obstacle (or is closer than "
                       "constraints.clearance): the goal is unreachable");
  }
}
}  // namespace cubeplan::planner
