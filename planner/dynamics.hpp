#pragma once

#include <Eigen/Core>
#include <functional>
#include <vector>

#include "planner/environment.hpp"
#include "planner/vehicle.hpp"

namespace cubeplan::planner {

/// Full rigid-body state s = (R, x, ω, ẋ): R maps body to frame axes, ω is in body axes.
struct State {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Vector3d w = Eigen::Vector3d::Zero();

  bool operator==(const State&) const = default;  ///< exact, member by member
};

/// Control torque and force, both in body axes.
struct Wrench {
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
};

/// Control law: the body wrench applied at time t in state s.
using ControlFunction = std::function<Wrench(double t, const State& s)>;

/// Forward integrator of the equations of motion (1)–(3):
///   Ṙ = R ω̂,  J ω̇ = Jω × ω + τ_ext + τ,  m ẍ = f_ext + R f.
/// Classical RK4 on (q, x, ẋ, ω) with the attitude as a unit quaternion, renormalised
/// after every step, so R stays on SO(3) to rounding error.
class Integrator {
 public:
  Integrator(const Vehicle& vehicle, const Environment& environment);

  /// One RK4 step of length dt from (t, s) under `control`.
  State step(const State& s, double t, double dt, const ControlFunction& control) const;

  /// Integrates from t0 to t1 with steps no longer than maxStep (the last step is
  /// shortened so that t1 is hit exactly). Calls `observer(t, s)` after every step
  /// when given.
  State integrate(State s, double t0, double t1, double maxStep, const ControlFunction& control,
                  const std::function<void(double, const State&)>& observer = {}) const;

 private:
  Vehicle vehicle_;
  Environment environment_;
};

}  // namespace cubeplan::planner
