#include "testbed/minimum_thrust_modulator.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "planner/errors.hpp"

namespace cubeplan::testbed {

MinimumThrustModulator::MinimumThrustModulator(std::vector<double> minimum,
                                               std::vector<double> maximum, double period)
    : minimum_(std::move(minimum)), maximum_(std::move(maximum)), period_(period) {
  if (!(period_ > 0.0) || !std::isfinite(period_)) {
    throw planner::InvalidInput("period", "must be a positive number of seconds");
  }
  if (maximum_.size() != minimum_.size()) {
    throw planner::InvalidInput(
        "maximum_thrust", "needs one value per fan (" + std::to_string(minimum_.size()) + ")");
  }
  for (std::size_t i = 0; i < minimum_.size(); ++i) {
    if (!(minimum_[i] >= 0.0) || !std::isfinite(minimum_[i])) {
      throw planner::InvalidInput("minimum_thrust", "fan " + std::to_string(i + 1) +
                                                        ": must be a non-negative number of N");
    }
    if (!(maximum_[i] >= minimum_[i]) || !std::isfinite(maximum_[i])) {
      throw planner::InvalidInput(
          "maximum_thrust", "fan " + std::to_string(i + 1) + ": must be at least the minimum");
    }
  }
  balance_.assign(minimum_.size(), 0.0);
}

MinimumThrustModulator MinimumThrustModulator::forLayout(const planner::ThrusterLayout& layout,
                                                         double period) {
  std::vector<double> minimum, maximum;
  for (const planner::Thruster& t : layout.thrusters()) {
    minimum.push_back(t.minThrust);
    maximum.push_back(t.maxThrust);
  }
  return MinimumThrustModulator(std::move(minimum), std::move(maximum), period);
}

std::vector<double> MinimumThrustModulator::next(std::span<const double> commanded,
                                                 double duration) {
  std::vector<double> u(commanded.begin(), commanded.end());
  const double dt = duration;
  for (std::size_t i = 0; i < minimum_.size() && i < u.size(); ++i) {
    const double min = minimum_[i];
    // The balance is updated with the command as given (add, then take off what is
    // delivered), so the closed loop's results do not depend on the clamp below.
    balance_[i] += u[i] * dt;
    if (u[i] >= min) {
      balance_[i] -= u[i] * dt;
      u[i] = std::min(u[i], maximum_[i]);
    } else if (balance_[i] >= 0.5 * min * dt) {
      u[i] = min;  // one minimum-thrust period once half of it has built up
      balance_[i] -= min * dt;
    } else {
      u[i] = 0.0;
    }
  }
  return u;
}

void MinimumThrustModulator::reset() {
  std::fill(balance_.begin(), balance_.end(), 0.0);
}

std::vector<double> minimumThrusts(const planner::ThrusterLayout& layout) {
  std::vector<double> out;
  for (const planner::Thruster& t : layout.thrusters()) {
    out.push_back(t.minThrust);
  }
  return out;
}

}  // namespace cubeplan::testbed
