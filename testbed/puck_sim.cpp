#include "testbed/puck_sim.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "planner/errors.hpp"

namespace cubeplan::testbed {

using planner::InvalidInput;
using planner::requireFinite;
using planner::requireNonNegative;
using planner::requirePositive;

void PuckConfig::validate() const {
  requirePositive(mass, "puck.mass");
  requirePositive(inertia, "puck.inertia");
  for (std::size_t i = 0; i < fans.size(); ++i) {
    const Fan& f = fans[i];
    const std::string field = "puck.fans[" + std::to_string(i) + "]";
    if (!f.position.allFinite()) {
      throw InvalidInput(field + ".position", "must be finite");
    }
    if (!f.direction.allFinite() || std::abs(f.direction.norm() - 1.0) > 1e-9) {
      throw InvalidInput(field + ".direction", "must be a unit vector");
    }
    requirePositive(f.maxThrust, field + ".max_thrust");
    requireNonNegative(f.minThrust, field + ".min_thrust");
    if (f.minThrust > f.maxThrust) {
      throw InvalidInput(field + ".min_thrust", "must not exceed max_thrust");
    }
  }
  requireNonNegative(fanTimeConstant, "puck.fan_time_constant");
  requireNonNegative(quantum, "puck.quantum");
  requireNonNegative(thrustNoise, "puck.thrust_noise");
  requireNonNegative(viscousFriction, "puck.viscous_friction");
  requireNonNegative(rotationalFriction, "puck.rotational_friction");
  if (!tilt.allFinite()) {
    throw InvalidInput("puck.tilt", "must be finite");
  }
  requirePositive(integrationStep, "puck.integration_step");
  if (integrationStep > 1e-3) {
    throw InvalidInput("puck.integration_step", "must be at most 1 ms (≥ 1 kHz)");
  }
  requireNonNegative(positionNoise, "puck.position_noise");
  requireNonNegative(attitudeNoise, "puck.attitude_noise");
}

PuckConfig puckConfigFor(const planner::Vehicle& vehicle, const planner::ThrusterLayout& layout) {
  if (layout.acs()) {
    throw InvalidInput("acs", "the air-table puck has fans only");
  }
  PuckConfig c;
  c.mass = vehicle.mass;
  c.inertia = vehicle.inertia.z();
  const auto& thrusters = layout.thrusters();
  for (std::size_t i = 0; i < thrusters.size(); ++i) {
    const planner::Thruster& t = thrusters[i];
    if (std::abs(t.position.z()) > 1e-12 || std::abs(t.direction.z()) > 1e-12) {
      throw InvalidInput("thrusters[" + std::to_string(i) + "]",
                         "fan \"" + t.name + "\" is not in the table plane (z = 0, pushing in it)");
    }
    c.fans.push_back(Fan{t.name, t.position.head<2>(), t.direction.head<2>().normalized(),
                         t.maxThrust, t.minThrust});
  }
  return c;
}

PuckSimulator::PuckSimulator(PuckConfig config, const PuckState& initial)
    : config_(std::move(config)), state_(initial), rng_(config_.seed) {
  config_.validate();
  for (double v : {initial.x, initial.y, initial.theta, initial.vx, initial.vy, initial.omega}) {
    requireFinite(v, "puck.initial_state");
  }
  const std::size_t n = config_.fans.size();
  setpoint_.assign(n, 0.0);
  applied_.assign(n, 0.0);
  torqueArm_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Fan& f = config_.fans[i];
    torqueArm_[i] = f.position.x() * f.direction.y() - f.position.y() * f.direction.x();
  }
}

double PuckSimulator::gaussian() {
  // Box–Muller on 53-bit uniforms from the raw engine output: the same numbers on every
  // standard library (std::normal_distribution is implementation-defined).
  if (hasSpare_) {
    hasSpare_ = false;
    return spareGaussian_;
  }
  auto uniform = [this] { return (static_cast<double>(rng_() >> 11) + 0.5) * 0x1.0p-53; };
  const double u1 = uniform();
  const double u2 = uniform();
  const double r = std::sqrt(-2.0 * std::log(u1));
  spareGaussian_ = r * std::sin(2.0 * std::numbers::pi * u2);
  hasSpare_ = true;
  return r * std::cos(2.0 * std::numbers::pi * u2);
}

void PuckSimulator::setCommand(std::span<const double> thrusts) {
  if (thrusts.size() != setpoint_.size()) {
    throw InvalidInput("command", "has " + std::to_string(thrusts.size()) +
                                      " thrusts but the puck has " +
                                      std::to_string(setpoint_.size()) + " fans");
  }
  for (std::size_t i = 0; i < thrusts.size(); ++i) {
    requireFinite(thrusts[i], "command");
    const Fan& f = config_.fans[i];
    double s = std::clamp(thrusts[i], 0.0, f.maxThrust);
    if (config_.quantum > 0.0) {
      s = std::round(s / config_.quantum) * config_.quantum;
    }
    if (s < f.minThrust || s <= 0.0) {
      s = 0.0;
    } else if (config_.thrustNoise > 0.0) {
      s = std::clamp(s + config_.thrustNoise * gaussian(), 0.0, f.maxThrust);
    }
    setpoint_[i] = s;
  }
}

PuckSimulator::Vec PuckSimulator::derivative(const Vec& s) const {
  // s = (x, y, θ, vx, vy, ω, u_1 … u_n)
  const std::size_t n = setpoint_.size();
  Vec d(6 + static_cast<Eigen::Index>(n));
  Eigen::Vector2d fb = Eigen::Vector2d::Zero();
  double tau = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double u = s[6 + static_cast<Eigen::Index>(i)];
    fb += u * config_.fans[i].direction;
    tau += u * torqueArm_[i];
    d[6 + static_cast<Eigen::Index>(i)] =
        config_.fanTimeConstant > 0.0 ? (setpoint_[i] - u) / config_.fanTimeConstant : 0.0;
  }
  const double c = std::cos(s[2]), sn = std::sin(s[2]);
  const Eigen::Vector2d f(c * fb.x() - sn * fb.y(), sn * fb.x() + c * fb.y());
  const Eigen::Vector2d v(s[3], s[4]);
  const Eigen::Vector2d a = f / config_.mass + config_.tilt - config_.viscousFriction * v;
  d[0] = s[3];
  d[1] = s[4];
  d[2] = s[5];
  d[3] = a.x();
  d[4] = a.y();
  d[5] = tau / config_.inertia - config_.rotationalFriction * s[5];
  return d;
}

void PuckSimulator::step(double dt) {
  requireNonNegative(dt, "dt");
  const auto n = static_cast<Eigen::Index>(setpoint_.size());
  Vec s(6 + n);
  s << state_.x, state_.y, state_.theta, state_.vx, state_.vy, state_.omega,
      Eigen::Map<const Vec>(applied_.data(), n);
  if (config_.fanTimeConstant <= 0.0) {
    s.tail(n) = Eigen::Map<const Vec>(setpoint_.data(), n);  // no lag: the setpoint at once
  }
  const double h0 = config_.integrationStep;
  double left = dt;
  while (left > 0.0) {
    // The last sub-step is shortened; one within 1e-12 s of the end finishes it.
    const double h = left <= h0 * (1.0 + 1e-9) ? left : h0;
    const Vec k1 = derivative(s);
    const Vec k2 = derivative(s + 0.5 * h * k1);
    const Vec k3 = derivative(s + 0.5 * h * k2);
    const Vec k4 = derivative(s + h * k3);
    s += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    left -= h;
  }
  t_ += dt;
  state_ = PuckState{s[0], s[1], s[2], s[3], s[4], s[5]};
  for (Eigen::Index i = 0; i < n; ++i) {
    applied_[static_cast<std::size_t>(i)] = s[6 + i];
  }
}

void PuckSimulator::step(double dt, std::span<const double> thrusts) {
  setCommand(thrusts);
  step(dt);
}

PoseSample PuckSimulator::measurePose() {
  PoseSample p;
  p.t = t_;
  p.x = state_.x + (config_.positionNoise > 0.0 ? config_.positionNoise * gaussian() : 0.0);
  p.y = state_.y + (config_.positionNoise > 0.0 ? config_.positionNoise * gaussian() : 0.0);
  const double th =
      state_.theta + (config_.attitudeNoise > 0.0 ? config_.attitudeNoise * gaussian() : 0.0);
  p.theta = std::remainder(th, 2.0 * std::numbers::pi);
  if (p.theta <= -std::numbers::pi) {
    p.theta += 2.0 * std::numbers::pi;
  }
  return p;
}

}  // namespace cubeplan::testbed
