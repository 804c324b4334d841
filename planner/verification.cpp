#include "planner/verification.hpp"

#include <algorithm>

#include "planner/so3.hpp"

namespace cubeplan::planner {

OpenLoopCheck checkOpenLoop(const TrajectoryGenerator& generator, const Motion& motion,
                            double step) {
  const Integrator integrator(generator.vehicle(), generator.environment());
  OpenLoopCheck out;
  State s = motion.atSegment(0, 0.0).state;
  const double D = motion.segmentDuration();
  for (int seg = 0; seg < motion.segmentCount(); ++seg) {
    const double t0 = seg * D;
    const ControlFunction control = [&](double t, const State&) {
      return motion.atSegment(seg, t - t0).wrench;
    };
    s = integrator.integrate(s, t0, t0 + D, step, control, [&](double t, const State& x) {
      const TrajectoryPoint p = motion.atSegment(seg, t - t0);
      out.maxPositionError = std::max(out.maxPositionError, (x.x - p.state.x).norm());
      out.maxVelocityError = std::max(out.maxVelocityError, (x.v - p.state.v).norm());
      out.maxAttitudeError = std::max(out.maxAttitudeError, so3::angleBetween(x.R, p.state.R));
      out.maxRateError = std::max(out.maxRateError, (x.w - p.state.w).norm());
    });
  }
  out.final = s;
  return out;
}

}  // namespace cubeplan::planner
