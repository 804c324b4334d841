#include "planner/planned_motion.hpp"

#include <algorithm>
#include <cmath>

namespace cubeplan::planner {

namespace {

class OwningSplineMotion final : public PlannedMotion {
 public:
  OwningSplineMotion(std::shared_ptr<const TrajectoryGenerator> generator, const Motion& motion)
      : generator_(std::move(generator)), motion_(motion), view_(*generator_, motion_) {}
  double duration() const override { return view_.duration(); }
  const ThrusterLayout& layout() const override { return view_.layout(); }
  TrajectoryPoint at(double t) const override { return view_.at(t); }
  Wrench meanWrench(double t0, double t1) const override { return view_.meanWrench(t0, t1); }

 private:
  std::shared_ptr<const TrajectoryGenerator> generator_;
  Motion motion_;
  SplineMotionView view_;
};

// Exact control of the motion at t, from the segment that contains (t − ε) when
// `fromLeft`, so that an interval ending on a knot integrates the right polynomial.
Wrench wrenchAt(const Motion& motion, double t, bool fromLeft) {
  int seg = motion.position().segmentAt(t);
  double h = t - seg * motion.segmentDuration();
  if (fromLeft && seg > 0 && h <= 1e-12) {
    --seg;
    h = motion.segmentDuration();
  }
  return motion.atSegment(seg, h).wrench;
}

}  // namespace

std::shared_ptr<const PlannedMotion> makeSplineMotion(
    std::shared_ptr<const TrajectoryGenerator> generator, const Motion& motion) {
  return std::make_shared<const OwningSplineMotion>(std::move(generator), motion);
}

TrajectoryPoint SplineMotionView::at(double t) const {
  return motion_.at(std::clamp(t, 0.0, duration()));
}

Wrench SplineMotionView::meanWrench(double t0, double t1) const {
  // 3-point Gauss–Legendre nodes and weights on [0, 1].
  const double g = std::sqrt(0.6);
  const double nodes[3] = {0.5 * (1.0 - g), 0.5, 0.5 * (1.0 + g)};
  const double weights[3] = {5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0};
  Wrench mean;
  if (!(t1 > t0 + 1e-12)) {
    return motion_.at(std::clamp(t0, 0.0, duration())).wrench;
  }
  // Split the interval at the knots so each piece integrates one polynomial segment.
  const double D = motion_.segmentDuration();
  double a = t0;
  while (a < t1 - 1e-12) {
    const double knot = (std::floor(a / D + 1e-12) + 1.0) * D;
    const double b = std::min(knot, t1);
    for (int j = 0; j < 3; ++j) {
      const double t = a + nodes[j] * (b - a);
      const Wrench w = wrenchAt(motion_, t, true);
      const double f = weights[j] * (b - a) / (t1 - t0);
      mean.force += f * w.force;
      mean.torque += f * w.torque;
    }
    a = b;
  }
  return mean;
}

}  // namespace cubeplan::planner
