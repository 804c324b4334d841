#include "planner/burn_plan.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <unsupported/Eigen/MatrixFunctions>

#include "planner/allocation.hpp"
#include "planner/constraints.hpp"
#include "planner/errors.hpp"
#include "planner/planned_motion.hpp"
#include "planner/so3.hpp"

namespace cubeplan::planner {

namespace {

using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;
using Mat7 = Eigen::Matrix<double, 7, 7>;
using Vec7 = Eigen::Matrix<double, 7, 1>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

constexpr double kCommandStep = 0.1;         // s: the commands change only on this grid
constexpr int kSubsteps = 2;                 // RK4 steps per command interval (0.05 s)
constexpr double kForceMargin = 0.9;         // burns use at most this share of the pure force
constexpr double kTorqueMargin = 0.8;        // slews use at most this share of the pure torque
constexpr double kRateMargin = 0.9;          // and of the rate bound
constexpr double kTiny = 1e-9;               // m/s: a smaller Δv needs no burn
constexpr double kKp = 0.04;                 // attitude feedback, 1/s² (ω_n = 0.2 rad/s)
constexpr double kKd = 0.32;                 // 1/s (ζ = 0.8)
constexpr double kPositionTolerance = 1e-5;  // m, realised waypoints and goal
constexpr double kVelocityTolerance = 1e-7;  // m/s, goal velocity

// ---- capabilities --------------------------------------------------------------------

// Largest s such that s·dir is allocated exactly within the bounds, and Σu/s there.
std::pair<double, double> pureCapacity(const ThrusterLayout& layout, const Vec6& dir) {
  double hi = 0.0;
  for (const Thruster& t : layout.thrusters()) {
    hi += t.maxThrust * (1.0 + t.position.norm());
  }
  // Exactly reproduced (relative to its size: allocate's own tolerance is absolute).
  auto feasible = [&](double s) {
    const ThrusterLayout::Allocation a = layout.allocate(s * dir);
    return a.feasible && a.residual <= 1e-9 * s;
  };
  double lo = 1e-4 * hi;
  if (hi <= 0.0 || !feasible(lo)) {
    return {0.0, 0.0};
  }
  for (int i = 0; i < 60 && hi - lo > 1e-9 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (feasible(mid) ? lo : hi) = mid;
  }
  const ThrusterLayout::Allocation a = layout.allocate(0.5 * lo * dir);
  return {lo, a.u.sum() / (0.5 * lo)};
}

Vec6 wrenchDir(bool torque, int axis, double sense) {
  Vec6 w = Vec6::Zero();
  w[(torque ? 0 : 3) + axis] = sense;
  return w;
}

// ---- affine translational dynamics ----------------------------------------------------

// State-transition matrices Φ(k g), k = 0..K, and Φ(t) for any t.
class Transition {
 public:
  Transition(const Mat7& M, double step, int count) : M_(M), step_(step) {
    table_.resize(static_cast<std::size_t>(count) + 1);
    const Mat7 one = (M * step).exp();
    table_[0].setIdentity();
    for (std::size_t k = 1; k < table_.size(); ++k) {
      table_[k] = one * table_[k - 1];
    }
  }
  double step() const { return step_; }
  Mat7 at(double t) const {
    const double k = t / step_;
    const double r = std::round(k);
    if (std::abs(k - r) < 1e-9 && r >= 0 && r < static_cast<double>(table_.size())) {
      return table_[static_cast<std::size_t>(r)];
    }
    return (M_ * t).exp();
  }
  const Mat7& grid(int k) const { return table_[static_cast<std::size_t>(k)]; }

 private:
  Mat7 M_;
  double step_;
  std::vector<Mat7> table_;
};

// ---- slews ----------------------------------------------------------------------------

// A rest-to-rest rotation by `angle` about a body axis: constant angular acceleration
// +a for n command steps, −a for n more.
struct AxisSlew {
  int axis = 0;
  double angle = 0.0;
  int steps = 0;  // n; the slew lasts 2n steps
  double accel() const {
    const double d = steps * kCommandStep;
    return steps > 0 ? angle / (d * d) : 0.0;
  }
};

struct Slew {
  AxisSlew first, second;  // about the burn axis a, then about b
  Matrix3d end;            // attitude after the slew
  int steps() const { return 2 * (first.steps + second.steps); }
  double duration() const { return steps() * kCommandStep; }
};

class BurnModel {
 public:
  BurnModel(const PlanningProblem& p, const BurnCapabilities& caps)
      : problem_(p), caps_(caps), a_(caps.burnAxis), b_(caps.slewAxis) {
    const double rate = std::min(p.constraints.maxRate, p.layout.maxRate());
    rateLimit_ = kRateMargin * rate;
    for (int i = 0; i < 2; ++i) {
      const int axis = i == 0 ? a_ : b_;
      accelLimit_[i] = kTorqueMargin * caps.maxTorque[i] / p.vehicle.inertia[axis];
    }
    ea_ = Vector3d::Unit(a_);
    eb_ = Vector3d::Unit(b_);
    ec_ = ea_.cross(eb_);
  }

  // Fewest command steps n (the turn lasts 2n) within the torque and rate bounds.
  int minSteps(int which, double angle) const {
    const double phi = std::abs(angle);
    if (phi < 1e-9) {
      return 0;
    }
    const double byTorque = std::sqrt(phi / accelLimit_[which]) / kCommandStep;
    const double byRate = phi / (rateLimit_ * kCommandStep);
    return std::max(1, static_cast<int>(std::ceil(std::max(byTorque, byRate) - 1e-9)));
  }

  // Σu of a rest-to-rest turn by φ in 2n steps: 2 J |φ| c / (n δ).
  double turnFuel(int which, double angle, int steps) const {
    if (steps == 0) {
      return 0.0;
    }
    const int axis = which == 0 ? a_ : b_;
    return 2.0 * problem_.vehicle.inertia[axis] * std::abs(angle) * caps_.fuelPerTorque[which] /
           (steps * kCommandStep);
  }

  // The two-axis slew from R (at rest) that points body axis a along `target` (frame)
  // within `window` command steps: of the two solutions, and of the splits of the window
  // between the two turns, the one that needs the least fuel (a slower turn needs less:
  // its fuel is ∝ 1/duration), within the torque and rate bounds. With `keep`, its step
  // counts are kept (so that the slew changes smoothly with the target). *late: steps
  // beyond the window.
  Slew slew(const Matrix3d& R, const Vector3d& target, int window, const Slew* keep, int* late,
            double* fuel) const {
    const Vector3d t = R.transpose() * target;
    const double tb = t.dot(eb_), tc = t.dot(ec_), ta = t.dot(ea_);
    const double rho = std::hypot(tb, tc);
    const double g0 = std::atan2(-tb, tc);
    Slew best;
    int bestLate = std::numeric_limits<int>::max();
    double bestFuel = std::numeric_limits<double>::infinity();
    for (int option = 0; option < 2; ++option) {
      double gamma = g0 + (option == 0 ? 0.0 : std::numbers::pi);
      if (gamma > std::numbers::pi) {
        gamma -= 2.0 * std::numbers::pi;
      }
      double theta = std::atan2(option == 0 ? -rho : rho, ta);
      if (rho < 1e-12) {
        gamma = 0.0;  // already along ±a: no turn about a needed
        theta = ta > 0.0 ? 0.0 : std::numbers::pi;
      }
      Slew s;
      s.first.axis = a_;
      s.first.angle = gamma;
      s.second.axis = b_;
      s.second.angle = theta;
      const int n1 = minSteps(0, gamma), n2 = minSteps(1, theta);
      if (keep) {
        s.first.steps = n1 > 0 ? std::max(keep->first.steps, 1) : 0;
        s.second.steps = n2 > 0 ? std::max(keep->second.steps, 1) : 0;
      } else {
        const int half = window / 2;
        s.first.steps = n1;
        s.second.steps = n2;
        const double k1 = std::sqrt(turnFuel(0, gamma, 1)), k2 = std::sqrt(turnFuel(1, theta, 1));
        if (n1 + n2 < half && k1 + k2 > 0.0) {
          s.first.steps = n1 > 0 ? std::max(n1, static_cast<int>(half * k1 / (k1 + k2))) : 0;
          s.second.steps = n2 > 0 ? std::max(n2, half - s.first.steps) : 0;
          if (n2 == 0) {
            s.first.steps = half;
          }
        }
      }
      const int l = std::max(0, s.steps() - window);
      const double f = turnFuel(0, gamma, s.first.steps) + turnFuel(1, theta, s.second.steps);
      if (l < bestLate || (l == bestLate && f < bestFuel)) {
        bestLate = l;
        bestFuel = f;
        s.end = R * Eigen::AngleAxisd(gamma, ea_).toRotationMatrix() *
                Eigen::AngleAxisd(theta, eb_).toRotationMatrix();
        best = s;
      }
    }
    *late = bestLate;
    *fuel = bestFuel;
    return best;
  }

  int burnSteps(double dv, int sense) const {
    const double force = kForceMargin * caps_.maxForce[sense > 0 ? 1 : 0];
    return std::max(
        1, static_cast<int>(std::ceil(problem_.vehicle.mass * dv / (force * kCommandStep) - 1e-9)));
  }

  const Vector3d& burnAxis() const { return ea_; }
  const BurnCapabilities& caps() const { return caps_; }

 private:
  const PlanningProblem& problem_;
  BurnCapabilities caps_;
  int a_, b_;
  Vector3d ea_, eb_, ec_;
  double rateLimit_ = 0.0;
  double accelLimit_[2] = {0.0, 0.0};
};

// ---- impulsive design -----------------------------------------------------------------

struct Impulses {
  std::vector<double> time;  // τ_j, j = 0..m+1
  std::vector<Vector3d> dv;  // Δv_j
};

// The linear map from the Δv's to the constrained quantities (node positions, goal
// position and velocity), and the free response.
void impulseSystem(const Transition& phi, const Vec7& s0, const std::vector<double>& nodeTimes,
                   double T, const std::vector<double>& tau, MatrixXd& J, VectorXd& free) {
  const int m = static_cast<int>(nodeTimes.size());
  const int n = 3 * (m + 2);
  J.setZero(n, n);
  free.resize(n);
  for (int k = 0; k <= m; ++k) {
    const double t = k < m ? nodeTimes[static_cast<std::size_t>(k)] : T;
    const Vec7 f = phi.at(t) * s0;
    free.segment<3>(3 * k) = f.head<3>();
    if (k == m) {
      free.segment<3>(3 * (m + 1)) = f.segment<3>(3);
    }
    for (int j = 0; j < m + 2; ++j) {
      const double dt = t - tau[static_cast<std::size_t>(j)];
      if (dt < -1e-9) {
        continue;
      }
      const Mat7 P = phi.at(std::max(dt, 0.0));
      J.block<3, 3>(3 * k, 3 * j) = P.block<3, 3>(0, 3);
      if (k == m) {
        J.block<3, 3>(3 * (m + 1), 3 * j) = P.block<3, 3>(3, 3);
      }
    }
  }
}

VectorXd targets(const Eigen::Matrix3Xd& waypoints, const BoundaryConditions& b) {
  const auto m = waypoints.cols();
  VectorXd y(3 * (m + 2));
  for (Eigen::Index k = 0; k < m; ++k) {
    y.segment<3>(3 * k) = waypoints.col(k);
  }
  y.segment<3>(3 * m) = b.goalPosition;
  y.segment<3>(3 * (m + 1)) = b.goalVelocity;
  return y;
}

// ---- the burn schedule ----------------------------------------------------------------

struct BurnStep {
  bool active = false;
  int sense = +1;
  Slew slew;           // from the previous attitude to this burn's
  int slewStart = 0;   // command step
  int start = 0;       // first command step of the burn
  int steps = 0;       // burn length in command steps
  Vector3d direction;  // frame
  double force = 0.0;  // N along sense·a
};

struct Schedule {
  std::vector<BurnStep> burns;
  double lateness = 0.0;  // s by which slews overrun their windows (0 = feasible)
  double fuel = 0.0;      // Σu·dt estimate of burns and slews
};

// Builds the schedule for the Δv's. Burn j is centred on tau[j], except the first, which
// starts when the initial slew ends (a slew of at most `firstWindow` steps), and the
// last, which ends at T. Every other slew spans the whole coast before its burn (the
// slower, the cheaper). With `fixed`, the senses and step counts of `fixed` are kept
// and only directions, angles and forces change.
Schedule schedule(const BurnModel& model, const PlanningProblem& p, const Impulses& imp,
                  int totalSteps, int firstWindow, const Schedule* fixed) {
  const auto nb = imp.dv.size();
  Schedule s;
  s.burns.resize(nb);
  Matrix3d R = p.boundary.start.R;
  int free = 0;  // first command step after the previous burn
  const double mass = p.vehicle.mass;
  const auto& caps = model.caps();
  for (std::size_t j = 0; j < nb; ++j) {
    BurnStep& b = s.burns[j];
    const double dv = imp.dv[j].norm();
    if (dv < kTiny) {
      continue;
    }
    b.active = true;
    b.direction = imp.dv[j] / dv;
    int senses[2] = {+1, -1};
    if (caps.fuelPerForce[0] < caps.fuelPerForce[1]) {
      std::swap(senses[0], senses[1]);
    }
    const BurnStep* keep =
        fixed && j < fixed->burns.size() && fixed->burns[j].active ? &fixed->burns[j] : nullptr;
    int bestLate = std::numeric_limits<int>::max();
    double bestFuel = std::numeric_limits<double>::infinity();
    for (int option = 0; option < (keep ? 1 : 2); ++option) {
      BurnStep c = b;
      c.sense = keep ? keep->sense : senses[option];
      c.steps = keep ? keep->steps : model.burnSteps(dv, c.sense);
      c.force = mass * dv / (c.steps * kCommandStep);
      c.slewStart = free;
      if (keep) {
        c.start = keep->start;
      } else if (j == 0) {
        c.start = free + firstWindow;
      } else if (j + 1 == nb) {
        c.start = totalSteps - c.steps;
      } else {
        c.start = static_cast<int>(std::lround(imp.time[j] / kCommandStep - 0.5 * c.steps));
      }
      int late = 0;
      double slewFuel = 0.0;
      c.slew = model.slew(R, c.sense * b.direction, c.start - free, keep ? &keep->slew : nullptr,
                          &late, &slewFuel);
      if (j == 0 && !keep) {
        // Never wait idle at the start: burn as soon as the turn is done.
        c.start = free + std::min(firstWindow, c.slew.steps());
      }
      const double fuel = mass * dv * caps.fuelPerForce[c.sense > 0 ? 1 : 0] + slewFuel;
      if (late < bestLate || (late == bestLate && fuel < bestFuel)) {
        bestLate = late;
        bestFuel = fuel;
        b = c;
      }
    }
    s.lateness += bestLate * kCommandStep;
    if (b.start < free || b.start + b.steps > totalSteps) {
      s.lateness += kCommandStep *
                    (std::max(0, free - b.start) + std::max(0, b.start + b.steps - totalSteps));
    }
    s.fuel += bestFuel;
    R = b.slew.end;
    free = std::max(free, b.start + b.steps);
  }
  return s;
}

double burnCentre(const BurnStep& b) {
  return (b.start + 0.5 * b.steps) * kCommandStep;
}

// ---- the realised motion --------------------------------------------------------------

// The plan as executed: piecewise-constant body wrench on the command grid, the state
// at every grid time, integrated with RK4 at kSubsteps steps per interval.
class BurnMotion final : public PlannedMotion {
 public:
  BurnMotion(const PlanningProblem& p, double horizon)
      : layout_(p.layout),
        integrator_(p.vehicle, p.environment),
        vehicle_(p.vehicle),
        environment_(p.environment),
        horizon_(horizon) {}

  double duration() const override { return horizon_; }
  const ThrusterLayout& layout() const override { return layout_; }

  TrajectoryPoint at(double t) const override {
    t = std::clamp(t, 0.0, horizon_);
    const int n = intervals();
    int i = std::min(static_cast<int>(std::floor(t / kCommandStep + 1e-9)), n);
    TrajectoryPoint p;
    p.t = t;
    p.state = states_[static_cast<std::size_t>(i)];
    const double rest = t - i * kCommandStep;
    const Wrench w = i < n ? wrench_[static_cast<std::size_t>(i)] : Wrench{};
    if (rest > 1e-12 && i < n) {
      const ControlFunction hold = [&w](double, const State&) { return w; };
      p.state = integrator_.integrate(p.state, i * kCommandStep, t, kCommandStep / kSubsteps, hold);
    }
    p.wrench = w;
    const State& s = p.state;
    p.acceleration = (environment_.force(s.x, s.v, vehicle_.mass) + s.R * w.force) / vehicle_.mass;
    const Vector3d& J = vehicle_.inertia;
    p.omegaDot = ((J.cwiseProduct(s.w)).cross(s.w) + environment_.torque(s.R, J) + w.torque)
                     .cwiseQuotient(J);
    p.thrustAxis = s.R * w.force.normalized();
    return p;
  }

  Wrench meanWrench(double t0, double t1) const override {
    Wrench mean;
    const int n = intervals();
    const int i0 = std::max(0, static_cast<int>(std::floor(t0 / kCommandStep + 1e-9)));
    for (int i = i0; i < n && i * kCommandStep < t1 - 1e-12; ++i) {
      const double a = std::max(t0, i * kCommandStep);
      const double b = std::min(t1, (i + 1) * kCommandStep);
      if (b > a) {
        const double f = (b - a) / (t1 - t0);
        mean.force += f * wrench_[static_cast<std::size_t>(i)].force;
        mean.torque += f * wrench_[static_cast<std::size_t>(i)].torque;
      }
    }
    return mean;
  }

  int intervals() const { return static_cast<int>(wrench_.size()); }

  std::vector<State> states_;   // at i·δ, i = 0..n
  std::vector<Wrench> wrench_;  // applied B u on [iδ, (i+1)δ)
  MatrixXd commands_;           // actuators × n

 private:
  ThrusterLayout layout_;
  Integrator integrator_;
  Vehicle vehicle_;
  Environment environment_;
  double horizon_;
};

// Reference attitude, rate and angular acceleration of every command step.
struct Reference {
  std::vector<Matrix3d> R;
  std::vector<Vector3d> w, wdot, force;  // body
};

Reference reference(const PlanningProblem& p, const Schedule& s, int n, const Vector3d& ea) {
  Reference ref;
  ref.R.assign(static_cast<std::size_t>(n) + 1, p.boundary.start.R);
  ref.w.assign(static_cast<std::size_t>(n) + 1, Vector3d::Zero());
  ref.wdot.assign(static_cast<std::size_t>(n), Vector3d::Zero());
  ref.force.assign(static_cast<std::size_t>(n), Vector3d::Zero());
  Matrix3d R = p.boundary.start.R;
  int filled = 0;  // ref.R[0..filled] is set
  auto holdUntil = [&](int k) {
    for (int i = filled + 1; i <= std::min(k, n); ++i) {
      ref.R[static_cast<std::size_t>(i)] = R;
    }
    filled = std::max(filled, std::min(k, n));
  };
  for (const BurnStep& b : s.burns) {
    if (!b.active) {
      continue;
    }
    int k = b.slewStart;
    holdUntil(k);
    for (const AxisSlew* x : {&b.slew.first, &b.slew.second}) {
      const Vector3d e = Vector3d::Unit(x->axis);
      const double a = x->accel();
      double angle = 0.0, rate = 0.0;
      for (int i = 0; i < 2 * x->steps && k < n; ++i, ++k) {
        const double acc = i < x->steps ? a : -a;
        ref.wdot[static_cast<std::size_t>(k)] = acc * e;
        angle += rate * kCommandStep + 0.5 * acc * kCommandStep * kCommandStep;
        rate += acc * kCommandStep;
        ref.R[static_cast<std::size_t>(k) + 1] = R * Eigen::AngleAxisd(angle, e).toRotationMatrix();
        ref.w[static_cast<std::size_t>(k) + 1] = rate * e;
      }
      R = R * Eigen::AngleAxisd(x->angle, e).toRotationMatrix();
      filled = std::max(filled, std::min(k, n));
      ref.w[static_cast<std::size_t>(std::min(k, n))].setZero();
    }
    holdUntil(b.start);
    for (int i = b.start; i < b.start + b.steps; ++i) {
      if (i >= 0 && i < n) {
        ref.force[static_cast<std::size_t>(i)] = b.sense * b.force * ea;
      }
    }
  }
  holdUntil(n);
  return ref;
}

class Realiser {
 public:
  Realiser(const PlanningProblem& p, double horizon)
      : p_(p),
        horizon_(horizon),
        n_(static_cast<int>(std::lround(horizon / kCommandStep))),
        integrator_(p.vehicle, p.environment) {
    const auto& B = p.layout.B();
    double tScale = 0.0, fScale = 0.0;
    for (const Thruster& t : p.layout.thrusters()) {
      tScale = std::max(tScale, t.position.cross(t.direction).norm() * t.maxThrust);
      fScale = std::max(fScale, t.maxThrust);
    }
    weights_.head<3>().setConstant(100.0 / std::max(tScale, 1e-12));
    weights_.tail<3>().setConstant(1.0 / std::max(fScale, 1e-12));
    A_ = weights_.asDiagonal() * B;
    lower_ = p.layout.lowerBounds();
    upper_ = p.layout.upperBounds();
  }

  int steps() const { return n_; }

  // Simulates the schedule; returns the motion.
  std::shared_ptr<BurnMotion> simulate(const Schedule& s, const Vector3d& ea) const {
    const Reference ref = reference(p_, s, n_, ea);
    auto motion = std::make_shared<BurnMotion>(p_, horizon_);
    motion->states_.resize(static_cast<std::size_t>(n_) + 1);
    motion->wrench_.resize(static_cast<std::size_t>(n_));
    motion->commands_.resize(p_.layout.actuatorCount(), n_);
    State st = p_.boundary.start;
    motion->states_[0] = st;
    const Vector3d& J = p_.vehicle.inertia;
    for (int i = 0; i < n_; ++i) {
      const auto k = static_cast<std::size_t>(i);
      // Feedback to the reference attitude (the plan is this simulation, so feedback
      // computed from its own state is still an open-loop command sequence).
      const Vector3d eR = so3::log(st.R.transpose() * ref.R[k]);
      const Vector3d wdot = ref.wdot[k] + kKp * eR + kKd * (ref.w[k] - st.w);
      const Vector3d torque =
          J.cwiseProduct(wdot) + st.w.cross(J.cwiseProduct(st.w)) - p_.environment.torque(st.R, J);
      Vec6 wd;
      wd << torque, ref.force[k];
      const BoxLeastSquaresResult r =
          solveBoxLeastSquares(A_, weights_.cwiseProduct(wd), lower_, upper_);
      VectorXd u = r.x;
      for (Eigen::Index j = 0; j < u.size(); ++j) {
        if (std::abs(u[j]) < 1e-15) {
          u[j] = 0.0;  // rounding residue of the solver: an exact zero for the valves
        }
      }
      const Vec6 applied = p_.layout.B() * u;
      Wrench w;
      w.torque = applied.head<3>();
      w.force = applied.tail<3>();
      motion->wrench_[k] = w;
      motion->commands_.col(i) = u;
      const ControlFunction hold = [&w](double, const State&) { return w; };
      st = integrator_.integrate(st, i * kCommandStep, (i + 1) * kCommandStep,
                                 kCommandStep / kSubsteps, hold);
      motion->states_[k + 1] = st;
    }
    return motion;
  }

 private:
  const PlanningProblem& p_;
  double horizon_;
  int n_;
  Integrator integrator_;
  Vec6 weights_;
  MatrixXd A_;
  VectorXd lower_, upper_;
};

// ---- the cross-entropy sample evaluator -----------------------------------------------

struct Setup {
  const PlanningProblem* problem = nullptr;
  const BurnModel* model = nullptr;
  const Transition* phi = nullptr;
  std::vector<double> nodeTimes;  // on the command grid
  int totalSteps = 0;
  int firstWindow = 0;  // command steps of the initial slew at most
};

// Impulsive design for one waypoint set: two passes, the second with the first burn's
// time set by its slew and the last burn's by its length.
struct Design {
  Impulses imp;
  Schedule sched;
  bool ok = false;
};

Design design(const Setup& su, const Eigen::Matrix3Xd& waypoints, MatrixXd& J, VectorXd& free) {
  const PlanningProblem& p = *su.problem;
  const int m = static_cast<int>(waypoints.cols());
  const double T = su.totalSteps * kCommandStep;
  Design d;
  d.imp.time.resize(static_cast<std::size_t>(m) + 2);
  d.imp.time.front() = 0.0;
  for (int k = 0; k < m; ++k) {
    d.imp.time[static_cast<std::size_t>(k) + 1] = su.nodeTimes[static_cast<std::size_t>(k)];
  }
  d.imp.time.back() = T;
  Vec7 s0;
  s0 << p.boundary.start.x, p.boundary.start.v, 1.0;
  const VectorXd y = targets(waypoints, p.boundary);
  for (int pass = 0; pass < 2; ++pass) {
    impulseSystem(*su.phi, s0, su.nodeTimes, T, d.imp.time, J, free);
    const Eigen::PartialPivLU<MatrixXd> lu(J);
    const VectorXd x = lu.solve(y - free);
    if (!x.allFinite() || (J * x - (y - free)).norm() > 1e-6 * (1.0 + y.norm())) {
      return d;
    }
    d.imp.dv.resize(static_cast<std::size_t>(m) + 2);
    for (int j = 0; j < m + 2; ++j) {
      d.imp.dv[static_cast<std::size_t>(j)] = x.segment<3>(3 * j);
    }
    d.sched = schedule(*su.model, p, d.imp, su.totalSteps, su.firstWindow, nullptr);
    if (pass == 0) {
      const BurnStep& first = d.sched.burns.front();
      const BurnStep& last = d.sched.burns.back();
      // Snap to the optimizer's grid so the table of Φ applies.
      const double g = su.phi->step();
      d.imp.time.front() = first.active ? std::ceil(burnCentre(first) / g) * g : 0.0;
      d.imp.time.back() = last.active ? std::floor(burnCentre(last) / g) * g : T;
      if (m > 0 && d.imp.time.front() >= su.nodeTimes.front()) {
        d.sched.lateness += d.imp.time.front() - su.nodeTimes.front() + kCommandStep;
        return d;
      }
    }
  }
  d.ok = true;
  return d;
}

class BurnEvaluator final : public SampleEvaluator {
 public:
  explicit BurnEvaluator(const Setup& su)
      : su_(su), scorer_(*su.problem, ConstraintScorer::Attitude::Unknown) {}

  Evaluation evaluate(const VectorXd& z) override {
    const PlanningProblem& p = *su_.problem;
    const int m = p.generator.waypoints;
    positions_.resize(3, m);
    for (int i = 0; i < m; ++i) {
      positions_.col(i) = z.segment<3>(3 * i);
    }
    Evaluation e;
    const Design d = design(su_, positions_, J_, free_);
    if (d.imp.dv.empty()) {
      e.violation = 1e6;  // singular design (e.g. two impulses at one time)
      return e;
    }
    const double T = su_.totalSteps * kCommandStep;
    double violation = d.sched.lateness / T + (d.sched.lateness > 0.0 ? 1.0 : 0.0);
    if (!d.ok) {
      violation += 1.0;
    }
    // The impulsive path on the optimizer's grid, for speed and obstacles.
    const Transition& phi = *su_.phi;
    const double g = phi.step();
    const int K = static_cast<int>(std::lround(T / g));
    traj_.points.resize(static_cast<std::size_t>(K) + 1);
    Vec7 s;
    s << p.boundary.start.x, p.boundary.start.v, 1.0;
    std::size_t next = 0;
    ConstraintTally tally;
    double peakSpeed = 0.0;
    double from = 0.0;  // time of s
    for (int k = 0; k <= K; ++k) {
      const double t = k * g;
      while (next < d.imp.dv.size() && d.imp.time[next] <= t + 1e-9) {
        s = phi.at(d.imp.time[next] - from) * s;
        from = d.imp.time[next];
        s.segment<3>(3) += d.imp.dv[next];
        ++next;
      }
      const Vec7 now = phi.at(t - from) * s;
      TrajectoryPoint& tp = traj_.points[static_cast<std::size_t>(k)];
      tp.t = t;
      tp.state.R.setIdentity();
      tp.state.x = now.head<3>();
      tp.state.v = now.segment<3>(3);
      tp.state.w.setZero();
      scorer_.add(tp.state, tally);
      peakSpeed = std::max(peakSpeed, tp.state.v.norm());
    }
    // The one scorer (constraints.hpp) with the attitude unknown: speed, and collisions of
    // the bounding sphere.
    const auto n = static_cast<double>(K + 1);
    violation += ConstraintScorer::violation(tally, n);
    if (p.collision) {
      const int hits = scorer_.collisions(
          traj_, scorer_.sweepAcceleration(traj_.points.front().state, peakSpeed));
      violation += ConstraintScorer::collisionViolation(hits, n);
    }
    e.violation = violation;
    e.cost = p.cost == CostModel::TimeFuel ? T + p.lambda * d.sched.fuel : d.sched.fuel;
    return e;
  }

 private:
  const Setup& su_;
  ConstraintScorer scorer_;
  Eigen::Matrix3Xd positions_;
  MatrixXd J_;
  VectorXd free_;
  SampledTrajectory traj_;
};

// ---- realisation and checks -----------------------------------------------------------

struct Realisation {
  std::shared_ptr<BurnMotion> motion;
  double positionError = std::numeric_limits<double>::infinity();
  double velocityError = std::numeric_limits<double>::infinity();
  double lateness = 0.0;
};

// residual = achieved − target at the node times and the goal.
VectorXd residual(const BurnMotion& motion, const std::vector<double>& nodeTimes, const VectorXd& y,
                  int m) {
  VectorXd r(y.size());
  for (int k = 0; k < m; ++k) {
    const auto i = static_cast<std::size_t>(
        std::lround(nodeTimes[static_cast<std::size_t>(k)] / kCommandStep));
    r.segment<3>(3 * k) = motion.states_[i].x - y.segment<3>(3 * k);
  }
  r.segment<3>(3 * m) = motion.states_.back().x - y.segment<3>(3 * m);
  r.segment<3>(3 * (m + 1)) = motion.states_.back().v - y.segment<3>(3 * (m + 1));
  return r;
}

double positionPart(const VectorXd& r, int m) {
  double e = 0.0;
  for (int k = 0; k <= m; ++k) {
    e = std::max(e, r.segment<3>(3 * k).norm());
  }
  return e;
}

Realisation realise(const Setup& su, const Eigen::Matrix3Xd& waypoints) {
  const PlanningProblem& p = *su.problem;
  const int m = static_cast<int>(waypoints.cols());
  const double T = su.totalSteps * kCommandStep;
  MatrixXd J;
  VectorXd free;
  Design d = design(su, waypoints, J, free);
  Realisation out;
  if (d.imp.dv.empty()) {
    return out;
  }
  // The impulse times of the schedule itself, and the exact Jacobian there.
  Impulses imp = d.imp;
  for (std::size_t j = 0; j < imp.dv.size(); ++j) {
    if (d.sched.burns[j].active) {
      imp.time[j] = burnCentre(d.sched.burns[j]);
    }
  }
  Vec7 s0;
  s0 << p.boundary.start.x, p.boundary.start.v, 1.0;
  impulseSystem(*su.phi, s0, su.nodeTimes, T, imp.time, J, free);
  const Eigen::PartialPivLU<MatrixXd> lu(J);
  const VectorXd y = targets(waypoints, p.boundary);
  VectorXd x = lu.solve(y - free);
  auto unpack = [&](const VectorXd& v) {
    for (std::size_t j = 0; j < imp.dv.size(); ++j) {
      imp.dv[j] = v.segment<3>(3 * static_cast<Eigen::Index>(j));
    }
  };
  unpack(x);
  Schedule sched = schedule(*su.model, p, imp, su.totalSteps, su.firstWindow, nullptr);
  const Realiser realiser(p, T);
  const Vector3d& ea = su.model->burnAxis();
  auto motion = realiser.simulate(sched, ea);
  VectorXd r = residual(*motion, su.nodeTimes, y, m);
  double norm = r.norm();
  for (int it = 0; it < 40; ++it) {
    if (positionPart(r, m) < kPositionTolerance &&
        r.segment<3>(3 * (m + 1)).norm() < kVelocityTolerance) {
      break;
    }
    // Newton step with the impulsive Jacobian, halved while it does not help.
    const VectorXd step = lu.solve(r);
    double scale = 1.0;
    bool improved = false;
    for (int h = 0; h < 6; ++h, scale *= 0.5) {
      const VectorXd trial = x - scale * step;
      unpack(trial);
      Schedule ts = schedule(*su.model, p, imp, su.totalSteps, su.firstWindow, &sched);
      if (ts.lateness > 0.0) {
        continue;
      }
      auto tm = realiser.simulate(ts, ea);
      const VectorXd tr = residual(*tm, su.nodeTimes, y, m);
      if (tr.norm() < norm) {
        x = trial;
        sched = ts;
        motion = tm;
        r = tr;
        norm = tr.norm();
        improved = true;
        break;
      }
    }
    if (!improved) {
      break;
    }
  }
  out.motion = motion;
  out.positionError = positionPart(r, m);
  out.velocityError = r.segment<3>(3 * (m + 1)).norm();
  out.lateness = sched.lateness;
  return out;
}

}  // namespace

std::optional<BurnCapabilities> burnCapabilities(const ThrusterLayout& layout, std::string* why) {
  auto fail = [why](const std::string& reason) -> std::optional<BurnCapabilities> {
    if (why) {
      *why = reason;
    }
    return std::nullopt;
  };
  if (layout.acs()) {
    return fail("the burn-coast method is for layouts without attitude control");
  }
  // The burn axis: the body axis with the largest pure force available in both senses.
  BurnCapabilities best;
  double bestForce = 0.0;
  for (int a = 0; a < 3; ++a) {
    BurnCapabilities c;
    c.burnAxis = a;
    for (int s = 0; s < 2; ++s) {
      const auto [f, fuel] = pureCapacity(layout, wrenchDir(false, a, s == 0 ? -1.0 : 1.0));
      c.maxForce[s] = f;
      c.fuelPerForce[s] = fuel;
    }
    const double f = std::min(c.maxForce[0], c.maxForce[1]);
    if (f <= 0.0) {
      continue;
    }
    // Pure torque about a and about a second axis, in both senses.
    auto torque = [&](int axis, double& maxT, double& fuelT) {
      maxT = std::numeric_limits<double>::infinity();
      fuelT = 0.0;
      for (double sense : {-1.0, 1.0}) {
        const auto [t, fuel] = pureCapacity(layout, wrenchDir(true, axis, sense));
        maxT = std::min(maxT, t);
        fuelT = std::max(fuelT, fuel);
      }
    };
    torque(a, c.maxTorque[0], c.fuelPerTorque[0]);
    if (c.maxTorque[0] <= 0.0) {
      continue;
    }
    double bestSecond = 0.0;
    for (int b = 0; b < 3; ++b) {
      if (b == a) {
        continue;
      }
      double t = 0.0, fuel = 0.0;
      torque(b, t, fuel);
      if (t > bestSecond) {
        bestSecond = t;
        c.slewAxis = b;
        c.maxTorque[1] = t;
        c.fuelPerTorque[1] = fuel;
      }
    }
    if (bestSecond > 0.0 && f > bestForce) {
      bestForce = f;
      best = c;
    }
  }
  if (bestForce <= 0.0) {
    return fail(
        "the layout needs a pure force along one body axis in both senses and pure torques "
        "in both senses about that axis and a second one");
  }
  return best;
}

Plan planBurnCoast(const PlanningProblem& problem, const CrossEntropyOptimizer::Observer& observer,
                   std::stop_token stop) {
  problem.validate();
  std::string why;
  const std::optional<BurnCapabilities> caps = burnCapabilities(problem.layout, &why);
  if (!caps) {
    throw InvalidInput("vehicle.thrusters", problem.layout.name() +
                                                " cannot be planned by any method: it is "
                                                "underactuated and " +
                                                why);
  }
  if (problem.freeHorizon) {
    throw InvalidInput("horizon.free", "the burn-coast planner (" + problem.layout.name() +
                                           ") plans over a fixed horizon: set horizon.free "
                                           "to false and give horizon.duration");
  }
  if (!problem.environment.affine()) {
    throw InvalidInput("environment.model",
                       "the burn-coast planner (" + problem.layout.name() +
                           ") needs a force affine in the state (hcw, gravity or none); the "
                           "polyhedron's field depends on the position: use a layout the "
                           "flatness or inversion maps can plan");
  }
  if (problem.boundary.start.w.norm() > 1e-12) {
    throw InvalidInput("start.angular_velocity",
                       "the burn-coast planner (" + problem.layout.name() +
                           ") starts from rest in attitude: set it to [0, 0, 0]");
  }
  checkStartAndGoal(problem, problem.boundary.start.R);

  const double T0 = problem.generator.horizon;
  const int totalSteps = std::max(1, static_cast<int>(std::lround(T0 / kCommandStep)));
  const double T = totalSteps * kCommandStep;
  const int m = problem.generator.waypoints;
  const double gridStep =
      T / std::max(1.0, std::round(T / std::max(problem.generator.controlStep, kCommandStep)));
  const BurnModel model(problem, *caps);
  const Transition phi(problem.environment.affineGenerator(problem.vehicle.mass), gridStep,
                       static_cast<int>(std::lround(T / gridStep)));
  Setup su;
  su.problem = &problem;
  su.model = &model;
  su.phi = &phi;
  su.totalSteps = totalSteps;
  for (int k = 1; k <= m; ++k) {
    // Nodes on both grids (the optimizer's and the commands').
    su.nodeTimes.push_back(std::round(k * T / (m + 1) / gridStep) * gridStep);
  }
  // The first turn may take up to 60 % of the first leg.
  su.firstWindow =
      static_cast<int>(std::floor(0.6 * (m > 0 ? su.nodeTimes.front() : T) / kCommandStep));

  CrossEntropyProblem ce;
  const Eigen::Vector3d x0 = problem.boundary.start.x;
  const Eigen::Vector3d xg = problem.boundary.goalPosition;
  ce.initialMean.resize(3 * m);
  for (int i = 0; i < m; ++i) {
    ce.initialMean.segment<3>(3 * i) = x0 + (xg - x0) * (i + 1.0) / (m + 1.0);
  }
  const double span = (xg - x0).norm();
  const double sigma =
      problem.positionSpread > 0.0 ? problem.positionSpread : 0.5 * std::max(0.5, span);
  ce.initialCovariance = MatrixXd::Identity(3 * m, 3 * m) * sigma * sigma;
  ce.project = [](VectorXd&, const VectorXd&) {};
  const Setup* sp = &su;
  ce.makeEvaluator = [sp]() -> std::unique_ptr<SampleEvaluator> {
    return std::make_unique<BurnEvaluator>(*sp);
  };
  CrossEntropyOptimizer optimizer(problem.optimizer);
  optimizer.setObserver(observer);
  const CrossEntropyResult result = optimizer.run(ce, stop);

  Plan out;
  out.method = PlanMethod::BurnCoast;
  out.optimizerStatus = result.status;
  out.iterations = result.statistics;
  if (result.bestZ.size() == 0) {
    out.status = result.status == CrossEntropyStatus::Cancelled ? PlanStatus::Cancelled
                                                                : PlanStatus::NoFeasiblePlan;
    return out;
  }
  out.waypoints.resize(3, m);
  for (int i = 0; i < m; ++i) {
    out.waypoints.col(i) = result.bestZ.segment<3>(3 * i);
  }
  const Realisation real = realise(su, out.waypoints);
  if (!real.motion) {
    out.status = PlanStatus::NoFeasiblePlan;
    return out;
  }
  const BurnMotion& bm = *real.motion;
  out.timeline = real.motion;

  // The sampled trajectory at the control step, and exact metrics from the intervals.
  const double h = gridStep;
  const int K = static_cast<int>(std::lround(T / h));
  const int nAct = problem.layout.actuatorCount();
  out.trajectory.points.resize(static_cast<std::size_t>(K) + 1);
  out.trajectory.commands.setZero(nAct, K + 1);
  out.trajectory.allocationOk.assign(static_cast<std::size_t>(K) + 1, 1);
  for (int k = 0; k <= K; ++k) {
    const double t = k * h;
    out.trajectory.points[static_cast<std::size_t>(k)] = bm.at(t);
    const int i = static_cast<int>(std::lround(t / kCommandStep));
    if (i < bm.intervals()) {
      out.trajectory.commands.col(k) = bm.commands_.col(i);
    }
  }
  Metrics& mt = out.metrics;
  mt.duration = T;
  const auto& thr = problem.layout.thrusters();
  for (int i = 0; i < bm.intervals(); ++i) {
    const Wrench& w = bm.wrench_[static_cast<std::size_t>(i)];
    mt.deltaV += w.force.norm() / problem.vehicle.mass * kCommandStep;
    mt.angularMomentumChange += w.torque.norm() * kCommandStep;
    mt.fuel += bm.commands_.col(i).sum() * kCommandStep;
    mt.peakTorque = std::max(mt.peakTorque, w.torque.cwiseAbs().maxCoeff());
    bool bad = false;
    for (std::size_t j = 0; j < thr.size(); ++j) {
      const double u = bm.commands_(static_cast<Eigen::Index>(j), i);
      mt.peakThrust = std::max(mt.peakThrust, u);
      if (u > 1e-9 * thr[j].maxThrust && u < thr[j].minThrust * (1.0 - 1e-9)) {
        bad = true;  // below a valve's minimum thrust (the box allocation ignores it)
      }
    }
    mt.thrustViolations += bad ? 1 : 0;
  }
  // The realised motion with its real attitude, by the one scorer (constraints.hpp).
  const ConstraintScorer scorer(problem);
  SampledTrajectory fine;
  fine.points.resize(bm.states_.size());
  ConstraintTally tally;
  for (std::size_t i = 0; i < bm.states_.size(); ++i) {
    const State& s = bm.states_[i];
    fine.points[i].t = static_cast<double>(i) * kCommandStep;
    fine.points[i].state = s;
    mt.peakRate = std::max(mt.peakRate, s.w.norm());
    mt.peakSpeed = std::max(mt.peakSpeed, s.v.norm());
    mt.rateViolations += s.w.norm() > scorer.maxRate() * (1.0 + 1e-9) ? 1 : 0;
    scorer.add(s, tally);
  }
  const auto n = static_cast<double>(fine.points.size());
  double violation = ConstraintScorer::violation(mt, n) + ConstraintScorer::violation(tally, n);
  if (problem.collision) {
    const int hits =
        scorer.collisions(fine, scorer.sweepAcceleration(fine.points.front().state, mt.peakSpeed));
    violation += ConstraintScorer::collisionViolation(hits, n);
    for (const TrajectoryPoint& p : out.trajectory.points) {
      out.minClearance =
          std::min(out.minClearance, problem.collision->clearance(p.state.R, p.state.x));
    }
  }
  if (real.positionError > kPositionTolerance || real.velocityError > kVelocityTolerance) {
    violation += 1.0 + real.positionError + real.velocityError;
  }
  violation += real.lateness / T;
  out.violation = violation;
  out.cost = problem.cost == CostModel::TimeFuel ? T + problem.lambda * mt.fuel : mt.fuel;
  if (result.status == CrossEntropyStatus::Cancelled) {
    out.status = PlanStatus::Cancelled;
  } else {
    out.status = violation <= 0.0 ? PlanStatus::Planned : PlanStatus::NoFeasiblePlan;
  }
  return out;
}

}  // namespace cubeplan::planner
