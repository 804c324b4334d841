#include "planner/planning.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>

#include "planner/burn_plan.hpp"
#include "planner/errors.hpp"
#include "planner/so3.hpp"

namespace cubeplan::planner {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

void requireUnit(const Vector3d& v, const std::string& field) {
  if (!v.allFinite() || v.norm() < 1e-9) {
    throw InvalidInput(field, "must be a finite non-zero direction");
  }
}

void validateCone(const ConeConstraint& c, const std::string& field) {
  requireUnit(c.axis, field + ".axis");
  requireUnit(c.sensor, field + ".sensor");
  requireFinite(c.halfAngle, field + ".half_angle");
  if (c.halfAngle <= 0.0 || c.halfAngle >= std::acos(-1.0)) {
    throw InvalidInput(field + ".half_angle", "must lie strictly between 0 and 180 degrees");
  }
}

// Bounds on the linear and angular acceleration any admissible control can produce
// (used by the collision sweep). External forces are added by the caller per sample.
struct AccelerationBounds {
  double linear = 0.0;   // m/s² from the thrusters
  double angular = 0.0;  // rad/s² from thrusters and ACS, plus gyroscopic terms
};

AccelerationBounds accelerationBounds(const Vehicle& v, const ThrusterLayout& layout,
                                      double maxRate) {
  AccelerationBounds b;
  double torque = 0.0;
  for (const Thruster& t : layout.thrusters()) {
    b.linear += t.maxThrust / v.mass;
    torque += t.position.cross(t.direction).norm() * t.maxThrust;
  }
  if (layout.acs()) {
    torque += std::sqrt(3.0) * layout.acs()->maxTorque;
  }
  const double jMin = v.inertia.minCoeff();
  const double jMax = v.inertia.maxCoeff();
  const double gyro = std::isfinite(maxRate) ? jMax * maxRate * maxRate : 0.0;
  b.angular = (torque + gyro) / jMin;
  return b;
}

std::string seconds(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g s", v);
  return buf;
}

// The horizons a free-horizon plan may take: T_k = k·h for whole k in [lo, hi], the
// multiples of the control step within [min, max] (and at least one step).
class HorizonGrid {
 public:
  HorizonGrid(const HorizonRange& range, double step)
      : range_(range),
        step_(step),
        lo_(std::max(1.0, std::ceil(range.min / step - 1e-9))),
        hi_(std::floor(range.max / step + 1e-9)) {}

  bool empty() const { return !(hi_ >= lo_); }
  long size() const { return empty() ? 0 : static_cast<long>(hi_ - lo_) + 1; }
  double at(long i) const { return value(lo_ + static_cast<double>(i)); }  // i ∈ [0, size)
  long indexOf(double T) const {  // of the nearest grid horizon
    return static_cast<long>(std::clamp(std::round(T / step_), lo_, hi_) - lo_);
  }
  double lowest() const { return value(lo_); }
  double highest() const { return value(hi_); }

  // The grid horizon nearest to T after folding T into [lowest, highest] by reflection at
  // the ends (a sample beyond an end lands as far inside it, so the sampling density
  // near a bound does not pile up on the bound itself).
  double snap(double T) const {
    const double a = lowest(), b = highest(), w = b - a;
    if (!std::isfinite(T) || !(w > 0.0)) {
      return std::isfinite(T) ? a : value(std::round(0.5 * (lo_ + hi_)));
    }
    double u = std::fmod(T - a, 2.0 * w);
    if (u < 0.0) {
      u += 2.0 * w;
    }
    if (u > w) {
      u = 2.0 * w - u;
    }
    return at(indexOf(a + u));
  }

 private:
  // k·h, kept within [min, max] against rounding of the tolerant ceil/floor above.
  double value(double k) const { return std::clamp(k * step_, range_.min, range_.max); }

  HorizonRange range_;
  double step_;
  double lo_, hi_;  // whole numbers, as doubles
};

class WaypointEvaluator final : public SampleEvaluator {
 public:
  // `base` is the model at the fixed horizon, or, with `grid`, at the initial guess of a
  // free one: then every sample is generated at its own T = z(7m) by this evaluator's
  // copy of the model, moved to T when T changes (setHorizon rescales the spline map:
  // well under a microsecond, no allocation, exactly the model constructed for T, so the
  // evaluation is a function of z alone whatever the thread evaluated before).
  WaypointEvaluator(const PlanningProblem& p, const TrajectoryGenerator& base,
                    const AccelerationBounds& a, const HorizonGrid* grid)
      : problem_(p), base_(base), accel_(a), grid_(grid) {
    if (grid_ != nullptr) {
      own_.emplace(base);
    }
  }

  Evaluation evaluate(const Eigen::VectorXd& z) override {
    const TrajectoryGenerator& gen = generatorFor(z);
    decodeWaypoints(z, positions_, attitudes_);
    gen.generate(positions_, attitudes_, motion_, traj_);
    const Metrics m = computeMetrics(gen, traj_);
    return score(problem_, gen, traj_, m, accel_);
  }

  static Evaluation score(const PlanningProblem& problem, const TrajectoryGenerator& gen,
                          const SampledTrajectory& traj, const Metrics& m,
                          const AccelerationBounds& accel) {
    const auto n = static_cast<double>(traj.points.size());
    const PlanningConstraints& c = problem.constraints;
    const double maxRate = std::min(c.maxRate, gen.layout().maxRate());
    // Violation: the fraction of samples breaking each constraint plus how far the
    // worst one goes, so that the optimizer's fallback can rank infeasible samples.
    double violation =
        (m.allocationFailures + m.thrustViolations + m.torqueViolations + m.singularSamples) / n;
    int rateBad = 0, speedBad = 0, coneBad = 0;
    double rateExcess = 0.0, speedExcess = 0.0, coneExcess = 0.0;
    for (const TrajectoryPoint& p : traj.points) {
      const double w = p.state.w.norm();
      if (w > maxRate) {
        ++rateBad;
        rateExcess = std::max(rateExcess, w / maxRate - 1.0);
      }
      const double s = p.state.v.norm();
      if (s > c.maxSpeed) {
        ++speedBad;
        speedExcess = std::max(speedExcess, s / c.maxSpeed - 1.0);
      }
      if (c.fieldOfView) {
        const double g = c.fieldOfView->axis.dot(p.state.R * c.fieldOfView->sensor) -
                         std::cos(c.fieldOfView->halfAngle);
        if (g < 0.0) {
          ++coneBad;
          coneExcess = std::max(coneExcess, -g);
        }
      }
      if (c.keepOut) {
        const double g =
            std::cos(c.keepOut->halfAngle) - c.keepOut->axis.dot(p.state.R * c.keepOut->sensor);
        if (g < 0.0) {
          ++coneBad;
          coneExcess = std::max(coneExcess, -g);
        }
      }
    }
    violation += (rateBad + speedBad + coneBad) / n + rateExcess + speedExcess + coneExcess;
    // Collision checks are the expensive part: only for samples that pass the rest.
    if (violation <= 0.0 && problem.collision) {
      const double fext = problem.environment.model == Environment::Model::None
                              ? 0.0
                              : 2.0 *
                                    problem.environment
                                        .force(traj.points.front().state.x,
                                               traj.points.front().state.v, gen.vehicle().mass)
                                        .norm() /
                                    gen.vehicle().mass;
      const int hits = countCollisions(*problem.collision, traj, c.clearance,
                                       accel.linear + fext + 1e-6, accel.angular);
      violation += hits / n + (hits > 0 ? 1.0 : 0.0);
    }
    Evaluation e;
    e.violation = violation;
    switch (problem.cost) {
      case CostModel::ThrustTorque: {
        double sum = 0.0;
        const int nThr = static_cast<int>(gen.layout().thrusters().size());
        const bool acs = gen.layout().acs().has_value();
        auto integrand = [&](int k) {
          double v = traj.commands.col(k).head(nThr).sum();
          if (acs) {
            v += traj.commands.col(k).tail(3).norm();
          }
          return v;
        };
        for (std::size_t k = 1; k < traj.points.size(); ++k) {
          sum += 0.5 * (traj.points[k].t - traj.points[k - 1].t) *
                 (integrand(static_cast<int>(k)) + integrand(static_cast<int>(k) - 1));
        }
        e.cost = sum;
        break;
      }
      case CostModel::Fuel:
        e.cost = m.fuel;
        break;
      case CostModel::TimeFuel:
        e.cost = m.duration + problem.lambda * m.fuel;
        break;
    }
    return e;
  }

 private:
  const TrajectoryGenerator& generatorFor(const Eigen::VectorXd& z) {
    if (grid_ == nullptr) {
      return base_;
    }
    const double T = grid_->snap(z[z.size() - 1]);
    if (own_->options().horizon != T) {
      own_->setHorizon(T);
    }
    return *own_;
  }

  const PlanningProblem& problem_;
  const TrajectoryGenerator& base_;
  AccelerationBounds accel_;
  const HorizonGrid* grid_;
  std::optional<TrajectoryGenerator> own_;
  Eigen::Matrix3Xd positions_;
  std::vector<Matrix3d> attitudes_;
  Motion motion_;
  SampledTrajectory traj_;
};

// The optimizer's ranking: feasible before infeasible; feasible by cost, infeasible by
// violation, then cost (NaN violations and non-finite costs rank last, as there).
bool better(const Evaluation& a, const Evaluation& b) {
  auto violation = [](const Evaluation& e) {
    return std::isnan(e.violation) ? std::numeric_limits<double>::infinity() : e.violation;
  };
  auto cost = [](const Evaluation& e) {
    return std::isfinite(e.cost) ? e.cost : std::numeric_limits<double>::infinity();
  };
  const bool fa = violation(a) <= 0.0, fb = violation(b) <= 0.0;
  if (fa != fb) {
    return fa;
  }
  if (!fa && violation(a) != violation(b)) {
    return violation(a) < violation(b);
  }
  return cost(a) < cost(b);
}

// Line search of a free horizon after the optimizer: with the best waypoints fixed, the
// grid horizon that ranks best. The cross-entropy run locates the region of T but, its
// distribution narrowing with the waypoints', seldom lands on the best T for those
// waypoints (e.g. the shortest feasible T when time dominates the cost, or max when
// fuel does). Every grid point when there are at most 64, else 33 evenly spaced points
// and a golden-section search over the grid between the neighbours of the best of them.
// `z` and `best` change only for a strictly better candidate, so the plan never gets
// worse. Deterministic (a function of z); returns early when `stop` is triggered.
void refineHorizon(const HorizonGrid& grid, SampleEvaluator& evaluator, Eigen::VectorXd& z,
                   Evaluation& best, const std::stop_token& stop) {
  Eigen::VectorXd candidate = z;
  const Eigen::Index t = z.size() - 1;
  auto probe = [&](long i) {
    candidate[t] = grid.at(i);
    const Evaluation e = evaluator.evaluate(candidate);
    if (better(e, best)) {
      best = e;
      z[t] = candidate[t];
    }
    return e;
  };
  const long n = grid.size();
  const long current = grid.indexOf(z[t]);
  auto scan = [&](long from, long to) {
    for (long i = from; i <= to && !stop.stop_requested(); ++i) {
      if (i != current) {
        probe(i);
      }
    }
  };
  if (n <= 64) {
    scan(0, n - 1);
    return;
  }
  constexpr long kCoarse = 33;
  const long spacing = (n - 1 + kCoarse - 2) / (kCoarse - 1);  // ⌈(n − 1)/32⌉
  for (long i = 0; i < n - 1 && !stop.stop_requested(); i += spacing) {
    probe(i);
  }
  if (!stop.stop_requested()) {
    probe(n - 1);
  }
  // Golden section on the bracket around the best so far, assuming the ranking is
  // unimodal there; every probe can become the best.
  const long c = grid.indexOf(z[t]);
  long lo = std::max(0L, c - spacing), hi = std::min(n - 1, c + spacing);
  const double r = 0.5 * (std::sqrt(5.0) - 1.0);
  while (hi - lo > 2 && !stop.stop_requested()) {
    const double span = static_cast<double>(hi - lo);
    const long a = lo + std::max(1L, std::lround((1.0 - r) * span));
    const long b = std::max(a + 1, lo + std::lround(r * span));  // lo < a < b ≤ hi
    const Evaluation ea = probe(a);
    const Evaluation eb = probe(b);
    if (better(ea, eb)) {
      hi = b - 1;
    } else {
      lo = a + 1;
    }
  }
  scan(lo, hi);
}

}  // namespace

void PlanningConstraints::validate() const {
  if (std::isnan(maxSpeed) || maxSpeed <= 0.0) {
    throw InvalidInput("constraints.max_speed", "must be positive");
  }
  if (std::isnan(maxRate) || maxRate <= 0.0) {
    throw InvalidInput("constraints.max_rate", "must be positive");
  }
  requireNonNegative(clearance, "constraints.clearance");
  if (fieldOfView) {
    validateCone(*fieldOfView, "constraints.field_of_view");
  }
  if (keepOut) {
    validateCone(*keepOut, "constraints.sun_keep_out");
  }
}

void PlanningProblem::validate() const {
  vehicle.validate();
  environment.validate();
  boundary.validate();
  generator.validate();
  constraints.validate();
  optimizer.validate();
  requireNonNegative(positionSpread, "planner.position_spread");
  requirePositive(attitudeSpread, "planner.attitude_spread");
  if (cost == CostModel::TimeFuel) {
    requireNonNegative(lambda, "cost.lambda");
  }
  if (generator.waypoints < 1) {
    throw InvalidInput("planner.waypoints", "planning needs at least one waypoint");
  }
  if (freeHorizon) {
    const HorizonRange& r = *freeHorizon;
    requireNonNegative(r.min, "horizon.min");
    requirePositive(r.max, "horizon.max");
    if (r.min > r.max) {
      throw InvalidInput("horizon.min", "must not exceed horizon.max = " + seconds(r.max) +
                                            ", got " + seconds(r.min));
    }
    if (generator.horizon < r.min || generator.horizon > r.max) {
      throw InvalidInput("horizon.duration", "the initial guess must lie within [min, max] = [" +
                                                 seconds(r.min) + ", " + seconds(r.max) +
                                                 "], got " + seconds(generator.horizon));
    }
    if (HorizonGrid(r, generator.controlStep).empty()) {
      throw InvalidInput(
          "horizon.max",
          "the range [min, max] = [" + seconds(r.min) + ", " + seconds(r.max) +
              "] holds no whole number of control steps (h = " + seconds(generator.controlStep) +
              "); widen it or shorten planner.control_step");
    }
  }
}

const char* toString(PlanStatus status) {
  switch (status) {
    case PlanStatus::Planned:
      return "planned";
    case PlanStatus::NoFeasiblePlan:
      return "no_feasible_plan";
    case PlanStatus::Cancelled:
      return "cancelled";
  }
  return "unknown";
}

const char* toString(PlanMethod method) {
  switch (method) {
    case PlanMethod::Flatness:
      return "flatness";
    case PlanMethod::Inversion:
      return "inversion";
    case PlanMethod::BurnCoast:
      return "burn_coast";
  }
  return "unknown";
}

void checkStartAndGoal(const PlanningProblem& problem, const Matrix3d& goalAttitude) {
  if (!problem.collision) {
    return;
  }
  const BoundaryConditions& boundary = problem.boundary;
  const double c0 = problem.collision->clearance(boundary.start.R, boundary.start.x);
  if (c0 < problem.constraints.clearance) {
    throw InvalidInput("start.position",
                       c0 < 0.0 ? "the vehicle at the start intersects an obstacle"
                                : "the vehicle at the start is closer to an obstacle than "
                                  "constraints.clearance");
  }
  // At the goal attitude as given (for a single-axis vehicle the desired one; the
  // trajectory check covers the attitude the plan actually reaches).
  const double cg = problem.collision->clearance(goalAttitude, boundary.goalPosition) -
                    problem.constraints.clearance;
  if (cg < 0.0) {
    throw InvalidInput("goal.position",
                       "the vehicle at the goal intersects an obstacle (or is closer than "
                       "constraints.clearance): the goal is unreachable");
  }
}

IterationPaths iterationPaths(const PlanningProblem& problem,
                              const CrossEntropyIteration& iteration) {
  const BoundaryConditions& b = problem.boundary;
  // Every waypoint's coordinates start with its position: x_i, q_i (7 each) for the
  // spline methods, then T when the horizon is free; x_i (3 each) for burn–coast.
  const int m = problem.generator.waypoints;
  const Eigen::Index stride = problem.layout.mode() == ActuationMode::Underactuated ? 3 : 7;
  auto polyline = [&](const Eigen::VectorXd& z) {
    Eigen::Matrix3Xd path(3, m + 2);
    path.col(0) = b.start.x;
    for (int i = 0; i < m; ++i) {
      path.col(i + 1) = z.segment<3>(stride * i);
    }
    path.col(m + 1) = b.goalPosition;
    return path;
  };
  IterationPaths out;
  out.statistics = iteration.statistics;
  out.samples.reserve(iteration.samples.size());
  out.feasible.reserve(iteration.samples.size());
  for (std::size_t i = 0; i < iteration.samples.size(); ++i) {
    out.samples.push_back(polyline(iteration.samples[i]));
    out.feasible.push_back(iteration.evaluations[i].feasible() ? 1 : 0);
  }
  out.elite.assign(iteration.samples.size(), 0);
  for (const int e : iteration.elite) {
    out.elite[static_cast<std::size_t>(e)] = 1;
  }
  out.best = polyline(iteration.bestZ);
  return out;
}

void decodeWaypoints(const Eigen::VectorXd& z, Eigen::Matrix3Xd& positions,
                     std::vector<Matrix3d>& attitudes) {
  const auto m = static_cast<int>(z.size() / 7);  // a trailing T is not a whole waypoint
  positions.resize(3, m);
  attitudes.resize(m);
  for (int i = 0; i < m; ++i) {
    positions.col(i) = z.segment<3>(7 * i);
    const Eigen::Vector4d q = z.segment<4>(7 * i + 3);
    const double n = q.norm();
    attitudes[i] =
        n > 1e-12 ? Eigen::Quaterniond(q[0] / n, q[1] / n, q[2] / n, q[3] / n).toRotationMatrix()
                  : Matrix3d::Identity();
  }
}

Eigen::VectorXd encodeWaypoints(const Eigen::Matrix3Xd& positions,
                                const std::vector<Matrix3d>& attitudes) {
  const auto m = static_cast<int>(positions.cols());
  Eigen::VectorXd z(7 * m);
  for (int i = 0; i < m; ++i) {
    z.segment<3>(7 * i) = positions.col(i);
    const Eigen::Quaterniond q = so3::toQuaternion(attitudes[i]);
    z.segment<4>(7 * i + 3) << q.w(), q.x(), q.y(), q.z();
  }
  return z;
}

int countCollisions(const CollisionQuery& world, const SampledTrajectory& traj, double clearance,
                    double aMax, double alphaMax) {
  const double r = world.boundingRadius();
  const auto n = static_cast<int>(traj.points.size());
  int hits = 0;
  // Sweep radius of a block [k0, k1] tested at its middle sample c: every vehicle point
  // stays within s(‖v_c‖ + ‖ω_c‖r) + s²/2 (a_max + ω̇_max r) of its place at t_c, with
  // s = the longest time from t_c to the block's ends (plus half a sample gap at either
  // end, which the neighbouring blocks do not cover).
  auto test = [&](auto&& self, int k0, int k1) -> void {
    const int c = (k0 + k1) / 2;
    const TrajectoryPoint& p = traj.points[c];
    const double before = k0 > 0 ? 0.5 * (traj.points[k0].t - traj.points[k0 - 1].t) : 0.0;
    const double after = k1 < n - 1 ? 0.5 * (traj.points[k1 + 1].t - traj.points[k1].t) : 0.0;
    const double s = std::max(p.t - traj.points[k0].t + before, traj.points[k1].t - p.t + after);
    const double sweep =
        s * (p.state.v.norm() + p.state.w.norm() * r) + 0.5 * s * s * (aMax + alphaMax * r);
    if (!world.intersects(p.state.R, p.state.x, clearance + sweep)) {
      return;
    }
    if (k0 == k1) {
      ++hits;
      return;
    }
    self(self, k0, c);
    self(self, c + 1, k1);
  };
  constexpr int kBlock = 8;
  for (int k0 = 0; k0 < n; k0 += kBlock) {
    test(test, k0, std::min(n - 1, k0 + kBlock - 1));
  }
  return hits;
}

Plan plan(const PlanningProblem& problem, const CrossEntropyOptimizer::Observer& observer,
          std::stop_token stop) {
  problem.validate();
  if (problem.layout.mode() == ActuationMode::Underactuated) {
    return planBurnCoast(problem, observer, stop);
  }
  BoundaryConditions boundary = problem.boundary;
  if (problem.goalAttitudeFree && problem.layout.mode() != ActuationMode::SingleAxis) {
    boundary.goalAttitude = boundary.start.R;  // hold the attitude: no reason to turn
  }
  auto gen = std::make_shared<const TrajectoryGenerator>(
      problem.vehicle, problem.environment, problem.layout, boundary, problem.generator);

  checkStartAndGoal(problem, boundary.goalAttitude);

  // Algorithm 1, steps 1–2: equally spaced waypoints, covariance covering the workspace.
  Eigen::Matrix3Xd positions;
  std::vector<Matrix3d> attitudes;
  gen->straightLineWaypoints(positions, attitudes);
  CrossEntropyProblem ce;
  const int m = problem.generator.waypoints;
  // A free horizon is the last coordinate, after the 7m waypoint coordinates (which
  // iterationPaths and decodeWaypoints read), on the grid of whole control steps.
  std::optional<HorizonGrid> grid;
  if (problem.freeHorizon) {
    grid.emplace(*problem.freeHorizon, problem.generator.controlStep);
  }
  const int n = 7 * m + (grid ? 1 : 0);
  ce.initialMean.resize(n);
  ce.initialMean.head(7 * m) = encodeWaypoints(positions, attitudes);
  const double span = (boundary.goalPosition - boundary.start.x).norm();
  const double sigma =
      problem.positionSpread > 0.0 ? problem.positionSpread : 0.5 * std::max(0.5, span);
  Eigen::VectorXd diag(n);
  for (int i = 0; i < m; ++i) {
    diag.segment<3>(7 * i).setConstant(sigma * sigma);
    diag.segment<4>(7 * i + 3).setConstant(problem.attitudeSpread * problem.attitudeSpread);
  }
  if (grid) {
    // Mean: the guess; σ: half the distance from it to the farther end of the range, so
    // that ±2σ reaches both ends (at least one control step).
    const double guess = grid->snap(problem.generator.horizon);
    const double sigmaT = std::max(0.5 * std::max(guess - grid->lowest(), grid->highest() - guess),
                                   problem.generator.controlStep);
    ce.initialMean[n - 1] = guess;
    diag[n - 1] = sigmaT * sigmaT;
  }
  ce.initialCovariance = diag.asDiagonal();
  const HorizonGrid* gridPtr = grid ? &*grid : nullptr;
  ce.project = [m, gridPtr](Eigen::VectorXd& z, const Eigen::VectorXd& mean) {
    if (gridPtr != nullptr) {
      z[z.size() - 1] = gridPtr->snap(z[z.size() - 1]);
    }
    for (int i = 0; i < m; ++i) {
      auto q = z.segment<4>(7 * i + 3);
      const double n = q.norm();
      if (n < 1e-9) {
        q = mean.segment<4>(7 * i + 3).normalized();
      } else {
        q /= n;
      }
      if (q.dot(mean.segment<4>(7 * i + 3)) < 0.0) {
        q = -q;  // q and −q are one rotation: stay on the mean's hemisphere
      }
    }
  };
  const AccelerationBounds accel =
      accelerationBounds(problem.vehicle, problem.layout,
                         std::min(problem.constraints.maxRate, problem.layout.maxRate()));
  const PlanningProblem* pp = &problem;
  const TrajectoryGenerator* g = gen.get();
  ce.makeEvaluator = [pp, g, accel, gridPtr]() -> std::unique_ptr<SampleEvaluator> {
    return std::make_unique<WaypointEvaluator>(*pp, *g, accel, gridPtr);
  };

  CrossEntropyOptimizer optimizer(problem.optimizer);
  optimizer.setObserver(observer);
  const CrossEntropyResult result = optimizer.run(ce, stop);

  Plan out;
  out.method = problem.layout.mode() == ActuationMode::SingleAxis ? PlanMethod::Flatness
                                                                  : PlanMethod::Inversion;
  out.optimizerStatus = result.status;
  out.iterations = result.statistics;
  out.generator = gen;
  if (result.bestZ.size() == 0) {
    out.status = result.status == CrossEntropyStatus::Cancelled ? PlanStatus::Cancelled
                                                                : PlanStatus::NoFeasiblePlan;
    return out;
  }
  Eigen::VectorXd bestZ = result.bestZ;
  if (grid) {
    if (result.status != CrossEntropyStatus::Cancelled) {
      Evaluation best = result.best;
      refineHorizon(*grid, *ce.makeEvaluator(), bestZ, best, stop);
    }
    GeneratorOptions o = problem.generator;  // the model at the chosen horizon
    o.horizon = grid->snap(bestZ[n - 1]);
    gen = std::make_shared<const TrajectoryGenerator>(problem.vehicle, problem.environment,
                                                      problem.layout, boundary, o);
    out.generator = gen;
  }
  decodeWaypoints(bestZ, out.waypoints, out.waypointAttitudes);
  gen->generate(out.waypoints, out.waypointAttitudes, out.motion, out.trajectory);
  out.timeline = makeSplineMotion(gen, out.motion);
  out.metrics = computeMetrics(*gen, out.trajectory);
  const Evaluation e = WaypointEvaluator::score(problem, *gen, out.trajectory, out.metrics, accel);
  out.cost = e.cost;
  out.violation = e.violation;
  if (problem.collision) {
    for (const TrajectoryPoint& p : out.trajectory.points) {
      out.minClearance =
          std::min(out.minClearance, problem.collision->clearance(p.state.R, p.state.x));
    }
  }
  if (result.status == CrossEntropyStatus::Cancelled || (grid && stop.stop_requested())) {
    out.status = PlanStatus::Cancelled;  // (a stop during the horizon's line search too)
  } else {
    out.status = e.feasible() ? PlanStatus::Planned : PlanStatus::NoFeasiblePlan;
  }
  return out;
}

}  // namespace cubeplan::planner
