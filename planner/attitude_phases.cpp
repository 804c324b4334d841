#include "planner/attitude_phases.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

#include "planner/so3.hpp"

namespace cubeplan::planner {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Vec7 = Eigen::Matrix<double, 7, 1>;
using Mat7 = Eigen::Matrix<double, 7, 7>;

Vec7 stateVector(const Vector3d& x, const Vector3d& v) {
  Vec7 s;
  s << x, v, 1.0;
  return s;
}

const std::vector<Matrix3d> kNoWaypoints;

// RK4 steps per control step of a coast in a position-dependent field (polyhedron): the
// field changes over metres, a coast lasts seconds, so the local error is far below 1e-12 m.
constexpr int kCoastSubsteps = 8;

// Largest distance from the goal of the end slew's coast, m (|a_ext| t_e² / 2 for a goal
// at rest): below the 1 cm goal tolerance of the built-in scenarios.
constexpr double kMaxEndDrift = 0.005;

}  // namespace

AttitudePhases::AttitudePhases(const Vehicle& vehicle, const Environment& environment,
                               const ThrusterLayout& layout, const BoundaryConditions& boundary,
                               bool goalAttitudeFree, double controlStep)
    : vehicle_(vehicle),
      environment_(environment),
      layout_(layout),
      boundary_(boundary),
      thrust_(boundary),
      goalAttitudeFree_(goalAttitudeFree),
      step_(controlStep) {
  vehicle_.validate();
  environment_.validate();
  boundary_.validate();
  if (layout_.mode() != ActuationMode::SingleAxis || !layout_.acs() || !(controlStep > 0.0)) {
    return;  // no phases
  }
  axis_ = layout_.thrustAxis();
  const double jMax = vehicle_.inertia.maxCoeff();
  const double slew = std::sqrt(6.0 * std::numbers::pi * jMax / (0.5 * layout_.acs()->maxTorque));
  const double steps = std::ceil(slew / controlStep - 1e-9);
  startDuration_ = endDuration_ = steps * controlStep;
  // The end coast ends at rest at the goal, so it comes from where the external force
  // pushes the vehicle away from the goal: keep it within kMaxEndDrift of the goal.
  const double aGoal =
      environment_.force(boundary_.goalPosition, boundary_.goalVelocity, vehicle_.mass).norm() /
      vehicle_.mass;
  if (aGoal > 0.0) {
    const double drift = std::floor(std::sqrt(2.0 * kMaxEndDrift / aGoal) / controlStep + 1e-9);
    endDuration_ = std::min(endDuration_, std::max(1.0, drift) * controlStep);
  }
  const auto n = static_cast<std::size_t>(steps);
  // The end slew may be shorter than the start slew: its table ends at the goal.
  const auto nEnd = static_cast<std::size_t>(std::lround(endDuration_ / controlStep));
  startCoast_.resize(n + 1);
  endCoast_.resize(nEnd + 1);
  startCoast_[0] = stateVector(boundary_.start.x, boundary_.start.v);
  if (environment_.affine()) {
    generator_ = environment_.affineGenerator(vehicle_.mass);
    const Mat7 one = (generator_ * controlStep).exp();
    endCoast_[0] = (generator_ * -endDuration_).exp() *
                   stateVector(boundary_.goalPosition, boundary_.goalVelocity);
    for (std::size_t k = 1; k <= n; ++k) {
      startCoast_[k] = one * startCoast_[k - 1];
    }
    for (std::size_t k = 1; k <= nEnd; ++k) {
      endCoast_[k] = one * endCoast_[k - 1];
    }
  } else {
    // A position-dependent field: the coasts are integrated (RK4 at h/kCoastSubsteps),
    // the end coast backwards from the goal.
    for (std::size_t k = 1; k <= n; ++k) {
      startCoast_[k] = integrateCoast(startCoast_[k - 1], controlStep);
    }
    endCoast_[nEnd] = stateVector(boundary_.goalPosition, boundary_.goalVelocity);
    for (std::size_t k = nEnd; k > 0; --k) {
      endCoast_[k - 1] = integrateCoast(endCoast_[k], -controlStep);
    }
  }
  // The thrust phase runs from the coasted start to the state that coasts onto the goal.
  thrust_.start.x = startCoast_[n].head<3>();
  thrust_.start.v = startCoast_[n].segment<3>(3);
  thrust_.goalPosition = endCoast_[0].head<3>();
  thrust_.goalVelocity = endCoast_[0].segment<3>(3);
}

void AttitudePhases::coastAt(double t, bool end, Vector3d& x, Vector3d& v, Vector3d& a) const {
  const std::vector<Vec7>& table = end ? endCoast_ : startCoast_;
  const double k = t / step_;
  const double r = std::round(k);
  Vec7 s;
  if (std::abs(k - r) < 1e-9 && r >= 0.0 && r < static_cast<double>(table.size())) {
    s = table[static_cast<std::size_t>(r)];
  } else if (environment_.affine()) {
    s = (generator_ * t).exp() * table[0];
  } else {
    const double below = std::clamp(std::floor(k), 0.0, static_cast<double>(table.size() - 1));
    s = integrateCoast(table[static_cast<std::size_t>(below)], t - below * step_);
  }
  x = s.head<3>();
  v = s.segment<3>(3);
  a = coastAcceleration(s);
}

Vector3d AttitudePhases::coastAcceleration(const Vec7& s) const {
  if (environment_.affine()) {
    return (generator_ * s).segment<3>(3);
  }
  return environment_.force(s.head<3>(), s.segment<3>(3), vehicle_.mass) / vehicle_.mass;
}

Vec7 AttitudePhases::integrateCoast(const Vec7& s0, double dt) const {
  const int steps =
      std::max(1, static_cast<int>(std::ceil(std::abs(dt) / step_ * kCoastSubsteps - 1e-9)));
  const double h = dt / steps;
  auto rate = [this](const Vec7& s) {
    Vec7 d;
    d << s.segment<3>(3), coastAcceleration(s), 0.0;
    return d;
  };
  Vec7 s = s0;
  for (int i = 0; i < steps; ++i) {
    const Vec7 k1 = rate(s);
    const Vec7 k2 = rate(s + 0.5 * h * k1);
    const Vec7 k3 = rate(s + 0.5 * h * k2);
    const Vec7 k4 = rate(s + h * k3);
    s += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return s;
}

void AttitudePhases::fit(const TrajectoryPoint& first, const TrajectoryPoint& last,
                         PhaseCurves& out) const {
  if (!active()) {
    return;
  }
  // The thrust phase's attitudes are rotations, also at a singular end (the thrust axis
  // half a turn from the desired one: inversion.cpp's stand-in half turn; the sample is
  // infeasible, and the slews still meet it, so that it is scored by its violation).
  const Matrix3d& firstR = first.state.R;
  const Matrix3d& lastR = last.state.R;
  out.start.fit(boundary_.start.R, boundary_.start.w, kNoWaypoints, firstR, first.state.w,
                startDuration_);
  // A free goal attitude: where a uniform change of rate from the arrival rate to the goal
  // rate ends (for a rotation about a fixed axis the slew is then exactly that).
  const Matrix3d goal =
      goalAttitudeFree_
          ? Matrix3d(lastR * so3::exp(0.5 * endDuration_ * (last.state.w + boundary_.goalRate)))
          : boundary_.goalAttitude;
  out.end.fit(lastR, last.state.w, kNoWaypoints, goal, boundary_.goalRate, endDuration_);
}

TrajectoryPoint AttitudePhases::slewPoint(const RotationCurve& curve, double tau, const Vector3d& x,
                                          const Vector3d& v, const Vector3d& a) const {
  const RotationCurve::Sample s = curve.evalInSegment(0, std::clamp(tau, 0.0, curve.horizon()));
  TrajectoryPoint p;
  p.t = tau;
  p.state.R = s.R;
  p.state.x = x;
  p.state.v = v;
  p.state.w = s.omega;
  p.acceleration = a;
  p.omegaDot = s.omegaDot;
  const Vector3d& J = vehicle_.inertia;
  p.wrench.torque = J.cwiseProduct(s.omegaDot) + s.omega.cross(J.cwiseProduct(s.omega)) -
                    environment_.torque(s.R, J);
  p.wrench.force.setZero();
  p.thrustAxis = s.R * axis_;
  return p;
}

Vector3d AttitudePhases::slewTorque(const RotationCurve& curve, double tau) const {
  const RotationCurve::Sample s = curve.evalInSegment(0, std::clamp(tau, 0.0, curve.horizon()));
  const Vector3d& J = vehicle_.inertia;
  return J.cwiseProduct(s.omegaDot) + s.omega.cross(J.cwiseProduct(s.omega)) -
         environment_.torque(s.R, J);
}

TrajectoryPoint AttitudePhases::startAt(const PhaseCurves& curves, double t) const {
  Vector3d x, v, a;
  coastAt(std::clamp(t, 0.0, startDuration_), false, x, v, a);
  return slewPoint(curves.start, t, x, v, a);
}

TrajectoryPoint AttitudePhases::endAt(const PhaseCurves& curves, double tau) const {
  Vector3d x, v, a;
  coastAt(std::clamp(tau, 0.0, endDuration_), true, x, v, a);
  return slewPoint(curves.end, tau, x, v, a);
}

void AttitudePhases::sampleSlew(const RotationCurve& curve, bool end, SampledTrajectory& out,
                                int stride) const {
  const std::vector<Vec7>& table = end ? endCoast_ : startCoast_;
  const auto full = static_cast<int>(table.size());
  stride = std::max(1, stride);
  const int n = (full - 1 + stride - 1) / stride + 1;  // k = j·stride, and the last one
  out.points.resize(static_cast<std::size_t>(n));
  out.commands.resize(layout_.actuatorCount(), n);
  out.allocationOk.resize(static_cast<std::size_t>(n));
  out.branch = +1;
  out.singular = false;
  const double duration = end ? endDuration_ : startDuration_;
  Eigen::Matrix<double, 6, 1> w;
  for (int j = 0; j < n; ++j) {
    const int k = std::min(j * stride, full - 1);
    const Vec7& s = table[static_cast<std::size_t>(k)];
    const double tau = k == full - 1 ? duration : k * step_;
    TrajectoryPoint& p = out.points[static_cast<std::size_t>(j)];
    p = slewPoint(curve, tau, s.head<3>(), s.segment<3>(3), coastAcceleration(s));
    w << p.wrench.torque, p.wrench.force;
    out.allocationOk[static_cast<std::size_t>(j)] =
        layout_.allocateInto(w, out.commands.col(j)) ? 1 : 0;
  }
}

void AttitudePhases::sampleStart(const PhaseCurves& curves, SampledTrajectory& out,
                                 int stride) const {
  sampleSlew(curves.start, false, out, stride);
}

void AttitudePhases::sampleEnd(const PhaseCurves& curves, SampledTrajectory& out,
                               int stride) const {
  sampleSlew(curves.end, true, out, stride);
}

namespace {

class PhasedMotion final : public PlannedMotion {
 public:
  PhasedMotion(std::shared_ptr<const TrajectoryGenerator> generator, const Motion& motion,
               std::shared_ptr<const AttitudePhases> phases, const PhaseCurves& curves)
      : generator_(std::move(generator)),
        motion_(motion),
        phases_(std::move(phases)),
        curves_(curves),
        view_(*generator_, motion_),
        ts_(phases_->active() ? phases_->startDuration() : 0.0),
        T_(generator_->options().horizon),
        te_(phases_->active() ? phases_->endDuration() : 0.0) {}

  double duration() const override { return ts_ + T_ + te_; }
  const ThrusterLayout& layout() const override { return generator_->layout(); }

  TrajectoryPoint at(double t) const override {
    t = std::clamp(t, 0.0, duration());
    TrajectoryPoint p;
    if (t < ts_) {
      p = phases_->startAt(curves_, t);
    } else if (t < ts_ + T_ || te_ <= 0.0) {
      p = view_.at(t - ts_);
    } else {
      p = phases_->endAt(curves_, t - ts_ - T_);
    }
    p.t = t;
    return p;
  }

  Wrench meanWrench(double t0, double t1) const override {
    if (!(t1 > t0 + 1e-12)) {
      return at(t0).wrench;
    }
    // Pieces of [t0, t1] in each phase, each integrated on its own (the spline part by
    // the spline motion's exact rule, a slew by 3-point Gauss–Legendre: its torque is
    // smooth, the error is far below rounding over a command interval).
    const double cuts[4] = {0.0, ts_, ts_ + T_, duration()};
    Wrench mean;
    for (int phase = 0; phase < 3; ++phase) {
      const double a = std::max(t0, cuts[phase]), b = std::min(t1, cuts[phase + 1]);
      if (!(b > a + 1e-12)) {
        continue;
      }
      const double f = (b - a) / (t1 - t0);
      Wrench w;
      if (phase == 1) {
        w = view_.meanWrench(a - ts_, b - ts_);
      } else {
        const double g = std::sqrt(0.6);
        const double nodes[3] = {0.5 * (1.0 - g), 0.5, 0.5 * (1.0 + g)};
        const double weights[3] = {5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0};
        for (int j = 0; j < 3; ++j) {
          const double t = a + nodes[j] * (b - a);
          w.torque += weights[j] * (phase == 0 ? phases_->slewTorque(curves_.start, t)
                                               : phases_->slewTorque(curves_.end, t - ts_ - T_));
        }
      }
      mean.torque += f * w.torque;
      mean.force += f * w.force;
    }
    return mean;
  }

 private:
  std::shared_ptr<const TrajectoryGenerator> generator_;
  Motion motion_;
  std::shared_ptr<const AttitudePhases> phases_;
  PhaseCurves curves_;
  SplineMotionView view_;
  double ts_, T_, te_;
};

}  // namespace

std::shared_ptr<const PlannedMotion> makePhasedMotion(
    std::shared_ptr<const TrajectoryGenerator> generator, const Motion& motion,
    std::shared_ptr<const AttitudePhases> phases, const PhaseCurves& curves) {
  return std::make_shared<const PhasedMotion>(std::move(generator), motion, std::move(phases),
                                              curves);
}

}  // namespace cubeplan::planner
