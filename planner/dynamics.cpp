#include "planner/dynamics.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "planner/errors.hpp"

namespace cubeplan::planner {

namespace {

struct Deriv {
  Eigen::Vector4d q;  // (w, x, y, z)
  Eigen::Vector3d x, v, w;
};

struct Flat {
  Eigen::Vector4d q;  // (w, x, y, z)
  Eigen::Vector3d x, v, w;
};

Eigen::Matrix3d rotation(const Eigen::Vector4d& q) {
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
}

State toState(const Flat& f) {
  State s;
  s.R = rotation(f.q);
  s.x = f.x;
  s.v = f.v;
  s.w = f.w;
  return s;
}

Flat add(const Flat& f, const Deriv& d, double h) {
  return {f.q + h * d.q, f.x + h * d.x, f.v + h * d.v, f.w + h * d.w};
}

}  // namespace

Integrator::Integrator(const Vehicle& vehicle, const Environment& environment)
    : vehicle_(vehicle), environment_(environment) {
  vehicle_.validate();
  environment_.validate();
}

State Integrator::step(const State& s0, double t, double dt, const ControlFunction& control) const {
  const Eigen::Vector3d J = vehicle_.inertia;
  const double m = vehicle_.mass;
  auto f = [&](double tt, const Flat& y) {
    const State s = toState(y);
    const Wrench u = control(tt, s);
    const Eigen::Vector3d tauExt = environment_.torque(s.R, J);
    const Eigen::Vector3d Jw = J.cwiseProduct(y.w);
    Deriv d;
    // q̇ = ½ q ⊗ (0, ω)
    const double qw = y.q[0], qx = y.q[1], qy = y.q[2], qz = y.q[3];
    const Eigen::Vector3d& w = y.w;
    d.q << -0.5 * (qx * w.x() + qy * w.y() + qz * w.z()),
        0.5 * (qw * w.x() + qy * w.z() - qz * w.y()), 0.5 * (qw * w.y() + qz * w.x() - qx * w.z()),
        0.5 * (qw * w.z() + qx * w.y() - qy * w.x());
    d.x = y.v;
    d.v = (environment_.force(y.x, y.v, m) + s.R * u.force) / m;
    d.w = (Jw.cross(y.w) + tauExt + u.torque).cwiseQuotient(J);
    return d;
  };
  const Eigen::Quaterniond q0(s0.R);
  Flat y{Eigen::Vector4d(q0.w(), q0.x(), q0.y(), q0.z()), s0.x, s0.v, s0.w};
  const Deriv k1 = f(t, y);
  const Deriv k2 = f(t + 0.5 * dt, add(y, k1, 0.5 * dt));
  const Deriv k3 = f(t + 0.5 * dt, add(y, k2, 0.5 * dt));
  const Deriv k4 = f(t + dt, add(y, k3, dt));
  Flat out;
  out.q = y.q + dt / 6.0 * (k1.q + 2.0 * k2.q + 2.0 * k3.q + k4.q);
  out.q.normalize();
  out.x = y.x + dt / 6.0 * (k1.x + 2.0 * k2.x + 2.0 * k3.x + k4.x);
  out.v = y.v + dt / 6.0 * (k1.v + 2.0 * k2.v + 2.0 * k3.v + k4.v);
  out.w = y.w + dt / 6.0 * (k1.w + 2.0 * k2.w + 2.0 * k3.w + k4.w);
  return toState(out);
}

State Integrator::integrate(State s, double t0, double t1, double maxStep,
                            const ControlFunction& control,
                            const std::function<void(double, const State&)>& observer) const {
  requirePositive(maxStep, "integrator.step");
  requireFinite(t0, "integrator.t0");
  requireFinite(t1, "integrator.t1");
  if (t1 < t0) {
    throw InvalidInput("integrator.t1", "must not be before t0");
  }
  const double span = t1 - t0;
  const auto n = static_cast<long>(std::ceil(span / maxStep - 1e-9));
  for (long k = 0; k < n; ++k) {
    const double ta = t0 + span * static_cast<double>(k) / static_cast<double>(n);
    const double tb = t0 + span * static_cast<double>(k + 1) / static_cast<double>(n);
    s = step(s, ta, tb - ta, control);
    if (observer) {
      observer(tb, s);
    }
  }
  return s;
}

}  // namespace cubeplan::planner
