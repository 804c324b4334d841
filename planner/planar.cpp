#include "planner/planar.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "planner/allocation.hpp"
#include "planner/constraints.hpp"
#include "planner/errors.hpp"

namespace cubeplan::planner {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kPlanarTolerance = 1e-9;

double cross2(const Vector2d& a, const Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Signed distance from p to a convex counter-clockwise polygon (negative inside).
double polygonDistance(const std::vector<Vector2d>& v, const Vector2d& p) {
  const std::size_t n = v.size();
  double outside = -std::numeric_limits<double>::infinity();  // max signed edge distance
  double best = std::numeric_limits<double>::infinity();      // distance to the boundary
  for (std::size_t i = 0; i < n; ++i) {
    const Vector2d& a = v[i];
    const Vector2d& b = v[(i + 1) % n];
    const Vector2d e = b - a;
    const double len = e.norm();
    outside = std::max(outside, cross2(e, p - a) / -len);  // > 0: outside this edge
    const double s = std::clamp((p - a).dot(e) / (len * len), 0.0, 1.0);
    best = std::min(best, (a + s * e - p).norm());
  }
  return outside > 0.0 ? best : -best;
}

}  // namespace

double yawOf(const Matrix3d& R) {
  return std::atan2(R(1, 0), R(0, 0));
}

Matrix3d rotationZ(double theta) {
  const double c = std::cos(theta), s = std::sin(theta);
  Matrix3d R;
  R << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
  return R;
}

// ---------------------------------------------------------------------------------------
// PlanarWorld

PlanarWorld::PlanarWorld(Vector2d tableMin, Vector2d tableMax, double puckRadius,
                         std::vector<PlanarShape> shapes)
    : min_(tableMin), max_(tableMax), radius_(puckRadius), shapes_(std::move(shapes)) {
  if (!min_.allFinite() || !max_.allFinite() || !(max_.x() > min_.x() && max_.y() > min_.y())) {
    throw InvalidInput("air_table.size", "must be positive and finite");
  }
  requirePositive(radius_, "air_table.puck_radius");
  if (2.0 * radius_ >= std::min(max_.x() - min_.x(), max_.y() - min_.y())) {
    throw InvalidInput("air_table.puck_radius", "the puck does not fit on the table");
  }
  for (std::size_t i = 0; i < shapes_.size(); ++i) {
    PlanarShape& s = shapes_[i];
    const std::string field = "obstacles[" + std::to_string(i) + "]";
    double reach = 0.0;
    Vector2d c = s.center;
    if (s.kind == PlanarShape::Kind::Circle) {
      requirePositive(s.radius, field + ".radius");
      if (!s.center.allFinite()) {
        throw InvalidInput(field + ".position", "must be finite");
      }
      reach = s.radius;
    } else {
      const std::size_t n = s.vertices.size();
      if (n < 3) {
        throw InvalidInput(field, "a polygon needs at least 3 corners");
      }
      c = Vector2d::Zero();
      for (const Vector2d& v : s.vertices) {
        if (!v.allFinite()) {
          throw InvalidInput(field, "corners must be finite");
        }
        c += v / static_cast<double>(n);
      }
      for (std::size_t k = 0; k < n; ++k) {
        const Vector2d e1 = s.vertices[(k + 1) % n] - s.vertices[k];
        const Vector2d e2 = s.vertices[(k + 2) % n] - s.vertices[(k + 1) % n];
        if (cross2(e1, e2) <= 0.0) {
          throw InvalidInput(field, "the footprint must be convex, corners counter-clockwise");
        }
        reach = std::max(reach, (s.vertices[k] - c).norm());
      }
    }
    if (s.dock) {
      if (dock_ >= 0) {
        throw InvalidInput("air_table.dock_target", "only one obstacle can be the dock");
      }
      dock_ = static_cast<int>(i);
    }
    reach_.push_back(reach);
    centre_.push_back(c);
  }
}

double PlanarWorld::wallClearance(const Vector2d& p) const {
  const double d =
      std::min({p.x() - min_.x(), max_.x() - p.x(), p.y() - min_.y(), max_.y() - p.y()});
  return d - radius_;
}

double PlanarWorld::shapeClearance(std::size_t i, const Vector2d& p) const {
  const PlanarShape& s = shapes_[i];
  if (s.kind == PlanarShape::Kind::Circle) {
    return (p - s.center).norm() - s.radius - radius_;
  }
  return polygonDistance(s.vertices, p) - radius_;
}

double PlanarWorld::clearance(const Vector2d& p) const {
  double c = wallClearance(p);
  for (std::size_t i = 0; i < shapes_.size(); ++i) {
    c = std::min(c, shapeClearance(i, p) + (shapes_[i].dock ? kDockTolerance : 0.0));
  }
  return c;
}

bool PlanarWorld::intersects(const Vector2d& p, double margin) const {
  if (wallClearance(p) < margin) {
    return true;
  }
  for (std::size_t i = 0; i < shapes_.size(); ++i) {
    const double m = margin - (shapes_[i].dock ? kDockTolerance : 0.0);
    // Bounding circle first: far shapes cost one distance.
    if ((p - centre_[i]).norm() - reach_[i] - radius_ >= m) {
      continue;
    }
    if (shapeClearance(i, p) < m) {
      return true;
    }
  }
  return false;
}

double PlanarWorld::clearance(const Matrix3d&, const Vector3d& x) const {
  return clearance(Vector2d(x.head<2>()));
}

bool PlanarWorld::intersects(const Matrix3d&, const Vector3d& x, double margin) const {
  return intersects(Vector2d(x.head<2>()), margin);
}

// ---------------------------------------------------------------------------------------
// Checks

void requirePlanarControl(const ThrusterLayout& layout, const std::string& field) {
  const Eigen::MatrixXd B = layout.B();
  const Eigen::Index n = B.cols();
  const auto nT = static_cast<Eigen::Index>(layout.thrusters().size());
  Eigen::VectorXd lower = Eigen::VectorXd::Zero(n);
  lower.tail(n - nT).setConstant(-std::numeric_limits<double>::infinity());
  const Eigen::VectorXd upper =
      Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity());
  const int rows[3] = {2, 3, 4};
  const char* names[3] = {"torque about z", "force along body x", "force along body y"};
  std::string missing;
  for (int k = 0; k < 3; ++k) {
    for (const double sense : {1.0, -1.0}) {
      Eigen::VectorXd target = Eigen::VectorXd::Zero(6);
      target[rows[k]] = sense;
      const auto r = solveBoxLeastSquares(B, target, lower, upper);
      if (r.residual > 1e-6) {
        missing += std::string(missing.empty() ? "" : ", ") + (sense > 0 ? "+" : "−") + names[k];
      }
    }
  }
  if (!missing.empty()) {
    throw InvalidInput(field, "the layout \"" + layout.name() +
                                  "\" cannot control x, y and θ on the table (in-plane rank 3 "
                                  "in both senses needed); it cannot produce: " +
                                  missing);
  }
}

void validatePlanar(const PlanningProblem& p) {
  const BoundaryConditions& b = p.boundary;
  auto aboutZ = [](const Matrix3d& R) { return std::abs(R(2, 2) - 1.0) <= kPlanarTolerance; };
  if (p.environment.model != Environment::Model::None) {
    throw InvalidInput("environment.model",
                       "the air table needs the model \"none\" (no external force)");
  }
  if (std::abs(p.environment.tilt.z()) > 0.0) {
    throw InvalidInput("environment.tilt", "must lie in the table plane (z component 0)");
  }
  if (p.freeHorizon) {
    throw InvalidInput("horizon.free", "planar planning uses a fixed horizon");
  }
  if (!aboutZ(b.start.R)) {
    throw InvalidInput("start.orientation",
                       "not planar: on the air table only a rotation about z is possible "
                       "(roll and pitch must be 0)");
  }
  if (std::abs(b.start.v.z()) > kPlanarTolerance) {
    throw InvalidInput("start.velocity", "not planar: the z component must be 0");
  }
  if (b.start.w.head<2>().norm() > kPlanarTolerance) {
    throw InvalidInput("start.angular_velocity", "not planar: only a rate about z is possible");
  }
  if (std::abs(b.goalPosition.z() - b.start.x.z()) > kPlanarTolerance) {
    throw InvalidInput("goal.position",
                       "not planar: z must equal start.position's z (the table plane)");
  }
  if (std::abs(b.goalVelocity.z()) > kPlanarTolerance) {
    throw InvalidInput("goal.velocity", "not planar: the z component must be 0");
  }
  if (!p.goalAttitudeFree && !aboutZ(b.goalAttitude)) {
    throw InvalidInput("goal.orientation",
                       "not planar: on the air table only a rotation about z is possible "
                       "(roll and pitch must be 0)");
  }
  if (b.goalRate.head<2>().norm() > kPlanarTolerance) {
    throw InvalidInput("goal.angular_velocity", "not planar: only a rate about z is possible");
  }
  requirePlanarControl(p.layout, "vehicle.thrusters");
}

// ---------------------------------------------------------------------------------------
// The planar model: spline in (x, y, θ) and its exact inversion.

namespace {

class PlanarModel {
 public:
  PlanarModel(const PlanningProblem& p, double horizon)
      : vehicle_(p.vehicle),
        environment_(p.environment),
        layout_(p.layout),
        spline_(p.generator.waypoints, horizon, Continuity::C2),
        horizon_(horizon),
        step_(std::min(p.generator.controlStep, horizon)),
        z0_(p.boundary.start.x.z()) {
    const BoundaryConditions& b = p.boundary;
    const double th0 = yawOf(b.start.R);
    const Matrix3d Rg = p.goalAttitudeFree ? b.start.R : b.goalAttitude;
    const double thg = th0 + std::remainder(yawOf(Rg) - th0, 2.0 * std::numbers::pi);
    q0_ = Vector3d(b.start.x.x(), b.start.x.y(), th0);
    // ω in body axes: for a rotation about z its z component is θ̇.
    v0_ = Vector3d(b.start.v.x(), b.start.v.y(), b.start.w.z());
    qg_ = Vector3d(b.goalPosition.x(), b.goalPosition.y(), thg);
    vg_ = Vector3d(b.goalVelocity.x(), b.goalVelocity.y(), b.goalRate.z());
    sampleCount_ = static_cast<int>(std::ceil(horizon_ / step_ - 1e-9)) + 1;
  }

  double horizon() const { return horizon_; }
  int waypoints() const { return spline_.waypointCount(); }
  int sampleCount() const { return sampleCount_; }
  double sampleTime(int k) const { return std::min(k * step_, horizon_); }
  const Vector3d& start() const { return q0_; }
  const Vector3d& goal() const { return qg_; }
  const Vehicle& vehicle() const { return vehicle_; }
  const ThrusterLayout& layout() const { return layout_; }
  const Environment& environment() const { return environment_; }

  void fit(const Eigen::Ref<const Eigen::Matrix3Xd>& w, PositionCurve& curve) const {
    spline_.fit(q0_, v0_, w, qg_, vg_, curve);
  }

  // State and control from q, q̇, q̈.
  TrajectoryPoint invert(double t, const Vector3d* q) const {
    TrajectoryPoint p;
    p.t = t;
    p.state.R = rotationZ(q[0].z());
    p.state.x = Vector3d(q[0].x(), q[0].y(), z0_);
    p.state.v = Vector3d(q[1].x(), q[1].y(), 0.0);
    p.state.w = Vector3d(0.0, 0.0, q[1].z());
    p.acceleration = Vector3d(q[2].x(), q[2].y(), 0.0);
    p.omegaDot = Vector3d(0.0, 0.0, q[2].z());
    const Vector3d fext = environment_.force(p.state.x, p.state.v, vehicle_.mass);
    p.wrench.force = p.state.R.transpose() * (vehicle_.mass * p.acceleration - fext);
    p.wrench.force.z() = 0.0;  // rounding: the plane carries the rest
    p.wrench.torque = Vector3d(0.0, 0.0, vehicle_.inertia.z() * q[2].z());
    p.thrustAxis = p.state.R.col(0);
    return p;
  }

  TrajectoryPoint at(const PositionCurve& curve, double t) const {
    t = std::clamp(t, 0.0, horizon_);
    const int seg = curve.segmentAt(t);
    Vector3d q[3];
    curve.evalInSegment(seg, t - seg * curve.segmentDuration(), q, 2);
    return invert(t, q);
  }

  // Samples at the control step, with allocation; returns the summed relative residual of
  // the failed allocations.
  double sample(const PositionCurve& curve, SampledTrajectory& out) const {
    const int n = sampleCount_;
    out.points.resize(static_cast<std::size_t>(n));
    out.commands.resize(layout_.actuatorCount(), n);
    out.allocationOk.resize(static_cast<std::size_t>(n));
    out.branch = 1;
    out.singular = false;
    double failure = 0.0;
    ThrusterLayout::WrenchVector w;
    const double scale = layout_.thrusters().empty() ? 1.0 : layout_.thrusters().front().maxThrust;
    for (int k = 0; k < n; ++k) {
      TrajectoryPoint& p = out.points[static_cast<std::size_t>(k)];
      p = at(curve, sampleTime(k));
      w << p.wrench.torque, p.wrench.force;
      double residual = 0.0;
      const bool ok = layout_.allocateInto(w, out.commands.col(k), &residual);
      out.allocationOk[static_cast<std::size_t>(k)] = ok ? 1 : 0;
      if (!ok) {
        failure += residual / scale;
      }
    }
    return failure;
  }

 private:
  Vehicle vehicle_;
  Environment environment_;
  ThrusterLayout layout_;
  PositionSplineModel spline_;
  double horizon_;
  double step_;
  double z0_;
  Vector3d q0_, v0_, qg_, vg_;
  int sampleCount_ = 0;
};

Metrics planarMetrics(const PlanarModel& model, const SampledTrajectory& traj, double maxRate) {
  Metrics out;
  const auto& thrusters = model.layout().thrusters();
  const int nThr = static_cast<int>(thrusters.size());
  const double mass = model.vehicle().mass;
  const auto n = static_cast<int>(traj.points.size());
  if (n == 0) {
    return out;
  }
  out.duration = traj.points.back().t - traj.points.front().t;
  for (int k = 0; k < n; ++k) {
    const TrajectoryPoint& p = traj.points[static_cast<std::size_t>(k)];
    if (k > 0) {
      const TrajectoryPoint& q = traj.points[static_cast<std::size_t>(k - 1)];
      const double dt = p.t - q.t;
      out.deltaV += 0.5 * dt * (p.wrench.force.norm() + q.wrench.force.norm()) / mass;
      out.angularMomentumChange += 0.5 * dt * (p.wrench.torque.norm() + q.wrench.torque.norm());
      out.fuel +=
          0.5 * dt *
          (traj.commands.col(k).head(nThr).sum() + traj.commands.col(k - 1).head(nThr).sum());
    }
    out.peakTorque = std::max(out.peakTorque, p.wrench.torque.cwiseAbs().maxCoeff());
    out.peakRate = std::max(out.peakRate, p.state.w.norm());
    out.peakSpeed = std::max(out.peakSpeed, p.state.v.norm());
    bool bad = false;
    for (int i = 0; i < nThr; ++i) {
      const double u = traj.commands(i, k);
      out.peakThrust = std::max(out.peakThrust, u);
      bad = bad || u > thrusters[static_cast<std::size_t>(i)].maxThrust * (1.0 + 1e-9);
    }
    out.thrustViolations += bad ? 1 : 0;
    if (p.state.w.norm() > maxRate * (1.0 + 1e-9)) {
      ++out.rateViolations;
    }
    out.allocationFailures += traj.allocationOk[static_cast<std::size_t>(k)] ? 0 : 1;
  }
  return out;
}

class PlanarEvaluator final : public SampleEvaluator {
 public:
  PlanarEvaluator(const PlanningProblem& p, const PlanarModel& model)
      : problem_(p), model_(model), scorer_(p) {}

  Evaluation evaluate(const Eigen::VectorXd& z) override {
    const int m = model_.waypoints();
    waypoints_ = Eigen::Map<const Eigen::Matrix3Xd>(z.data(), 3, m);
    model_.fit(waypoints_, curve_);
    return score();
  }

  Evaluation score() {
    const double failure = model_.sample(curve_, traj_);
    metrics_ = planarMetrics(model_, traj_, scorer_.maxRate());
    const auto n = static_cast<double>(traj_.points.size());
    // The one scorer (constraints.hpp), plus the relative residual of the failed
    // allocations so that the fallback ranks by how far outside the fans' bounds they are.
    double violation = ConstraintScorer::violation(metrics_, n) + failure / n;
    ConstraintTally tally;
    scorer_.addAll(traj_.points, tally);
    violation += ConstraintScorer::violation(tally, n);
    if (violation <= 0.0 && problem_.collision) {
      const int hits = scorer_.collisions(
          traj_, scorer_.sweepAcceleration(traj_.points.front().state, metrics_.peakSpeed));
      violation += ConstraintScorer::collisionViolation(hits, n);
    }
    Evaluation e;
    e.violation = violation;
    e.cost = problem_.cost == CostModel::TimeFuel
                 ? metrics_.duration + problem_.lambda * metrics_.fuel
                 : metrics_.fuel;
    return e;
  }

  const PositionCurve& curve() const { return curve_; }
  const SampledTrajectory& trajectory() const { return traj_; }
  const Metrics& metrics() const { return metrics_; }

 private:
  const PlanningProblem& problem_;
  const PlanarModel& model_;
  ConstraintScorer scorer_;
  Eigen::Matrix3Xd waypoints_;
  PositionCurve curve_;
  SampledTrajectory traj_;
  Metrics metrics_;
};

// The planned motion: the fitted curve and the model (owned).
class PlanarMotion final : public PlannedMotion {
 public:
  PlanarMotion(std::shared_ptr<const PlanarModel> model, PositionCurve curve)
      : model_(std::move(model)), curve_(std::move(curve)) {}
  double duration() const override { return model_->horizon(); }
  const ThrusterLayout& layout() const override { return model_->layout(); }
  TrajectoryPoint at(double t) const override { return model_->at(curve_, t); }
  Wrench meanWrench(double t0, double t1) const override {
    // 3-point Gauss–Legendre on pieces split at the knots and no longer than 0.05 s: the
    // force turns with θ, which is smooth, so this is exact to rounding for commands.
    t0 = std::clamp(t0, 0.0, duration());
    t1 = std::clamp(t1, t0, duration());
    Wrench sum;
    if (t1 <= t0) {
      return at(t0).wrench;
    }
    const double knot = curve_.segmentDuration();
    const double nodes[3] = {-std::sqrt(0.6), 0.0, std::sqrt(0.6)};
    const double weights[3] = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};
    double a = t0;
    while (a < t1) {
      const double nextKnot = (std::floor(a / knot + 1e-12) + 1.0) * knot;
      const double b = std::min({t1, nextKnot, a + 0.05});
      const double mid = 0.5 * (a + b), half = 0.5 * (b - a);
      for (int i = 0; i < 3; ++i) {
        // Inside the piece: evaluate on its own segment (never the neighbour's polynomial).
        const double t = mid + half * nodes[i];
        const TrajectoryPoint p = model_->at(curve_, t);
        sum.force += weights[i] * half * p.wrench.force;
        sum.torque += weights[i] * half * p.wrench.torque;
      }
      a = b;
    }
    sum.force /= (t1 - t0);
    sum.torque /= (t1 - t0);
    return sum;
  }

 private:
  std::shared_ptr<const PlanarModel> model_;
  PositionCurve curve_;
};

}  // namespace

Eigen::VectorXd shiftedWaypoints(const PlannedMotion& motion, double t0, double T, int m,
                                 double theta0) {
  Eigen::VectorXd z(3 * m);
  double previous = theta0;
  for (int i = 0; i < m; ++i) {
    const TrajectoryPoint p = motion.at(t0 + (i + 1) * T / (m + 1));
    const double th =
        previous + std::remainder(yawOf(p.state.R) - previous, 2.0 * std::numbers::pi);
    z.segment<3>(3 * i) << p.state.x.x(), p.state.x.y(), th;
    previous = th;
  }
  return z;
}

Plan planPlanar(const PlanningProblem& problem, const CrossEntropyOptimizer::Observer& observer,
                std::stop_token stop, const PlanarWarmStart* warm) {
  problem.validate();
  validatePlanar(problem);
  const int m = problem.generator.waypoints;
  auto model = std::make_shared<const PlanarModel>(problem, problem.generator.horizon);
  if (problem.collision) {
    const Matrix3d Rg =
        problem.goalAttitudeFree ? problem.boundary.start.R : problem.boundary.goalAttitude;
    checkStartAndGoal(problem, Rg);
  }

  CrossEntropyProblem ce;
  Eigen::VectorXd diag(3 * m);
  if (warm != nullptr) {
    if (warm->mean.size() != 3 * m) {
      throw InvalidInput("warm_start.mean", "must hold 3 numbers per waypoint");
    }
    ce.initialMean = warm->mean;
    for (int i = 0; i < m; ++i) {
      diag.segment<3>(3 * i) << warm->positionSigma * warm->positionSigma,
          warm->positionSigma * warm->positionSigma, warm->angleSigma * warm->angleSigma;
    }
  } else {
    ce.initialMean.resize(3 * m);
    for (int i = 0; i < m; ++i) {
      const double s = (i + 1.0) / (m + 1.0);
      ce.initialMean.segment<3>(3 * i) = (1.0 - s) * model->start() + s * model->goal();
    }
    const double span = (model->goal() - model->start()).head<2>().norm();
    const double sigma =
        problem.positionSpread > 0.0 ? problem.positionSpread : 0.5 * std::max(0.5, span);
    const double sigmaTheta = problem.attitudeSpread;  // rad
    for (int i = 0; i < m; ++i) {
      diag.segment<3>(3 * i) << sigma * sigma, sigma * sigma, sigmaTheta * sigmaTheta;
    }
  }
  ce.initialCovariance = diag.asDiagonal();
  const PlanningProblem* pp = &problem;
  const PlanarModel* mp = model.get();
  ce.makeEvaluator = [pp, mp]() -> std::unique_ptr<SampleEvaluator> {
    return std::make_unique<PlanarEvaluator>(*pp, *mp);
  };

  Plan out;
  out.method = PlanMethod::Planar;
  PlanarEvaluator realise(problem, *model);
  Eigen::VectorXd bestZ;
  Evaluation best;
  if (warm != nullptr) {
    bestZ = warm->mean;  // anytime: the warm start itself competes
    best = realise.evaluate(bestZ);
  }
  CrossEntropyOptimizer optimizer(problem.optimizer);
  optimizer.setObserver(observer);
  CrossEntropyResult result = optimizer.run(ce, stop);
  out.optimizerStatus = result.status;
  out.iterations = std::move(result.statistics);
  if (result.bestZ.size() > 0) {
    const bool ceBetter = bestZ.size() == 0 || ranksBefore(result.best, best);
    if (ceBetter) {
      bestZ = result.bestZ;
    }
  }
  if (bestZ.size() == 0) {
    out.status = stop.stop_requested() ? PlanStatus::Cancelled : PlanStatus::NoFeasiblePlan;
    return out;
  }
  const Evaluation e = realise.evaluate(bestZ);
  out.waypoints.resize(3, m);
  out.waypointAttitudes.resize(static_cast<std::size_t>(m));
  for (int i = 0; i < m; ++i) {
    out.waypoints.col(i) = Vector3d(bestZ[3 * i], bestZ[3 * i + 1], problem.boundary.start.x.z());
    out.waypointAttitudes[static_cast<std::size_t>(i)] = rotationZ(bestZ[3 * i + 2]);
  }
  out.trajectory = realise.trajectory();
  out.metrics = realise.metrics();
  out.timeline = std::make_shared<PlanarMotion>(model, realise.curve());
  out.cost = e.cost;
  out.violation = e.violation;
  if (problem.collision) {
    for (const TrajectoryPoint& p : out.trajectory.points) {
      out.minClearance =
          std::min(out.minClearance, problem.collision->clearance(p.state.R, p.state.x));
    }
  }
  if (result.status == CrossEntropyStatus::Cancelled) {
    out.status = PlanStatus::Cancelled;
  } else {
    out.status = e.feasible() ? PlanStatus::Planned : PlanStatus::NoFeasiblePlan;
  }
  if (e.feasible() && out.optimizerStatus == CrossEntropyStatus::NoFeasible) {
    out.optimizerStatus = CrossEntropyStatus::MaxIterations;  // the warm start was feasible
  }
  return out;
}

}  // namespace cubeplan::planner
