#pragma once

#include "planner/inversion.hpp"

namespace cubeplan::planner {

/// How closely an open-loop execution of a plan's controls follows the plan.
struct OpenLoopCheck {
  double maxPositionError = 0.0;  ///< m
  double maxAttitudeError = 0.0;  ///< rad
  double maxRateError = 0.0;      ///< rad/s
  double maxVelocityError = 0.0;  ///< m/s
  State final;                    ///< integrated state at T
};

/// Integrates (1)–(3) forward from the plan's initial state with the plan's exact
/// controls, segment by segment (the torque is discontinuous at the knots), with RK4
/// steps of at most `step`, and compares with the planned motion after every step.
OpenLoopCheck checkOpenLoop(const TrajectoryGenerator& generator, const Motion& motion,
                            double step);

}  // namespace cubeplan::planner
