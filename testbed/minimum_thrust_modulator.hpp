#pragma once

#include <span>
#include <vector>

#include "planner/thrusters.hpp"

namespace cubeplan::testbed {

/// Delivers fan set-points below a fan's minimum thrust as impulse (first-order sigma–delta).
/// The fans (the simulator, like the hardware) give no thrust for a set-point in (0, min),
/// so a plan whose set-points are mostly below the minimum would lose most of its impulse.
/// Instead, each period a fan's commanded impulse (command × period) is added to its
/// balance; a command at or above the minimum is delivered as it is (and taken off the
/// balance), a command below it is held back until half a minimum impulse bit
/// (min × period) has built up, and then one period at the minimum is fired. Over any
/// sequence, each fan's delivered impulse equals the commanded to within one minimum impulse
/// bit, and no delivered set-point lies in (0, min). A command above the maximum is
/// delivered at the maximum (a saturated fan cannot make the excess up later).
///
/// Not thread safe: one owner calls next() once per period.
class MinimumThrustModulator {
 public:
  /// One minimum and maximum per fan (N, 0 ≤ min ≤ max), the command period (s, > 0).
  /// Throws planner::InvalidInput naming "minimum_thrust", "maximum_thrust" or "period".
  MinimumThrustModulator(std::vector<double> minimum, std::vector<double> maximum, double period);
  /// The thrusters of a layout (minThrust, maxThrust), in order.
  static MinimumThrustModulator forLayout(const planner::ThrusterLayout& layout, double period);

  /// The set-points to deliver for the next period, given the commanded ones (N, one per
  /// fan; entries beyond the fan count are passed through unchanged).
  std::vector<double> next(std::span<const double> commanded) { return next(commanded, period_); }
  /// The same for a step of `duration` s instead of the period.
  std::vector<double> next(std::span<const double> commanded, double duration);

  /// Per fan: commanded impulse not yet delivered, N·s (in [−min·period/2, min·period/2)
  /// for non-negative commands).
  const std::vector<double>& balance() const { return balance_; }
  void reset();
  std::size_t fanCount() const { return minimum_.size(); }
  double period() const { return period_; }

 private:
  std::vector<double> minimum_;
  std::vector<double> maximum_;
  double period_;
  std::vector<double> balance_;
};

/// The minimum thrust of each thruster of a layout, in order (N).
std::vector<double> minimumThrusts(const planner::ThrusterLayout& layout);

}  // namespace cubeplan::testbed
