#pragma once

#include <memory>

#include "planner/inversion.hpp"

namespace cubeplan::planner {

/// A planned motion as the exporters, checks and viewers see it, whatever method made
/// it: the state and the control at any time of [0, T], and the exact mean of the
/// control over an interval (what a zero-order-hold command sequence must carry to
/// reproduce each interval's impulse).
///
/// Contract: immutable after construction; every method is safe to call concurrently.
class PlannedMotion {
 public:
  virtual ~PlannedMotion() = default;
  virtual double duration() const = 0;
  virtual const ThrusterLayout& layout() const = 0;
  /// State, accelerations and body control wrench at t (clamped into [0, T]). At a time
  /// where the control jumps, the control of the interval that starts there.
  virtual TrajectoryPoint at(double t) const = 0;
  /// (1 / (t1 − t0)) ∫ wrench dt over [t0, t1] ⊆ [0, T], t1 > t0.
  virtual Wrench meanWrench(double t0, double t1) const = 0;
};

/// The flatness / inversion motion of TrajectoryGenerator (splines through waypoints):
/// keeps `generator` alive and a copy of `motion` (which must have been fitted by it).
std::shared_ptr<const PlannedMotion> makeSplineMotion(
    std::shared_ptr<const TrajectoryGenerator> generator, const Motion& motion);

/// The same without ownership, for callers that hold the generator themselves.
class SplineMotionView final : public PlannedMotion {
 public:
  SplineMotionView(const TrajectoryGenerator& generator, const Motion& motion)
      : generator_(generator), motion_(motion) {}
  double duration() const override { return generator_.options().horizon; }
  const ThrusterLayout& layout() const override { return generator_.layout(); }
  TrajectoryPoint at(double t) const override;
  /// 3-point Gauss–Legendre per polynomial piece (the interval is split at the knots),
  /// exact for the cubic/quartic parts of the control and accurate to rounding for the
  /// smooth attitude terms over 0.1 s intervals.
  Wrench meanWrench(double t0, double t1) const override;

 private:
  const TrajectoryGenerator& generator_;
  const Motion& motion_;
};

}  // namespace cubeplan::planner
