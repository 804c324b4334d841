#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "planner/thrusters.hpp"
#include "planner/vehicle.hpp"

/// The simulated air-table puck: a planar rigid body driven by fans, on a lock-step clock.
///
/// Table frame ↔ engine frame (stated once, used by every testbed part): the table frame
/// IS the engine's frame, restricted to the plane z = const. Table x and y are the engine's
/// frame x and y (m); z points up, out of the table; θ is the rotation of the body about
/// z (rad, counter-clockwise seen from above, θ = 0 when body x is table x). An engine state
/// of a planar plan has R = R_z(θ), x = (x, y, z₀), v = (vx, vy, 0), ω = (0, 0, θ̇) (ω in
/// body axes, which for a rotation about z equals the frame rate). Body axes: x, y in the
/// plane, z up, origin at the centre of mass; fans are given in body axes.
namespace cubeplan::testbed {

/// Planar state in the table frame.
struct PuckState {
  double x = 0.0, y = 0.0, theta = 0.0;    ///< m, m, rad
  double vx = 0.0, vy = 0.0, omega = 0.0;  ///< m/s, m/s, rad/s
};

/// One fan in body axes (the in-plane part of a planner::Thruster).
struct Fan {
  std::string name;
  Eigen::Vector2d position = Eigen::Vector2d::Zero();    ///< m from the centre of mass
  Eigen::Vector2d direction = Eigen::Vector2d::UnitX();  ///< unit, the way it pushes the body
  double maxThrust = 0.01;                               ///< N
  double minThrust = 0.001;  ///< N: a setpoint below it gives no thrust at all
};

struct PuckConfig {
  double mass = 1.0;       ///< kg
  double inertia = 0.006;  ///< J_z, kg·m²
  std::vector<Fan> fans;
  double fanTimeConstant = 0.05;  ///< first-order lag of every fan, s (≥ 0; 0: none)
  double quantum = 1e-5;          ///< thrust resolution of a setpoint, N (0.01 mN; 0: none)
  /// Standard deviation of a running fan's thrust error, N, drawn once per command (the
  /// error is held with the command); 0: none.
  double thrustNoise = 0.0;
  double viscousFriction = 0.0;                    ///< c: friction force −m c v, 1/s
  double rotationalFriction = 0.0;                 ///< c_r: friction torque −J c_r ω, 1/s
  Eigen::Vector2d tilt = Eigen::Vector2d::Zero();  ///< in-plane gravity of a tilted table, m/s²
  double integrationStep = 1e-3;                   ///< RK4 step, s (0 < h ≤ 1 ms)
  double positionNoise = 0.0;                      ///< σ of a reported x and y, m
  double attitudeNoise = 0.0;                      ///< σ of a reported θ, rad
  std::uint64_t seed = 1;                          ///< thrust and pose noise

  /// InvalidInput naming "puck.mass", "puck.inertia", "puck.fans[i]…", "puck.fan_time_constant",
  /// "puck.quantum", "puck.thrust_noise", "puck.viscous_friction", "puck.rotational_friction",
  /// "puck.tilt", "puck.integration_step", "puck.position_noise", "puck.attitude_noise".
  void validate() const;
};

/// The simulator configuration of a planar vehicle: mass, J_z and the in-plane fans (every
/// thruster of `layout`, which must lie in the plane z = 0 and push in it: InvalidInput
/// "thrusters[i]" otherwise; ACS is not simulated: InvalidInput "acs"); friction, tilt,
/// lag, quantum and noise at their defaults.
PuckConfig puckConfigFor(const planner::Vehicle& vehicle, const planner::ThrusterLayout& layout);

/// A reported pose (time stamp, table frame).
struct PoseSample {
  double t = 0.0;
  double x = 0.0, y = 0.0, theta = 0.0;
};

/// The rigid puck of the air table (testbed.md §5, our own model): m ẍ = R(θ) Σ u_i d_i +
/// m (tilt − c ẋ), J θ̈ = Σ u_i (p_i × d_i)_z − J c_r θ̇, integrated with RK4 at
/// integrationStep together with the fan lags u̇_i = (s_i − u_i)/τ. The setpoint s_i of a
/// fan is its command clamped to [0, max], rounded to the quantum, set to 0 below the
/// minimum thrust, plus the held noise when running (then clamped to [0, max] again).
///
/// Lock-step clock: nothing happens between calls; step(dt) advances simulated time by
/// exactly dt (sub-stepped at integrationStep, the last sub-step shortened). Everything is a
/// function of the configuration, the initial state and the calls made: the same seed and
/// calls give bit-identical states (the noise comes from one std::mt19937_64 with our own
/// Box–Muller transform, so it does not depend on the standard library).
///
/// Not thread safe: one owner drives it.
class PuckSimulator {
 public:
  /// Throws InvalidInput (PuckConfig::validate).
  PuckSimulator(PuckConfig config, const PuckState& initial);

  const PuckConfig& config() const { return config_; }
  double time() const { return t_; }
  /// True state (what telemetry records).
  const PuckState& state() const { return state_; }

  /// Sets every fan's command, N (InvalidInput "command" for a wrong size or a non-finite
  /// value); it holds until the next call. Draws the thrust noise of the running fans.
  void setCommand(std::span<const double> thrusts);
  /// The setpoints the fans are running towards (after clamping, quantum, minimum, noise).
  std::span<const double> setpoints() const { return setpoint_; }
  /// The thrust each fan produces now, N (the lag's output).
  std::span<const double> appliedThrusts() const { return applied_; }

  /// Advances the clock by dt ≥ 0 s (InvalidInput "dt").
  void step(double dt);
  /// setCommand(thrusts), then step(dt).
  void step(double dt, std::span<const double> thrusts);

  /// The pose now with seeded Gaussian noise (positionNoise, attitudeNoise); θ wrapped to
  /// (−π, π].
  PoseSample measurePose();

 private:
  using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1>;
  Vec derivative(const Vec& s) const;
  double gaussian();

  PuckConfig config_;
  PuckState state_;
  double t_ = 0.0;
  std::vector<double> setpoint_;
  std::vector<double> applied_;
  std::vector<double> torqueArm_;  // (p_i × d_i)_z
  std::mt19937_64 rng_;
  double spareGaussian_ = 0.0;
  bool hasSpare_ = false;
};

}  // namespace cubeplan::testbed
