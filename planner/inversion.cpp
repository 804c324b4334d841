#include "planner/inversion.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "planner/errors.hpp"
#include "planner/so3.hpp"

namespace cubeplan::planner {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

void requireFiniteVector(const Vector3d& v, const std::string& field) {
  for (int i = 0; i < 3; ++i) {
    requireFinite(v[i], field + "[" + std::to_string(i) + "]");
  }
}

void requireRotation(const Matrix3d& R, const std::string& field) {
  if (!R.allFinite()) {
    throw InvalidInput(field, "must be finite");
  }
  if (!so3::isRotation(R)) {
    throw InvalidInput(field, "is not a rotation (orthonormal, determinant +1)");
  }
}

// Samples at t_k = k h up to T, the last one at T exactly.
int sampleCountOf(const GeneratorOptions& o) {
  return static_cast<int>(std::ceil(o.horizon / o.controlStep - 1e-9)) + 1;
}

}  // namespace

void BoundaryConditions::validate() const {
  requireRotation(start.R, "start.orientation");
  requireFiniteVector(start.x, "start.position");
  requireFiniteVector(start.v, "start.velocity");
  requireFiniteVector(start.w, "start.angular_velocity");
  requireFiniteVector(goalPosition, "goal.position");
  requireFiniteVector(goalVelocity, "goal.velocity");
  requireRotation(goalAttitude, "goal.orientation");
  requireFiniteVector(goalRate, "goal.angular_velocity");
  if ((goalPosition - start.x).norm() < 1e-9 &&
      (start.v.norm() > 0.0 || goalVelocity.norm() > 0.0)) {
    throw InvalidInput("goal.position",
                       "equals the start position while a non-zero start or goal velocity is "
                       "demanded; give a goal away from the start or zero velocities");
  }
}

void GeneratorOptions::validate() const {
  requirePositive(horizon, "horizon");
  if (waypoints < 0) {
    throw InvalidInput("waypoints", "must be 0 or more, got " + std::to_string(waypoints));
  }
  requirePositive(controlStep, "control_step");
  if (controlStep > horizon) {
    throw InvalidInput("control_step", "must not exceed the horizon");
  }
  requirePositive(coastThreshold, "coast_threshold");
}

bool SampledTrajectory::allOk() const {
  return !singular &&
         std::all_of(allocationOk.begin(), allocationOk.end(), [](char c) { return c != 0; });
}

Continuity positionContinuity(ActuationMode mode) {
  return mode == ActuationMode::SingleAxis ? Continuity::C3 : Continuity::C2;
}

TrajectoryGenerator::TrajectoryGenerator(Vehicle vehicle, Environment environment,
                                         ThrusterLayout layout, BoundaryConditions boundary,
                                         GeneratorOptions options)
    : vehicle_(std::move(vehicle)),
      environment_(std::move(environment)),
      layout_(std::move(layout)),
      boundary_(std::move(boundary)),
      options_((options.validate(), options)),
      spline_(options_.waypoints, options_.horizon, positionContinuity(layout_.mode())) {
  vehicle_.validate();
  environment_.validate();
  boundary_.validate();
  switch (layout_.mode()) {
    case ActuationMode::SingleAxis:
      flat_ = true;
      axis_ = layout_.thrustAxis();
      break;
    case ActuationMode::FullyActuated:
      flat_ = false;
      break;
    case ActuationMode::Underactuated:
      throw InvalidInput("vehicle.thrusters",
                         "layout '" + layout_.name() +
                             "' is neither fully actuated nor a single thrust axis with "
                             "attitude control; dynamics inversion cannot follow a trajectory");
  }
  sampleCount_ = sampleCountOf(options_);
}

void TrajectoryGenerator::setHorizon(double horizon) {
  GeneratorOptions o = options_;
  o.horizon = horizon;
  o.validate();
  spline_.setHorizon(horizon);
  options_ = o;
  sampleCount_ = sampleCountOf(options_);
}

double TrajectoryGenerator::sampleTime(int k) const {
  return k == sampleCount_ - 1 ? options_.horizon : k * options_.controlStep;
}

void TrajectoryGenerator::fit(const Eigen::Ref<const Eigen::Matrix3Xd>& positions,
                              const std::vector<Matrix3d>& attitudes, Motion& motion,
                              Branch branch) const {
  if (positions.cols() != options_.waypoints ||
      static_cast<int>(attitudes.size()) != options_.waypoints) {
    throw InvalidInput(
        "waypoints", "expected " + std::to_string(options_.waypoints) + " positions and attitudes");
  }
  motion.generator_ = this;
  spline_.fit(boundary_.start.x, boundary_.start.v, positions, boundary_.goalPosition,
              boundary_.goalVelocity, motion.position_);
  motion.rotation_.fit(boundary_.start.R, boundary_.start.w, attitudes, boundary_.goalAttitude,
                       boundary_.goalRate, options_.horizon);
  motion.branch_ = (branch == Branch::Negative && layout_.bidirectional()) ? -1 : +1;
  motion.switches_.clear();
}

int Motion::branchAt(double t) const {
  int s = branch_;
  for (double ts : switches_) {
    if (ts <= t) {
      s = -s;
    }
  }
  return s;
}

double TrajectoryGenerator::thrustDemand(const Motion& motion, double t) const {
  const double m = vehicle_.mass;
  const Vector3d x = motion.position_.eval(t, 0), v = motion.position_.eval(t, 1);
  return (m * motion.position_.eval(t, 2) - environment_.force(x, v, m)).norm();
}

TrajectoryPoint Motion::atSegment(int segment, double h, const Vector3d* heldAxis) const {
  const TrajectoryGenerator& g = *generator_;
  Vector3d x[5];
  position_.evalInSegment(segment, h, x, g.flat_ ? 4 : 2);
  const RotationCurve::Sample rd = rotation_.evalInSegment(segment, h);
  const double t = segment * position_.segmentDuration() + h;
  TrajectoryPoint p = g.flat_ ? g.invertFlat(x, rd, branchAt(t), heldAxis) : g.invertFull(x, rd);
  p.t = t;
  return p;
}

TrajectoryPoint Motion::at(double t, const Vector3d* heldAxis) const {
  const int s = position_.segmentAt(t);
  return atSegment(s, t - s * position_.segmentDuration(), heldAxis);
}

TrajectoryPoint TrajectoryGenerator::invertFull(const Vector3d* x,
                                                const RotationCurve::Sample& rd) const {
  TrajectoryPoint p;
  const double m = vehicle_.mass;
  const Vector3d& J = vehicle_.inertia;
  p.state.R = rd.R;
  p.state.x = x[0];
  p.state.v = x[1];
  p.state.w = rd.omega;
  p.acceleration = x[2];
  p.omegaDot = rd.omegaDot;
  const Vector3d Jw = J.cwiseProduct(rd.omega);
  p.wrench.torque = J.cwiseProduct(rd.omegaDot) + rd.omega.cross(Jw) - environment_.torque(rd.R, J);
  p.wrench.force = rd.R.transpose() * (m * x[2] - environment_.force(x[0], x[1], m));
  return p;
}

TrajectoryPoint TrajectoryGenerator::invertFlat(const Vector3d* x, const RotationCurve::Sample& rd,
                                                int branch, const Vector3d* heldAxis) const {
  TrajectoryPoint p;
  const double m = vehicle_.mass;
  const Vector3d& J = vehicle_.inertia;
  const double s = branch;

  // α = m ẍ − f_ext and its first two derivatives along the curve (exact for the affine
  // models and for the polyhedron's cached field, whose Jacobian and Hessians enter).
  Vector3d f[3];
  environment_.forceDerivatives(x, m, f);
  const Vector3d alpha = m * x[2] - f[0];
  const Vector3d alphaD = m * x[3] - f[1];
  const Vector3d alphaDD = m * x[4] - f[2];

  // Unit thrust direction n and derivatives.
  const Vector3d e = axis_;
  const Matrix3d& Rd = rd.R;
  const Vector3d d = Rd * e;
  Vector3d n, nD = Vector3d::Zero(), nDD = Vector3d::Zero();
  const double k = alpha.norm();
  if (k >= options_.coastThreshold) {
    n = alpha / k;
    const double kD = n.dot(alphaD);
    nD = alphaD / k - alpha * (kD / (k * k));
    const double kDD = nD.dot(alphaD) + n.dot(alphaDD);
    nDD = alphaDD / k - 2.0 * alphaD * (kD / (k * k)) - alpha * (kDD / (k * k)) +
          2.0 * alpha * (kD * kD / (k * k * k));
  } else {
    n = heldAxis != nullptr ? *heldAxis : s * d;
  }
  p.thrustAxis = n;
  const Vector3d a = s * n, aD = s * nD, aDD = s * nDD;

  // Desired attitude and its body axis e in the frame.
  const Vector3d Wd = Rd * rd.omega;      // world angular velocity of R_d
  const Vector3d WdD = Rd * rd.omegaDot;  // its derivative
  const Vector3d dD = Wd.cross(d);
  const Vector3d dDD = WdD.cross(d) + Wd.cross(dD);

  // Q: the smallest rotation taking d onto a, as the quaternion p/|p| with
  // p = (w, v) = (1 + c, d × a), |p|² = 2w. Its frame angular velocity is
  // Ω_Q = 2 vec(q̇ q*) = vec(ṗ p*)/w = v̇ − (ẇ/w) v + (v × v̇)/w, and Ω̇_Q follows by
  // differentiating once more. Q x = x + v × x + v × (v × x)/w.
  const Vector3d v = d.cross(a);
  const Vector3d vD = dD.cross(a) + d.cross(aD);
  const Vector3d vDD = dDD.cross(a) + 2.0 * dD.cross(aD) + d.cross(aDD);
  const double w = 1.0 + d.dot(a);
  const double wD = dD.dot(a) + d.dot(aD);
  const double wDD = dDD.dot(a) + 2.0 * dD.dot(aD) + d.dot(aDD);
  if (w < 1e-6) {
    p.singular = true;
  }
  const double iw = 1.0 / std::max(w, 1e-6);
  const Vector3d vxvD = v.cross(vD);
  const Vector3d WQ = vD - (wD * iw) * v + iw * vxvD;
  const Vector3d WQD = vDD - (wDD * iw - wD * wD * iw * iw) * v - (wD * iw) * vD +
                       iw * v.cross(vDD) - (wD * iw * iw) * vxvD;
  Matrix3d R;
  Vector3d QWd, QWdD;  // Q W_d and Q Ẇ_d
  if (!p.singular) {
    auto applyQ = [&](const Vector3d& x) -> Vector3d {
      const Vector3d vx = v.cross(x);
      return x + vx + iw * v.cross(vx);
    };
    for (int j = 0; j < 3; ++j) {
      R.col(j) = applyQ(Rd.col(j));
    }
    QWd = applyQ(Wd);
    QWdD = applyQ(WdD);
  } else {
    // Near w = 0 (a half a turn from d) the smallest rotation is undefined and the formula
    // above no longer gives a rotation; there Q is the half turn about the axis
    // perpendicular to d along v (any one when v vanishes), which takes d onto −d, within
    // 1.5 mrad of a. The sample is singular, so infeasible; this keeps its attitude a
    // rotation for every consumer.
    const Vector3d u = v.norm() > 1e-12 ? Vector3d(v.normalized()) : d.unitOrthogonal();
    const Matrix3d half = 2.0 * u * u.transpose() - Matrix3d::Identity();
    R = half * Rd;
    QWd = half * Wd;
    QWdD = half * WdD;
  }
  const Vector3d W = WQ + QWd;
  const Vector3d WD = WQD + WQ.cross(QWd) + QWdD;
  p.state.R = R;
  p.state.x = x[0];
  p.state.v = x[1];
  p.state.w = R.transpose() * W;
  p.acceleration = x[2];
  p.omegaDot = R.transpose() * WD;

  const double u4 = alpha.dot(R * e);
  const Vector3d Jw = J.cwiseProduct(p.state.w);
  p.wrench.torque = J.cwiseProduct(p.omegaDot) + p.state.w.cross(Jw) - environment_.torque(R, J);
  p.wrench.force = u4 * e;
  return p;
}

void TrajectoryGenerator::sample(Motion& motion, SampledTrajectory& out, int stride) const {
  const int full = sampleCount_;
  stride = std::max(1, stride);
  // Samples taken: k = j·stride for j = 0 … n − 2, and the last one, full − 1.
  const int n = (full - 1 + stride - 1) / stride + 1;
  out.points.resize(n);
  out.commands.resize(layout_.actuatorCount(), n);
  out.allocationOk.resize(n);
  out.branch = motion.initialBranch();
  out.singular = false;
  motion.switches_.clear();
  const bool canSwitch = flat_ && layout_.bidirectional();
  Vector3d previousTarget = Vector3d::Zero();  // s·n at the previous sample
  Vector3d held = Vector3d::Zero();
  const Vector3d* heldPtr = nullptr;
  Eigen::Matrix<double, 6, 1> w;
  for (int j = 0; j < n; ++j) {
    const int k = std::min(j * stride, full - 1);
    const double t = sampleTime(k);
    // A sample at a knot belongs to the segment it ends (the last one ends at T).
    int seg = motion.position().segmentAt(t);
    double h = t - seg * motion.segmentDuration();
    if (seg > 0 && h < 1e-12) {
      --seg;
      h = motion.segmentDuration();
    }
    TrajectoryPoint& p = out.points[j];
    p = motion.atSegment(seg, h, heldPtr);
    if (canSwitch && j > 0 && motion.branchAt(t) * p.thrustAxis.dot(previousTarget) < 0.0) {
      // The thrust direction reversed: switch branch where ‖α‖ is smallest in
      // (t_prev, t_k] (golden-section search), so the attitude stays continuous.
      const double tPrev = sampleTime(std::min((j - 1) * stride, full - 1));
      double lo = tPrev, hi = t;
      const double r = 0.5 * (std::sqrt(5.0) - 1.0);
      for (int it = 0; it < 60 && hi - lo > 1e-9 * options_.horizon; ++it) {
        const double a = hi - r * (hi - lo), b = lo + r * (hi - lo);
        if (thrustDemand(motion, a) < thrustDemand(motion, b)) {
          hi = b;
        } else {
          lo = a;
        }
      }
      motion.switches_.push_back(std::max(0.5 * (lo + hi), std::nextafter(tPrev, t)));
      p = motion.atSegment(seg, h, heldPtr);
    }
    previousTarget = motion.branchAt(t) * p.thrustAxis;
    p.t = t;
    held = p.thrustAxis;
    heldPtr = &held;
    out.singular = out.singular || p.singular;
    w << p.wrench.torque, p.wrench.force;
    out.allocationOk[j] = layout_.allocateInto(w, out.commands.col(j)) ? 1 : 0;
  }
}

void TrajectoryGenerator::generate(const Eigen::Ref<const Eigen::Matrix3Xd>& positions,
                                   const std::vector<Matrix3d>& attitudes, Motion& motion,
                                   SampledTrajectory& out, int stride) const {
  const bool both = flat_ && layout_.bidirectional() && options_.branch == Branch::Auto;
  fit(positions, attitudes, motion, options_.branch);
  sample(motion, out, stride);
  if (!both) {
    return;
  }
  auto torqueIntegral = [](const SampledTrajectory& s) {
    double sum = 0.0;
    for (std::size_t k = 1; k < s.points.size(); ++k) {
      sum += 0.5 * (s.points[k].wrench.torque.norm() + s.points[k - 1].wrench.torque.norm()) *
             (s.points[k].t - s.points[k - 1].t);
    }
    return s.singular ? sum + 1e300 : sum;
  };
  Motion flipped;
  SampledTrajectory other;
  fit(positions, attitudes, flipped, Branch::Negative);
  sample(flipped, other, stride);
  if (torqueIntegral(other) < torqueIntegral(out)) {
    motion = std::move(flipped);
    out = std::move(other);
  }
}

void TrajectoryGenerator::straightLineWaypoints(Eigen::Matrix3Xd& positions,
                                                std::vector<Matrix3d>& attitudes) const {
  const int m = options_.waypoints;
  positions.resize(3, m);
  attitudes.resize(m);
  const Vector3d L = so3::log(boundary_.start.R.transpose() * boundary_.goalAttitude);
  for (int i = 0; i < m; ++i) {
    const double f = static_cast<double>(i + 1) / static_cast<double>(m + 1);
    positions.col(i) = (1.0 - f) * boundary_.start.x + f * boundary_.goalPosition;
    attitudes[i] = boundary_.start.R * so3::exp(f * L);
  }
}

}  // namespace cubeplan::planner
