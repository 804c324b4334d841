#include "testbed/receding_horizon.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <numbers>
#include <random>
#include <stdexcept>
#include <thread>

#include "planner/errors.hpp"
#include "scene/problem.hpp"

namespace cubeplan::testbed {

using planner::InvalidInput;
using planner::requirePositive;

namespace {

using Clock = std::chrono::steady_clock;

double wrapAngle(double a) {
  return std::remainder(a, 2.0 * std::numbers::pi);
}

// Requests a stop of `source` at `deadline` unless destroyed first.
class DeadlineTimer {
 public:
  DeadlineTimer(std::stop_source source, Clock::time_point deadline)
      : thread_([source, deadline, this](std::stop_token done) mutable {
          std::unique_lock lock(mutex_);
          if (!cv_.wait_until(lock, done, deadline, [] { return false; }) &&
              !done.stop_requested()) {
            source.request_stop();
          }
        }) {}

 private:
  std::mutex mutex_;
  std::condition_variable_any cv_;
  std::jthread thread_;  // last: joined first on destruction
};

}  // namespace

void RecedingHorizonSettings::validate() const {
  requirePositive(period, "testbed.period");
  if (samples < 2) {
    throw InvalidInput("testbed.samples", "must be at least 2");
  }
  if (iterations < 1) {
    throw InvalidInput("testbed.iterations", "must be at least 1");
  }
  requirePositive(deadline, "testbed.deadline");
  requirePositive(minimumHorizon, "testbed.minimum_horizon");
  requirePositive(controlStep, "testbed.control_step");
  requirePositive(positionSigma, "testbed.position_sigma");
  requirePositive(angleSigma, "testbed.angle_sigma");
}

planner::State engineState(const PuckState& s, double z) {
  planner::State e;
  e.R = planner::rotationZ(s.theta);
  e.x = Eigen::Vector3d(s.x, s.y, z);
  e.v = Eigen::Vector3d(s.vx, s.vy, 0.0);
  e.w = Eigen::Vector3d(0.0, 0.0, s.omega);
  return e;
}

// ---------------------------------------------------------------------------------------
// RecedingHorizonPlanner

RecedingHorizonPlanner::RecedingHorizonPlanner(planner::PlanningProblem problem,
                                               RecedingHorizonSettings settings)
    : problem_(std::move(problem)), settings_(settings) {
  settings_.validate();
  modulator_ = MinimumThrustModulator::forLayout(problem_.layout, settings_.period);
  problem_.planar = true;
  openLoop_ = planner::plan(problem_);
  if (openLoop_.status != planner::PlanStatus::Planned || !openLoop_.timeline) {
    throw NoFeasiblePlan("the open-loop plan from the measured start is not feasible (" +
                         std::string(planner::toString(openLoop_.status)) + ")");
  }
  current_ = openLoop_.timeline;
  currentStart_ = 0.0;
}

std::vector<double> RecedingHorizonPlanner::commandAt(double t) const {
  const double local = t - currentStart_;
  const double T = current_->duration();
  planner::Wrench w;
  if (local + settings_.period <= T) {
    w = current_->meanWrench(local, local + settings_.period);
  } else if (local < T) {
    // The plan ends within the period: its mean until the end, then nothing (the next
    // cycle re-plans).
    w = current_->meanWrench(local, T);
    const double f = (T - local) / settings_.period;
    w.force *= f;
    w.torque *= f;
  }
  planner::ThrusterLayout::WrenchVector v;
  v << w.torque, w.force;
  Eigen::VectorXd u(current_->layout().actuatorCount());
  current_->layout().allocateInto(v, u);
  return std::vector<double>(u.data(), u.data() + u.size());
}

std::vector<double> RecedingHorizonPlanner::cycle(double t, const planner::State& estimate,
                                                  CycleReport* report) {
  const auto started = Clock::now();
  const double T0 = problem_.generator.horizon;
  const double remaining = std::max(T0 - t, settings_.minimumHorizon);
  planner::PlanningProblem p = problem_;
  p.boundary.start = estimate;
  if (t + remaining > T0) {  // final approach: the goal moves on at the goal velocity
    p.boundary.goalPosition += (t + remaining - T0) * p.boundary.goalVelocity;
  }
  p.generator.horizon = remaining;
  p.generator.controlStep = std::min(settings_.controlStep, remaining);
  p.optimizer.samples = settings_.samples;
  p.optimizer.maxIterations = settings_.iterations;
  p.optimizer.threads = 1;
  p.optimizer.klTolerance = 0.0;  // use the whole budget
  p.optimizer.minElite = std::min(p.optimizer.minElite, p.optimizer.eliteSize());
  p.optimizer.components = 1;
  p.optimizer.seed = problem_.optimizer.seed + 0x9E3779B97F4A7C15ULL * (++cycles_);
  planner::PlanarWarmStart warm;
  warm.mean = planner::shiftedWaypoints(*current_, t - currentStart_, remaining,
                                        p.generator.waypoints, planner::yawOf(estimate.R));
  warm.positionSigma = settings_.positionSigma;
  warm.angleSigma = settings_.angleSigma;

  bool feasible = false;
  try {
    std::stop_source stop;
    std::optional<DeadlineTimer> timer;
    if (!settings_.lockStep) {
      timer.emplace(stop, started + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(settings_.deadline)));
    }
    planner::Plan plan = planner::planPlanar(p, {}, stop.get_token(), &warm);
    timer.reset();
    if (plan.timeline && plan.violation <= 0.0) {
      current_ = plan.timeline;
      currentStart_ = t;
      feasible = true;
    }
  } catch (const InvalidInput&) {
    // An estimate the planner rejects (e.g. within the clearance of an obstacle): keep the
    // plan in force.
  }
  if (report != nullptr) {
    report->t = t;
    report->feasible = feasible;
    report->replanSeconds = std::chrono::duration<double>(Clock::now() - started).count();
  }
  const std::vector<double> u = commandAt(t);
  return modulator_.next(u);
}

// ---------------------------------------------------------------------------------------
// PlanarEstimator

PlanarEstimator::PlanarEstimator(const PuckConfig& model, double positionSigma, double angleSigma,
                                 double accelerationSigma, double angularSigma)
    : model_(model) {
  model_.validate();
  sigmaZ_[0] = sigmaZ_[1] = std::max(positionSigma, 1e-6);
  sigmaZ_[2] = std::max(angleSigma, 1e-6);
  sigmaA_[0] = sigmaA_[1] = accelerationSigma;
  sigmaA_[2] = angularSigma;
  fans_.assign(model_.fans.size(), 0.0);
}

void PlanarEstimator::reset(const PoseSample& z) {
  x_ = PuckState{z.x, z.y, z.theta, 0.0, 0.0, 0.0};
  std::fill(fans_.begin(), fans_.end(), 0.0);
  for (int k = 0; k < 3; ++k) {
    P_[k] << sigmaZ_[k] * sigmaZ_[k], 0.0, 0.0, 1e-6;  // at rest, to ±1 mm/s
  }
}

void PlanarEstimator::predict(double dt, std::span<const double> command) {
  // Fan setpoints as the simulator forms them (clamp, quantum, minimum; no noise).
  std::vector<double> s(fans_.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Fan& f = model_.fans[i];
    double v = std::clamp(i < command.size() ? command[i] : 0.0, 0.0, f.maxThrust);
    if (model_.quantum > 0.0) {
      v = std::round(v / model_.quantum) * model_.quantum;
    }
    s[i] = v < f.minThrust ? 0.0 : v;
  }
  // Mean state propagation in 5 ms steps (exact lag, midpoint rigid body).
  const int n = std::max(1, static_cast<int>(std::ceil(dt / 0.005 - 1e-9)));
  const double h = dt / n;
  const double decay = model_.fanTimeConstant > 0.0 ? std::exp(-h / model_.fanTimeConstant) : 0.0;
  for (int k = 0; k < n; ++k) {
    Eigen::Vector2d fb = Eigen::Vector2d::Zero();
    double tau = 0.0;
    for (std::size_t i = 0; i < fans_.size(); ++i) {
      const double before = fans_[i];
      fans_[i] = s[i] + (before - s[i]) * decay;
      const double u = 0.5 * (before + fans_[i]);
      const Fan& f = model_.fans[i];
      fb += u * f.direction;
      tau += u * (f.position.x() * f.direction.y() - f.position.y() * f.direction.x());
    }
    const double th = x_.theta + 0.5 * h * x_.omega;
    const double c = std::cos(th), sn = std::sin(th);
    const Eigen::Vector2d v(x_.vx, x_.vy);
    const Eigen::Vector2d a =
        Eigen::Vector2d(c * fb.x() - sn * fb.y(), sn * fb.x() + c * fb.y()) / model_.mass +
        model_.tilt - model_.viscousFriction * v;
    const double alpha = tau / model_.inertia - model_.rotationalFriction * x_.omega;
    x_.x += h * x_.vx + 0.5 * h * h * a.x();
    x_.y += h * x_.vy + 0.5 * h * h * a.y();
    x_.theta += h * x_.omega + 0.5 * h * h * alpha;
    x_.vx += h * a.x();
    x_.vy += h * a.y();
    x_.omega += h * alpha;
  }
  Eigen::Matrix2d F;
  F << 1.0, dt, 0.0, 1.0;
  for (int k = 0; k < 3; ++k) {
    const double q = sigmaA_[k] * sigmaA_[k];
    Eigen::Matrix2d Q;
    Q << dt * dt * dt / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt;
    P_[k] = F * P_[k] * F.transpose() + q * Q;
  }
}

void PlanarEstimator::update(const PoseSample& z) {
  const double innovation[3] = {z.x - x_.x, z.y - x_.y, wrapAngle(z.theta - x_.theta)};
  double* pos[3] = {&x_.x, &x_.y, &x_.theta};
  double* vel[3] = {&x_.vx, &x_.vy, &x_.omega};
  for (int k = 0; k < 3; ++k) {
    const double S = P_[k](0, 0) + sigmaZ_[k] * sigmaZ_[k];
    const Eigen::Vector2d K = P_[k].col(0) / S;
    *pos[k] += K[0] * innovation[k];
    *vel[k] += K[1] * innovation[k];
    Eigen::Matrix2d I_KH = Eigen::Matrix2d::Identity();
    I_KH.col(0) -= K;
    P_[k] = I_KH * P_[k];
  }
}

// ---------------------------------------------------------------------------------------
// Closed loop

ClosedLoopResult runClosedLoop(const scene::Scenario& scenario, const ClosedLoopOptions& o) {
  if (!scenario.airTable) {
    throw InvalidInput("air_table", "the scenario has no air table (testbed run needs one)");
  }
  o.settings.validate();
  planner::requireNonNegative(o.offsetPosition, "--offset-pos");
  planner::requireNonNegative(o.offsetDegrees, "--offset-deg");
  scene::Scenario s = scenario;
  // The seeded start offsets (uniform, our own mapping of the raw bits).
  std::mt19937_64 rng(o.seed);
  auto uniform = [&rng] {
    return 2.0 * ((static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53) - 1.0;
  };
  const double dx = o.offsetPosition * uniform();
  const double dy = o.offsetPosition * uniform();
  const double dth = o.offsetDegrees * std::numbers::pi / 180.0 * uniform();
  PuckState start;
  start.x = s.start.x.x() + dx;
  start.y = s.start.x.y() + dy;
  start.theta = planner::yawOf(s.start.R) + dth;
  const double z = s.start.x.z();

  scene::ScenarioProblem sp = scene::makePlanningProblem(s);
  const planner::PlanarWorld& world = *sp.planarWorld;
  PuckConfig config = puckConfigFor(s.vehicle.body, sp.problem.layout);
  config.viscousFriction = s.environment.viscousFriction;
  config.tilt = s.environment.tilt.head<2>();
  config.thrustNoise = o.thrustNoise;
  config.positionNoise = o.positionNoise;
  config.attitudeNoise = o.attitudeNoise;
  config.seed = o.seed;
  PuckSimulator sim(config, start);
  if (world.wallClearance({start.x, start.y}) < 0.0) {
    throw InvalidInput("--offset-pos", "the offset start leaves the table");
  }
  for (std::size_t i = 0; i < world.shapes().size(); ++i) {
    if (world.shapeClearance(i, {start.x, start.y}) < 0.0) {
      throw InvalidInput("--offset-pos", "the offset start overlaps " + world.shapes()[i].name);
    }
  }

  PuckConfig modelConfig = config;
  modelConfig.thrustNoise = 0.0;
  PlanarEstimator estimator(modelConfig, o.positionNoise, o.attitudeNoise);
  estimator.reset(sim.measurePose());

  // The open-loop plan from the measured start (the estimate), with the scenario's settings
  // on one thread.
  planner::PlanningProblem problem = sp.problem;
  problem.boundary.start = engineState(estimator.state(), z);
  problem.optimizer.threads = 1;
  RecedingHorizonPlanner planner(problem, o.settings);

  ClosedLoopResult r;
  for (const auto& t : sp.problem.layout.thrusters()) {
    r.fanNames.push_back(t.name);
  }
  r.openLoopDeltaV = planner.openLoopPlan().metrics.deltaV;
  const double T = problem.generator.horizon;
  const double end =
      T + (world.dockIndex() >= 0 ? 2.0 * o.settings.minimumHorizon + 30.0 : o.settleTime);
  const double period = o.settings.period;
  const Eigen::Vector2d goal = s.goal.position.head<2>();
  const double goalTheta = planner::yawOf(
      sp.problem.goalAttitudeFree ? sp.problem.boundary.start.R : sp.problem.boundary.goalAttitude);
  auto record = [&] {
    TelemetryRow row;
    row.t = sim.time();
    row.state = sim.state();
    row.thrusts.assign(sim.appliedThrusts().begin(), sim.appliedThrusts().end());
    r.telemetry.push_back(std::move(row));
  };
  std::vector<char> touching(world.shapes().size() + 1, 0);  // last: the walls
  int feasible = 0;
  const int checks = 10;  // contact checks per period (5 ms)
  auto forceNorm = [&] {
    Eigen::Vector2d f = Eigen::Vector2d::Zero();
    for (std::size_t i = 0; i < config.fans.size(); ++i) {
      f += sim.appliedThrusts()[i] * config.fans[i].direction;
    }
    return f.norm() / config.mass;
  };
  while (sim.time() < end - 1e-9 && !r.docked) {
    const double t = sim.time();
    if (r.cycles > 0) {
      estimator.update(sim.measurePose());
    }
    CycleReport rep;
    const std::vector<double> u = planner.cycle(t, engineState(estimator.state(), z), &rep);
    ++r.cycles;
    feasible += rep.feasible ? 1 : 0;
    r.replanSeconds.push_back(rep.replanSeconds);
    sim.setCommand(u);
    record();
    for (int k = 0; k < checks && !r.docked; ++k) {
      const double a0 = forceNorm();
      sim.step(period / checks);
      r.deltaV += 0.5 * (a0 + forceNorm()) * period / checks;
      const Eigen::Vector2d p(sim.state().x, sim.state().y);
      for (std::size_t i = 0; i <= world.shapes().size(); ++i) {
        const bool wall = i == world.shapes().size();
        const double c = wall ? world.wallClearance(p) : world.shapeClearance(i, p);
        if (!wall && static_cast<int>(i) == world.dockIndex()) {
          if (c <= 0.0) {
            r.docked = true;
          }
          continue;
        }
        if (c < 0.0 && !touching[i]) {
          ++r.collisions;
        }
        touching[i] = c < 0.0 ? 1 : 0;
      }
    }
    estimator.predict(period, u);
  }
  record();
  const PuckState& f = sim.state();
  r.finalPositionError = (Eigen::Vector2d(f.x, f.y) - goal).norm();
  r.finalAttitudeError = std::abs(wrapAngle(f.theta - goalTheta));
  r.contactSpeed = std::hypot(f.vx, f.vy);
  r.feasibleFraction = r.cycles > 0 ? static_cast<double>(feasible) / r.cycles : 0.0;
  return r;
}

std::string telemetryCsv(const ClosedLoopResult& r) {
  std::string out = "t,x,y,theta,vx,vy,omega";
  for (const std::string& n : r.fanNames) {
    out += ',' + n;
  }
  out += '\n';
  char buf[64];
  for (const TelemetryRow& row : r.telemetry) {
    const double v[7] = {row.t,        row.state.x,  row.state.y,    row.state.theta,
                         row.state.vx, row.state.vy, row.state.omega};
    for (int i = 0; i < 7; ++i) {
      std::snprintf(buf, sizeof buf, i == 0 ? "%.17g" : ",%.17g", v[i]);
      out += buf;
    }
    for (const double u : row.thrusts) {
      std::snprintf(buf, sizeof buf, ",%.17g", u);
      out += buf;
    }
    out += '\n';
  }
  return out;
}

std::string summaryJson(const ClosedLoopResult& r) {
  std::vector<double> ms = r.replanSeconds;
  for (double& v : ms) {
    v *= 1e3;
  }
  std::sort(ms.begin(), ms.end());
  auto quantile = [&ms](double q) {
    if (ms.empty()) {
      return 0.0;
    }
    const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(ms.size())) - 1.0);
    return ms[std::min(k, ms.size() - 1)];
  };
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "{\n  \"final_position_error_m\": %.9g,\n  \"final_attitude_error_deg\": %.9g,\n"
                "  \"contact_speed_mps\": %.9g,\n  \"collisions\": %d,\n  \"cycles\": %d,\n"
                "  \"feasible_fraction\": %.9g,\n  \"replan_ms_p50\": %.6g,\n"
                "  \"replan_ms_p99\": %.6g,\n  \"replan_ms_max\": %.6g,\n  \"docked\": %s,\n"
                "  \"delta_v_mps\": %.9g,\n  \"open_loop_delta_v_mps\": %.9g\n}\n",
                r.finalPositionError, r.finalAttitudeError * 180.0 / std::numbers::pi,
                r.contactSpeed, r.collisions, r.cycles, r.feasibleFraction, quantile(0.5),
                quantile(0.99), ms.empty() ? 0.0 : ms.back(), r.docked ? "true" : "false", r.deltaV,
                r.openLoopDeltaV);
  return buf;
}

}  // namespace cubeplan::testbed
