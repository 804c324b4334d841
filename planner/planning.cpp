#include "planner/planning.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <numbers>
#include <numeric>
#include <optional>
#include <string>

#include "planner/attitude_phases.hpp"
#include "planner/burn_plan.hpp"
#include "planner/constraints.hpp"
#include "planner/errors.hpp"
#include "planner/geometric_seed.hpp"
#include "planner/local_descent.hpp"
#include "planner/planar.hpp"
#include "planner/so3.hpp"
#include "planner/spline.hpp"

namespace cubeplan::planner {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

// Free horizon: cross-entropy stages (each followed by a line search over T), and the
// stride between their seeds (any values are valid seeds; the stride is 2⁶⁴/φ).
constexpr int kHorizonStages = 3;
constexpr std::uint64_t kSeedStride = 0x9E3779B97F4A7C15ULL;
// Seeding: each seeded component's covariance is the broad one scaled by this (σ / 10).
constexpr double kSeedCovarianceScale = 1e-2;
// Detour components of p_0: directions and magnitudes (σ/2 … 2σ) of the bends tried around
// the start–goal line, how many of the best bends become components (each with the seeded
// covariance, Σ0 · kSeedCovarianceScale), and their share of p_0's weight.
constexpr int kDetourDirections = 8;
constexpr int kDetourMagnitudes = 13;
constexpr int kDetourComponents = 8;
constexpr double kDetourWeight = 0.8;
// Fitting the spline to a timed path: points per segment of the least-squares fit.
constexpr int kFitPointsPerSegment = 16;

// The pieces of one sampled plan: start slew, thrust phase, end slew (the slews empty
// for layouts without attitude phases). Each piece includes both of its ends.
struct PlanPieces {
  std::array<const SampledTrajectory*, 3> pieces{};
  int count = 0;
  int pointCount() const {
    int n = 0;
    for (int i = 0; i < count; ++i) {
      n += static_cast<int>(pieces[static_cast<std::size_t>(i)]->points.size());
    }
    return n;
  }
};

Metrics piecewiseMetrics(const TrajectoryGenerator& gen, const PlanPieces& pp) {
  Metrics total;
  for (int i = 0; i < pp.count; ++i) {
    accumulate(total, computeMetrics(gen, *pp.pieces[static_cast<std::size_t>(i)]));
  }
  return total;
}

// Screening (docs/engine.md, Planning): screen() evaluates a sample on every
// kScreenStride-th control sample of each piece (and its last one), with a collision test
// at every kScreenCollisionStride-th of those poses but not the swept check. Those samples
// are a subset of the full grid with the same values, so a bound broken there is broken on
// the full grid, and so is the collision test: in the thrust phase (at even indices of its
// grid) it is the swept check's own test of that sample (ConstraintScorer::sampleCollides,
// with the screened peak speed's a_max, at most the full plan's); elsewhere the pose
// within the clearance of an obstacle (the exact query, not grown). A sample broken there
// is infeasible, and its screened violation (the fractions and worst excesses over the
// screened samples) ranks it among the infeasible ones. A sample that passes the screen
// is provisional, with the screened cost; the optimizer calls evaluate() (the full grid
// with the swept check) for those that can still enter the elite. Feasibility and the
// cost of every feasible sample are those of the full evaluation. (Stride 16 ranks as
// well as stride 8 since the detour bends are timed, with 20 % fewer instructions;
// docs/engine.md gives the numbers.)
constexpr int kScreenStride = 16;
// The swept check tests each pair of samples [k, k + 1] (k even) first, at k.
static_assert(kCollisionBlock == 2 && kScreenStride % 2 == 0,
              "screened samples must be where the swept check's blocks are tested");
// Every this many screened poses get the collision test (every 32nd control sample).
constexpr std::size_t kScreenCollisionStride = 2;

class WaypointEvaluator final : public SampleEvaluator {
 public:
  WaypointEvaluator(const PlanningProblem& p, const WaypointChart& chart,
                    const TrajectoryGenerator& g, const AttitudePhases& phases)
      : problem_(p), chart_(chart), gen_(g), phases_(phases), scorer_(p) {}

  Evaluation screen(const Eigen::VectorXd& z) override {
    chart_.decode(z, positions_, attitudes_);
    gen_.generate(positions_, attitudes_, motion_, traj_, kScreenStride);
    const PlanPieces coarse = pieces(kScreenStride);
    const Metrics metrics = piecewiseMetrics(gen_, coarse);
    Evaluation e = score(problem_, gen_, coarse, metrics, scorer_, false);
    // A screened pose that fails its collision test is a collision of the full plan too:
    // infeasible without the full evaluation, with the fraction of tested poses in contact
    // plus 1 as its estimate. Tested also when another bound is broken, so that among
    // infeasible samples a colliding one ranks after one that only breaks a bound: the
    // optimizer's fallback then leads away from the obstacles, not through them
    // (count-only bounds such as the allocation tie at a fraction of the points, and the
    // cheaper path through an obstacle used to win the tie; seeds 1–100 of the real-time
    // setting: 1 run without a plan instead of 4).
    if (problem_.collision) {
      const double clearance = problem_.constraints.clearance;
      screenSweepAcceleration_ =
          scorer_.sweepAcceleration(coarse.pieces[0]->points.front().state, metrics.peakSpeed);
      const double aMax = screenSweepAcceleration_;
      const double halfStep = 0.5 * gen_.options().controlStep;
      int hits = 0, tested = 0;
      for (int i = 0; i < coarse.count; ++i) {
        const SampledTrajectory* piece = coarse.pieces[static_cast<std::size_t>(i)];
        const auto& points = piece->points;
        for (std::size_t k = 0; k < points.size(); k += kScreenCollisionStride) {
          const TrajectoryPoint& pt = points[k];
          if (pt.singular) {
            continue;  // the attitude there is a stand-in (and the sample infeasible anyway)
          }
          ++tested;
          // The thrust phase's last sample, at T, may be closer than h to the one before.
          const bool swept = piece == &traj_ && k + 1 < points.size();
          const bool hit = swept
                               ? scorer_.sampleCollides(pt, halfStep, aMax)
                               : problem_.collision->intersects(pt.state.R, pt.state.x, clearance);
          hits += hit ? 1 : 0;
        }
      }
      if (hits > 0) {  // hits > 0 implies tested > 0
        e.violation += ConstraintScorer::collisionViolation(hits, tested);
        return e;
      }
    }
    if (e.violation > 0.0) {
      return e;
    }
    e.provisional = true;
    return e;
  }

  Evaluation evaluate(const Eigen::VectorXd& z) override {
    chart_.decode(z, positions_, attitudes_);
    gen_.generate(positions_, attitudes_, motion_, traj_);
    const PlanPieces pp = pieces();
    const Metrics m = piecewiseMetrics(gen_, pp);
    return score(problem_, gen_, pp, m, scorer_, true);
  }

  // Samples the phases of the motion just generated into traj_ and lists the pieces.
  PlanPieces pieces(int stride = 1) {
    PlanPieces pp;
    if (!phases_.active()) {
      pp.pieces[0] = &traj_;
      pp.count = 1;
      return pp;
    }
    phases_.fit(traj_.points.front(), traj_.points.back(), curves_);
    phases_.sampleStart(curves_, start_, stride);
    phases_.sampleEnd(curves_, end_, stride);
    pp.pieces = {&start_, &traj_, &end_};
    pp.count = 3;
    return pp;
  }

  const Motion& motion() const { return motion_; }
  /// The sweep's a_max of the sample screened last (with obstacles): its screened peak
  /// speed's, as its collision test used it.
  double screenSweepAcceleration() const { return screenSweepAcceleration_; }
  const PhaseCurves& curves() const { return curves_; }
  const SampledTrajectory& thrustPhase() const { return traj_; }

  static Evaluation score(const PlanningProblem& problem, const TrajectoryGenerator& gen,
                          const PlanPieces& pieces, const Metrics& m,
                          const ConstraintScorer& scorer, bool collisions) {
    const auto n = static_cast<double>(pieces.pointCount());
    // Violation (constraints.hpp): the fraction of samples breaking each constraint plus
    // how far the worst one goes, so that the optimizer's fallback can rank infeasible
    // samples.
    double violation = ConstraintScorer::violation(m, n);
    ConstraintTally tally;
    for (int i = 0; i < pieces.count; ++i) {
      scorer.addAll(pieces.pieces[static_cast<std::size_t>(i)]->points, tally);
    }
    violation += ConstraintScorer::violation(tally, n);
    // Collision checks are the expensive part: only for samples that pass the rest.
    if (collisions && violation <= 0.0 && problem.collision) {
      const double aMax =
          scorer.sweepAcceleration(pieces.pieces[0]->points.front().state, m.peakSpeed);
      int hits = 0;
      for (int i = 0; i < pieces.count; ++i) {
        hits += scorer.collisions(*pieces.pieces[static_cast<std::size_t>(i)], aMax);
      }
      violation += ConstraintScorer::collisionViolation(hits, n);
    }
    Evaluation e;
    e.violation = violation;
    switch (problem.cost) {
      case CostModel::ThrustTorque: {
        double sum = 0.0;
        const int nThr = static_cast<int>(gen.layout().thrusters().size());
        const bool acs = gen.layout().acs().has_value();
        for (int i = 0; i < pieces.count; ++i) {
          const SampledTrajectory& traj = *pieces.pieces[static_cast<std::size_t>(i)];
          auto integrand = [&](int k) {
            double v = traj.commands.col(k).head(nThr).sum();
            if (acs) {
              v += traj.commands.col(k).tail(3).norm();
            }
            return v;
          };
          double previous = traj.points.empty() ? 0.0 : integrand(0);
          for (std::size_t k = 1; k < traj.points.size(); ++k) {
            const double current = integrand(static_cast<int>(k));
            sum += 0.5 * (traj.points[k].t - traj.points[k - 1].t) * (current + previous);
            previous = current;
          }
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
  const PlanningProblem& problem_;
  const WaypointChart& chart_;
  const TrajectoryGenerator& gen_;
  const AttitudePhases& phases_;
  ConstraintScorer scorer_;
  Eigen::Matrix3Xd positions_;
  std::vector<Matrix3d> attitudes_;
  Motion motion_;
  SampledTrajectory traj_;
  PhaseCurves curves_;
  SampledTrajectory start_, end_;
  double screenSweepAcceleration_ = 0.0;
};

// The local descent's view of a waypoint sample (local_descent.hpp): its screen and full
// evaluation, and as the margin the swept check's test of each control sample of the
// thrust phase (ConstraintScorer::sampleMargin, half a control step of sweep), with the
// a_max its screen used. The least margin is searched on the screened samples and, between
// the screened samples next to it, on every control sample (the end slews are left to the
// full evaluation).
class WaypointDescent final : public DescentEvaluator {
 public:
  WaypointDescent(const PlanningProblem& p, const WaypointChart& chart,
                  const TrajectoryGenerator& g, const AttitudePhases& phases)
      : problem_(p),
        evaluator_(p, chart, g, phases),
        scorer_(p),
        halfStep_(0.5 * g.options().controlStep) {}

  Evaluation screen(const Eigen::VectorXd& z) override { return evaluator_.screen(z); }
  Evaluation evaluate(const Eigen::VectorXd& z) override { return evaluator_.evaluate(z); }

  double criticalMargins(double band, std::vector<double>& keys,
                         std::vector<double>& margins) override {
    keys.clear();
    margins.clear();
    if (!problem_.collision) {
      return std::numeric_limits<double>::infinity();
    }
    const auto& pts = evaluator_.thrustPhase().points;
    coarse_.resize(pts.size());
    for (std::size_t q = 0; q < pts.size(); ++q) {
      coarse_[q] = margin(pts[q]);
    }
    const double least = *std::min_element(coarse_.begin(), coarse_.end());
    times_.clear();
    values_.clear();
    const double h = 2.0 * halfStep_;
    for (std::size_t q = 0; q < pts.size(); ++q) {
      times_.push_back(pts[q].t);
      values_.push_back(coarse_[q]);
      if (q + 1 < pts.size() && std::min(coarse_[q], coarse_[q + 1]) < least + band) {
        for (double t = pts[q].t + h; t < pts[q + 1].t - 0.5 * h; t += h) {
          times_.push_back(t);
          values_.push_back(margin(evaluator_.motion().at(t)));
        }
      }
    }
    const double fineLeast = *std::min_element(values_.begin(), values_.end());
    for (std::size_t q = 0; q < values_.size(); ++q) {
      const bool minimum = (q == 0 || values_[q] <= values_[q - 1]) &&
                           (q + 1 == values_.size() || values_[q] <= values_[q + 1]);
      if (minimum && values_[q] < fineLeast + band) {
        keys.push_back(times_[q]);
        margins.push_back(values_[q]);
      }
    }
    return fineLeast;
  }

  void marginsAt(const std::vector<double>& keys, std::vector<double>& margins) override {
    margins.resize(keys.size());
    for (std::size_t q = 0; q < keys.size(); ++q) {
      margins[q] = margin(evaluator_.motion().at(keys[q]));
    }
  }

 private:
  // Margins above this are not told apart (m).
  static constexpr double kMarginCap = 0.1;

  double margin(const TrajectoryPoint& p) const {
    return scorer_.sampleMargin(p, halfStep_, evaluator_.screenSweepAcceleration(), kMarginCap);
  }

  const PlanningProblem& problem_;
  WaypointEvaluator evaluator_;
  ConstraintScorer scorer_;
  double halfStep_;
  std::vector<double> coarse_, times_, values_;
};

// Appends `piece` to `out` with its times shifted by `offset`, without its last point
// when `dropLast` (the next piece starts there with the control that holds from then).
void appendPiece(SampledTrajectory& out, const SampledTrajectory& piece, double offset,
                 bool dropLast) {
  const auto n = static_cast<Eigen::Index>(piece.points.size()) - (dropLast ? 1 : 0);
  const Eigen::Index before = out.commands.cols();
  Eigen::MatrixXd commands(piece.commands.rows(), before + n);
  if (before > 0) {
    commands.leftCols(before) = out.commands;
  }
  commands.rightCols(n) = piece.commands.leftCols(n);
  out.commands = std::move(commands);
  for (Eigen::Index k = 0; k < n; ++k) {
    TrajectoryPoint p = piece.points[static_cast<std::size_t>(k)];
    p.t += offset;
    out.points.push_back(p);
    out.allocationOk.push_back(piece.allocationOk[static_cast<std::size_t>(k)]);
  }
  out.singular = out.singular || piece.singular;
}

// Line search over the horizon grid for fixed waypoints: `evaluate(T)` scores them over
// horizon T. Starts from the grid index `index` whose evaluation is `best`; returns the
// index of the best-ranking horizon found (`best` updated), changing only for a strictly
// better one. Every grid horizon when there are at most 64, else 33 evenly spaced ones
// and a golden-section search between the neighbours of the best of them (≈ 50
// evaluations). Deterministic; returns early when `stop` is triggered.
long searchHorizon(const HorizonGrid& grid, const std::function<Evaluation(double)>& evaluate,
                   long index, Evaluation& best, const std::stop_token& stop) {
  long bestIndex = index;
  auto probe = [&](long i) {
    const Evaluation e = evaluate(grid.at(i));
    if (ranksBefore(e, best)) {
      best = e;
      bestIndex = i;
    }
    return e;
  };
  auto scan = [&](long from, long to) {
    for (long i = from; i <= to && !stop.stop_requested(); ++i) {
      if (i != index) {
        probe(i);
      }
    }
  };
  const long n = grid.size();
  if (n <= 64) {
    scan(0, n - 1);
    return bestIndex;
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
  long lo = std::max(0L, bestIndex - spacing), hi = std::min(n - 1, bestIndex + spacing);
  const double r = 0.5 * (std::sqrt(5.0) - 1.0);
  while (hi - lo > 2 && !stop.stop_requested()) {
    const double span = static_cast<double>(hi - lo);
    const long a = lo + std::max(1L, std::lround((1.0 - r) * span));
    const long b = std::max(a + 1, lo + std::lround(r * span));  // lo < a < b ≤ hi
    const Evaluation ea = probe(a);
    const Evaluation eb = probe(b);
    if (ranksBefore(ea, eb)) {
      hi = b - 1;
    } else {
      lo = a + 1;
    }
  }
  scan(lo, hi);
  return bestIndex;
}

// Seeding (docs/engine.md, Planning): the seed of the p-th geometric path (SplitMix64 of
// the optimizer's seed and p, so paths differ from each other and from the optimizer's
// own stream).
std::uint64_t pathSeed(std::uint64_t seed, int p) {
  std::uint64_t z = seed + kSeedStride * (static_cast<std::uint64_t>(p) + 1) + 0x5EEDULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// A geometric path as a curve of its own arc length s ∈ [0, 1] (the metric of
// geometric_seed.hpp: ‖Δx‖ + r·Δθ, r the bounding radius): positions linear, attitudes
// by slerp between the path's vertices.
class PathCurve {
 public:
  PathCurve(const GeometricPath& path, double r) : path_(path) {
    cumulative_.push_back(0.0);
    for (std::size_t i = 1; i < path.positions.size(); ++i) {
      const double turn =
          Eigen::AngleAxisd(path.attitudes[i - 1].transpose() * path.attitudes[i]).angle();
      cumulative_.push_back(cumulative_.back() +
                            (path.positions[i] - path.positions[i - 1]).norm() + r * turn);
    }
  }
  void at(double s, Vector3d& x, Matrix3d& R) const {
    const std::size_t n = path_.positions.size();
    const double total = cumulative_.back();
    if (n < 2 || total <= 0.0) {
      x = path_.positions.front();
      R = path_.attitudes.front();
      return;
    }
    const double d = std::clamp(s, 0.0, 1.0) * total;
    std::size_t i = 1;
    while (i + 1 < n && cumulative_[i] < d) {
      ++i;
    }
    const double len = cumulative_[i] - cumulative_[i - 1];
    const double u = len > 0.0 ? std::clamp((d - cumulative_[i - 1]) / len, 0.0, 1.0) : 1.0;
    x = (1.0 - u) * path_.positions[i - 1] + u * path_.positions[i];
    const Eigen::Quaterniond a(path_.attitudes[i - 1]), b(path_.attitudes[i]);
    R = a.slerp(u, b).normalized().toRotationMatrix();
  }

 private:
  const GeometricPath& path_;
  std::vector<double> cumulative_;
};

// Rest-to-rest time law: the fraction of the path covered at τ = t/T (zero velocity and
// acceleration at both ends).
double restToRest(double tau) {
  return tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
}

// The cubic time law 3τ² − 2τ³: at rest at both ends, but with a nonzero acceleration
// there, so a single-axis vehicle's initial and final thrust directions are well defined
// (the quintic law's vanishing end accelerations leave them to the jerk, and the slews to
// reach them break the torque bound).
double cubicRestToRest(double tau) {
  return tau * tau * (3.0 - 2.0 * tau);
}

// Inverse of restToRest on [0, 1] (bisection; it is increasing).
double restToRestInverse(double s) {
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (restToRest(mid) < s ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// The least-squares fit of the position spline to a timed path. The spline is an affine
// function of the waypoints, x(t) = c₀(t) + Σ_i b_i(t) w_i (c₀ the spline through zero
// waypoints, b_i the one through the i-th unit waypoint minus c₀), so fitting it at the
// times t_j = jT/J, j = 1 … J − 1, J = kFitPointsPerSegment (m + 1), is a linear least-
// squares problem whose matrix [b_i(t_j)] depends only on the generator: it is factorised
// once and reused for every path.
class SplinePathFit {
 public:
  explicit SplinePathFit(const TrajectoryGenerator& gen)
      : J_(kFitPointsPerSegment * (gen.options().waypoints + 1)) {
    const int m = gen.options().waypoints;
    const double T = gen.options().horizon;
    const BoundaryConditions& b = gen.boundary();
    const PositionSplineModel& model = gen.positionModel();
    basis_.resize(J_ - 1, m);
    offset_.resize(J_ - 1, 3);
    const Eigen::Matrix3Xd zero = Eigen::Matrix3Xd::Zero(3, m);
    PositionCurve c0;
    model.fit(b.start.x, b.start.v, zero, b.goalPosition, b.goalVelocity, c0);
    for (int j = 1; j < J_; ++j) {
      offset_.row(j - 1) = c0.eval(T * j / J_).transpose();
    }
    for (int i = 0; i < m; ++i) {
      Eigen::Matrix3Xd unit = zero;
      unit(0, i) = 1.0;
      PositionCurve ci;
      model.fit(b.start.x, b.start.v, unit, b.goalPosition, b.goalVelocity, ci);
      for (int j = 1; j < J_; ++j) {
        basis_(j - 1, i) = ci.eval(T * j / J_).x() - offset_(j - 1, 0);
      }
    }
    qr_.compute(basis_);
  }

  /// J: the fit times are τ_j = j/J of the horizon, j = 1 … J − 1.
  int intervals() const { return J_; }
  /// Row of the fit time at knot k (τ = k/(m + 1)), 1 ≤ k ≤ m.
  int knotRow(int k) const { return kFitPointsPerSegment * k - 1; }

  /// The waypoints (3 × m) whose spline is closest in least squares to `path`, whose row
  /// j − 1 is the path's position at τ_j. With `heavyRow` ≥ 0 that row weighs 100 times
  /// the others (a new factorisation).
  Eigen::Matrix3Xd fit(const Eigen::MatrixX3d& path, int heavyRow = -1) const {
    Eigen::MatrixX3d target = path - offset_;
    if (heavyRow < 0) {
      return qr_.solve(target).transpose();
    }
    Eigen::MatrixXd basis = basis_;
    basis.row(heavyRow) *= 100.0;
    target.row(heavyRow) *= 100.0;
    return basis.colPivHouseholderQr().solve(target).transpose();
  }

 private:
  int J_;
  Eigen::MatrixXd basis_;
  Eigen::MatrixX3d offset_;
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr_;
};

// The waypoint vector z whose spline follows the path best. The path is timed by the
// rest-to-rest law over T, warped (piecewise linearly in time) so that its tightest point
// (least clearance, of 256 points along it) falls on the nearest knot; the waypoints are
// the least-squares fit of the position spline (SplinePathFit) to the timed path, the
// tightest point weighted 100 times, so the spline passes (almost) through the narrow
// part where the path does. Attitudes: the path's at the knots when it carries them
// (fully actuated), else the chart's references (the straight-line defaults: a
// single-axis vehicle's attitude follows its thrust).
Eigen::VectorXd waypointsAlong(const GeometricPath& path, const SplinePathFit& fit,
                               const CollisionQuery& world, bool pathAttitudes, double r,
                               const WaypointChart& chart) {
  const int m = chart.waypoints();
  const PathCurve curve(path, r);
  Vector3d x;
  Matrix3d R;
  // The tightest point s* and the knot k* it is moved to.
  double tightest = 0.5, least = std::numeric_limits<double>::infinity();
  constexpr int kProbes = 256;
  for (int j = 1; j < kProbes; ++j) {
    const double sj = static_cast<double>(j) / kProbes;
    curve.at(sj, x, R);
    const double c = world.clearance(R, x);
    if (c < least) {
      least = c;
      tightest = sj;
    }
  }
  const double tauStar = restToRestInverse(tightest);
  const int kStar = std::clamp(static_cast<int>(std::lround(tauStar * (m + 1))), 1, m);
  const double knot = static_cast<double>(kStar) / (m + 1);
  auto warp = [&](double tau) {  // knot ↦ τ*, 0 ↦ 0, 1 ↦ 1
    return tau <= knot ? tau / knot * tauStar
                       : tauStar + (tau - knot) / (1.0 - knot) * (1.0 - tauStar);
  };
  auto pathAt = [&](double tau) { curve.at(restToRest(warp(tau)), x, R); };

  const int J = fit.intervals();
  Eigen::MatrixX3d target(J - 1, 3);
  for (int j = 1; j < J; ++j) {
    pathAt(static_cast<double>(j) / J);
    target.row(j - 1) = x.transpose();
  }
  const Eigen::Matrix3Xd positions = fit.fit(target, fit.knotRow(kStar));
  std::vector<Matrix3d> rs = chart.references();
  if (pathAttitudes) {
    for (int i = 0; i < m; ++i) {
      pathAt(static_cast<double>(i + 1) / (m + 1));
      rs[static_cast<std::size_t>(i)] = R;
    }
  }
  return chart.encode(positions, rs);
}

}  // namespace

IterationPaths iterationPaths(const PlanningProblem& problem,
                              const CrossEntropyIteration& iteration) {
  const BoundaryConditions& b = problem.boundary;
  auto polyline = [&](const Eigen::VectorXd& z) {
    const Eigen::Matrix3Xd x = samplePositions(problem, z);
    Eigen::Matrix3Xd path(3, x.cols() + 2);
    path.col(0) = b.start.x;
    path.middleCols(1, x.cols()) = x;
    path.col(x.cols() + 1) = b.goalPosition;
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

Eigen::Matrix3Xd samplePositions(const PlanningProblem& problem, const Eigen::VectorXd& z) {
  const int m = problem.generator.waypoints;
  const Eigen::Index stride =
      problem.planar || problem.layout.mode() == ActuationMode::Underactuated
          ? 3
          : WaypointChart::kCoordinates;
  if (z.size() < stride * m) {
    throw InvalidInput("sample", "expected " + std::to_string(stride * m) + " coordinates, got " +
                                     std::to_string(z.size()));
  }
  Eigen::Matrix3Xd x(3, m);
  for (int i = 0; i < m; ++i) {
    x.col(i) = z.segment<3>(stride * i);
    if (problem.planar) {
      x(2, i) = problem.boundary.start.x.z();  // planar samples are (x, y, θ)
    }
  }
  return x;
}

WaypointChart::WaypointChart(std::vector<Matrix3d> references)
    : references_(std::move(references)) {
  for (const Matrix3d& R : references_) {
    if (!so3::isRotation(R)) {
      throw InvalidInput("waypoint_chart", "every reference must be a rotation matrix");
    }
  }
}

void WaypointChart::decode(const Eigen::VectorXd& z, Eigen::Matrix3Xd& positions,
                           std::vector<Matrix3d>& attitudes) const {
  const int m = waypoints();
  if (z.size() != dimension()) {
    throw InvalidInput("sample", "expected " + std::to_string(dimension()) + " coordinates, got " +
                                     std::to_string(z.size()));
  }
  positions.resize(3, m);
  attitudes.resize(static_cast<std::size_t>(m));
  for (int i = 0; i < m; ++i) {
    const auto u = static_cast<std::size_t>(i);
    positions.col(i) = z.segment<3>(kCoordinates * i);
    attitudes[u] = references_[u] * so3::exp(z.segment<3>(kCoordinates * i + 3));
  }
}

Eigen::VectorXd WaypointChart::encode(const Eigen::Matrix3Xd& positions,
                                      const std::vector<Matrix3d>& attitudes) const {
  const int m = waypoints();
  if (positions.cols() != m || static_cast<int>(attitudes.size()) != m) {
    throw InvalidInput("waypoints", "expected " + std::to_string(m) + " positions and attitudes");
  }
  Eigen::VectorXd z(dimension());
  for (int i = 0; i < m; ++i) {
    const auto u = static_cast<std::size_t>(i);
    z.segment<3>(kCoordinates * i) = positions.col(i);
    z.segment<3>(kCoordinates * i + 3) = so3::log(references_[u].transpose() * attitudes[u]);
  }
  return z;
}

// Detour components of p_0 (docs/engine.md, Planning): bends of the start–goal line
// x(s) = x₀ + s d + h sin(πs) u, s ∈ [0, 1], for kDetourDirections directions u
// perpendicular to d and kDetourMagnitudes magnitudes h from σ/2 to 2σ. Each bend is a
// path, timed by the cubic rest-to-rest law along its arc length (at rest at both ends,
// fastest in the middle, as a plan from rest to rest moves) and fitted by the spline
// (SplinePathFit); the waypoint attitudes are the chart's references (`line`'s). The bends
// are ranked with the line itself (μ0) by evaluateAll (a screen, then a full evaluation of
// each one the screen leaves provisional; in parallel on the optimizer's thread count, the
// ranking does not depend on it). Of the bends that rank before the line, the
// kDetourComponents best share kDetourWeight of p_0's weight, each
// N(bend, Σ0 · kSeedCovarianceScale); the broad N(μ0, Σ0) keeps the rest. Returns an
// empty mixture (p_0 = N(μ0, Σ0)) when the line is feasible (detours are for getting
// around what blocks it; narrow components would only hold the search near the bends),
// when no bend ranks before it, when start and goal coincide or when `stop` was
// requested.
GaussianMixture detourMixture(const Eigen::VectorXd& line, const Eigen::MatrixXd& covariance,
                              const BoundaryConditions& boundary, double sigma,
                              const SplinePathFit& fit,
                              const std::function<std::unique_ptr<SampleEvaluator>()>& evaluators,
                              int threads, std::stop_token stop) {
  const Vector3d d = boundary.goalPosition - boundary.start.x;
  if (d.norm() < 1e-9) {
    return {};
  }
  const Vector3d a = d.normalized();
  Eigen::Index k = 0;
  a.cwiseAbs().minCoeff(&k);
  const Vector3d e1 = (Vector3d::Unit(k) - a[k] * a).normalized();
  const Vector3d e2 = a.cross(e1);
  constexpr int c = WaypointChart::kCoordinates;
  const int m = static_cast<int>(line.size() / c);
  const int J = fit.intervals();
  // The bend's arc length at s_q = q/Q (a polygon of Q sides), to time it.
  constexpr int Q = 64;
  std::array<double, Q + 1> length{};
  Eigen::MatrixX3d timed(J - 1, 3);
  std::vector<Eigen::VectorXd> bends;
  Eigen::VectorXd z = line;
  for (int q = 0; q < kDetourMagnitudes; ++q) {
    const double h = sigma * (0.5 + 1.5 * q / (kDetourMagnitudes - 1));
    for (int dir = 0; dir < kDetourDirections; ++dir) {
      const double phi = 2.0 * std::numbers::pi * dir / kDetourDirections;
      const Vector3d u = std::cos(phi) * e1 + std::sin(phi) * e2;
      auto at = [&](double s) -> Vector3d {
        return boundary.start.x + s * d + h * std::sin(std::numbers::pi * s) * u;
      };
      for (int i = 1; i <= Q; ++i) {
        length[i] = length[i - 1] + (at(static_cast<double>(i) / Q) - at((i - 1.0) / Q)).norm();
      }
      int i = 1;
      for (int j = 1; j < J; ++j) {
        const double target = cubicRestToRest(static_cast<double>(j) / J) * length[Q];
        while (i < Q && length[i] < target) {
          ++i;
        }
        const double span = length[i] - length[i - 1];
        const double w = span > 0.0 ? std::clamp((target - length[i - 1]) / span, 0.0, 1.0) : 1.0;
        timed.row(j - 1) = at((i - 1.0 + w) / Q).transpose();
      }
      const Eigen::Matrix3Xd positions = fit.fit(timed);
      for (int w = 0; w < m; ++w) {
        z.segment<3>(c * w) = positions.col(w);
      }
      bends.push_back(z);
    }
  }
  bends.push_back(line);  // ranked with the bends, last
  const std::optional<std::vector<Evaluation>> values =
      evaluateAll(bends, threads, evaluators, std::move(stop));
  if (!values || values->back().feasible()) {
    return {};  // stopped, or no detour needed: the broad Gaussian around the line searches best
  }
  const Evaluation& straight = values->back();
  bends.pop_back();
  std::vector<std::size_t> order(bends.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
    return ranksBefore((*values)[x], (*values)[y]);
  });
  int count = 0;  // of the best bends, those that rank before the line
  while (count < kDetourComponents &&
         ranksBefore((*values)[order[static_cast<std::size_t>(count)]], straight)) {
    ++count;
  }
  if (count == 0) {
    return {};
  }
  std::vector<double> weights{1.0 - kDetourWeight};
  std::vector<Eigen::VectorXd> means{line};
  std::vector<Eigen::MatrixXd> covariances{covariance};
  for (int b = 0; b < count; ++b) {
    weights.push_back(kDetourWeight / count);
    means.push_back(bends[order[static_cast<std::size_t>(b)]]);
    covariances.push_back(covariance * kSeedCovarianceScale);
  }
  return GaussianMixture(std::move(weights), std::move(means), std::move(covariances));
}

Plan plan(const PlanningProblem& problem, const CrossEntropyOptimizer::Observer& observer,
          std::stop_token stop) {
  problem.validate();
  if (problem.planar) {
    return planPlanar(problem, observer, stop);
  }
  if (problem.layout.mode() == ActuationMode::Underactuated) {
    return planBurnCoast(problem, observer, stop);
  }
  BoundaryConditions boundary = problem.boundary;
  if (problem.goalAttitudeFree && problem.layout.mode() != ActuationMode::SingleAxis) {
    boundary.goalAttitude = boundary.start.R;  // hold the attitude: no reason to turn
  }
  // Single-axis layouts: slews before the first burn and after arrival (attitude_phases.hpp);
  // the spline motion runs between the coasted start and the state that coasts onto the goal.
  const auto phases = std::make_shared<const AttitudePhases>(
      problem.vehicle, problem.environment, problem.layout, boundary, problem.goalAttitudeFree,
      problem.generator.controlStep);
  const BoundaryConditions& thrustBoundary = phases->thrustBoundary();
  auto gen = std::make_shared<const TrajectoryGenerator>(
      problem.vehicle, problem.environment, problem.layout, thrustBoundary, problem.generator);

  checkStartAndGoal(problem, boundary.goalAttitude);

  // Algorithm 1, steps 1–2: equally spaced waypoints, covariance covering the workspace.
  Eigen::Matrix3Xd positions;
  std::vector<Matrix3d> attitudes;
  gen->straightLineWaypoints(positions, attitudes);
  const WaypointChart chart(attitudes);  // p_0's mean at δ = 0
  CrossEntropyProblem ce;
  ce.initialMean = chart.encode(positions, attitudes);
  const int m = problem.generator.waypoints;
  const double span = (thrustBoundary.goalPosition - thrustBoundary.start.x).norm();
  const double sigma =
      problem.positionSpread > 0.0 ? problem.positionSpread : 0.5 * std::max(0.5, span);
  Eigen::VectorXd diag(chart.dimension());
  for (int i = 0; i < m; ++i) {
    const int o = WaypointChart::kCoordinates * i;  // waypoint i's offset in z
    diag.segment<3>(o).setConstant(sigma * sigma);
    diag.segment<3>(o + 3).setConstant(problem.attitudeSpread * problem.attitudeSpread);
  }
  ce.initialCovariance = diag.asDiagonal();
  const PlanningProblem* pp = &problem;
  const AttitudePhases* ph = phases.get();
  const WaypointChart* ch = &chart;
  auto evaluatorsFor = [pp, ch, ph](const TrajectoryGenerator* g) {
    return [pp, ch, g, ph]() -> std::unique_ptr<SampleEvaluator> {
      return std::make_unique<WaypointEvaluator>(*pp, *ch, *g, *ph);
    };
  };
  // Detour components of p_0 (docs/engine.md, Planning), unless RRT* seeding makes its own.
  const SplinePathFit pathFit(*gen);
  if (problem.seeding.method != SeedingMethod::RrtStar || !problem.collision) {
    ce.initialMixture =
        detourMixture(ce.initialMean, ce.initialCovariance, thrustBoundary, sigma, pathFit,
                      evaluatorsFor(gen.get()), problem.optimizer.threads, stop);
  }
  Plan out;
  // Seeding: RRT* paths through the obstacles as further components of p_0, beside the
  // broad Gaussian (docs/engine.md, Planning).
  if (problem.seeding.method == SeedingMethod::RrtStar && problem.collision) {
    const auto seedingStarted = std::chrono::steady_clock::now();
    GeometricSeedOptions o;
    const Vector3d lo = thrustBoundary.start.x.cwiseMin(thrustBoundary.goalPosition);
    const Vector3d hi = thrustBoundary.start.x.cwiseMax(thrustBoundary.goalPosition);
    o.lower = lo.array() - sigma;
    o.upper = hi.array() + sigma;
    o.clearance = problem.constraints.clearance;
    // Fully actuated: the waypoints take the path's attitudes; single-axis: only its
    // positions (the attitude follows the thrust), the attitudes stay the straight line's.
    const bool pathAttitudes = problem.layout.mode() == ActuationMode::FullyActuated;
    o.iterations = problem.seeding.iterations;
    const double r = problem.collision->boundingRadius();
    std::vector<double> weights{0.5};
    std::vector<Eigen::VectorXd> means{ce.initialMean};
    std::vector<Eigen::MatrixXd> covariances{ce.initialCovariance};
    for (int p = 0; p < problem.seeding.paths && !stop.stop_requested(); ++p) {
      o.seed = pathSeed(problem.optimizer.seed, p);
      const std::optional<GeometricPath> path =
          planGeometricPath(*problem.collision, thrustBoundary.start.R, thrustBoundary.start.x,
                            boundary.goalAttitude, thrustBoundary.goalPosition, o, stop);
      if (path) {
        means.push_back(
            waypointsAlong(*path, pathFit, *problem.collision, pathAttitudes, r, chart));
        covariances.push_back(ce.initialCovariance * kSeedCovarianceScale);
        ++out.seedPaths;
      }
    }
    if (out.seedPaths > 0) {
      for (int p = 0; p < out.seedPaths; ++p) {
        weights.push_back(0.5 / out.seedPaths);
      }
      ce.initialMixture =
          GaussianMixture(std::move(weights), std::move(means), std::move(covariances));
    }
    out.seedingSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - seedingStarted).count();
  }
  out.method = problem.layout.mode() == ActuationMode::SingleAxis ? PlanMethod::Flatness
                                                                  : PlanMethod::Inversion;
  Eigen::VectorXd bestZ;
  if (!problem.freeHorizon) {
    ce.makeEvaluator = evaluatorsFor(gen.get());
    CrossEntropyOptimizer optimizer(problem.optimizer);
    optimizer.setObserver(observer);
    CrossEntropyResult result = optimizer.run(ce, stop);
    out.optimizerStatus = result.status;
    out.iterations = std::move(result.statistics);
    bestZ = std::move(result.bestZ);
    // Local descent from the best sample, scaled by the final component nearest to it
    // (docs/engine.md, "Local descent").
    if (bestZ.size() > 0 && result.best.feasible() && problem.descent.maxSteps > 0 &&
        !stop.stop_requested()) {
      const int nearest = result.mixture.likeliestComponent(bestZ);
      const auto descentStarted = std::chrono::steady_clock::now();
      WaypointDescent descent(problem, chart, *gen, *phases);
      const DescentResult d =
          descend(descent, bestZ, result.best, result.mixture.choleskyFactor(nearest),
                  problem.descent, stop);
      out.descentSteps = d.steps;
      out.descentCostBefore = result.best.cost;
      out.descentSeconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - descentStarted).count();
      bestZ = d.z;
    }
  } else {
    // Free horizon: alternate between the waypoints at a fixed T (a cross-entropy stage,
    // warm-started from the previous stage's distribution) and T for fixed waypoints (a
    // line search over the grid of whole control steps), starting from the guess.
    const HorizonGrid grid(*problem.freeHorizon, problem.generator.controlStep);
    const auto started = std::chrono::steady_clock::now();
    const int stages = std::min(kHorizonStages, problem.optimizer.maxIterations);
    int remaining = problem.optimizer.maxIterations;
    long index = grid.indexOf(problem.generator.horizon);
    Evaluation best;  // of bestZ over grid.at(bestIndex)
    long bestIndex = index;
    TrajectoryGenerator searchModel = *gen;  // moved along T by the line searches
    WaypointEvaluator search(problem, chart, searchModel, *phases);
    if (stop.stop_requested()) {
      out.optimizerStatus = CrossEntropyStatus::Cancelled;
    }
    for (int s = 0; s < stages && remaining > 0 && !stop.stop_requested(); ++s) {
      GeneratorOptions o = problem.generator;
      o.horizon = grid.at(index);
      const TrajectoryGenerator model(problem.vehicle, problem.environment, problem.layout,
                                      thrustBoundary, o);
      ce.makeEvaluator = evaluatorsFor(&model);
      CrossEntropySettings settings = problem.optimizer;
      settings.maxIterations = (remaining + stages - s - 1) / (stages - s);
      settings.seed = problem.optimizer.seed + static_cast<std::uint64_t>(s) * kSeedStride;
      // Iterations are numbered, timed and "best so far" across the stages.
      const auto offset = static_cast<int>(out.iterations.size());
      const double before =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      const Eigen::VectorXd carriedZ = bestZ;
      const Evaluation carried = best;
      auto continued = [&](const CrossEntropyStatistics& st) {
        CrossEntropyStatistics c = st;
        c.iteration += offset;
        c.elapsedSeconds += before;
        if (carriedZ.size() > 0 && carried.feasible()) {
          c.bestCost = std::min(c.bestCost, carried.cost);
        }
        return c;
      };
      CrossEntropyOptimizer optimizer(settings);
      if (observer) {
        optimizer.setObserver([&](const CrossEntropyIteration& it) {
          const CrossEntropyStatistics c = continued(it.statistics);
          const bool keep = carriedZ.size() > 0 && ranksBefore(carried, it.best);
          observer(CrossEntropyIteration{c, it.samples, it.evaluations, it.elite,
                                         keep ? carriedZ : it.bestZ, keep ? carried : it.best,
                                         it.mixture});
        });
      }
      const CrossEntropyResult result = optimizer.run(ce, stop);
      for (const CrossEntropyStatistics& st : result.statistics) {
        out.iterations.push_back(continued(st));
      }
      out.optimizerStatus = result.status;
      remaining -= result.iterations;
      if (result.bestZ.size() == 0) {
        break;  // cancelled before a sample was evaluated
      }
      if (bestZ.size() == 0 || ranksBefore(result.best, best)) {
        bestZ = result.bestZ;
        best = result.best;
        bestIndex = index;
      }
      if (result.status == CrossEntropyStatus::Cancelled) {
        break;
      }
      // The best horizon for this stage's best waypoints.
      Evaluation e = result.best;
      const long next = searchHorizon(
          grid,
          [&](double T) {
            searchModel.setHorizon(T);
            return search.evaluate(result.bestZ);
          },
          index, e, stop);
      if (ranksBefore(e, best)) {
        bestZ = result.bestZ;
        best = e;
        bestIndex = next;
      }
      if (next == index && result.status == CrossEntropyStatus::Converged) {
        break;  // neither the waypoints nor the horizon move any more
      }
      index = next;
      ce.initialMean = result.mixture.overallMean();
      const Eigen::MatrixXd S = result.mixture.overallCovariance();
      ce.initialCovariance = 0.5 * (S + S.transpose());
      ce.initialMixture = GaussianMixture();  // a seeded p_0 is the first stage's only
    }
    // The stages' status as one run's: cancelled, no feasible sample at all, or the last
    // stage's ending (converged or out of iterations) with a feasible best.
    if (out.optimizerStatus != CrossEntropyStatus::Cancelled) {
      if (bestZ.size() == 0 || !best.feasible()) {
        out.optimizerStatus = CrossEntropyStatus::NoFeasible;
      } else if (out.optimizerStatus == CrossEntropyStatus::NoFeasible) {
        out.optimizerStatus = CrossEntropyStatus::MaxIterations;
      }
    }
    GeneratorOptions o = problem.generator;  // the model at the chosen horizon
    o.horizon = grid.at(bestIndex);
    gen = std::make_shared<const TrajectoryGenerator>(problem.vehicle, problem.environment,
                                                      problem.layout, thrustBoundary, o);
  }
  out.generator = gen;
  if (bestZ.size() == 0) {
    out.status = out.optimizerStatus == CrossEntropyStatus::Cancelled || stop.stop_requested()
                     ? PlanStatus::Cancelled
                     : PlanStatus::NoFeasiblePlan;
    return out;
  }
  chart.decode(bestZ, out.waypoints, out.waypointAttitudes);
  WaypointEvaluator realised(problem, chart, *gen, *phases);
  const Evaluation e = realised.evaluate(bestZ);
  out.motion = realised.motion();
  const PlanPieces pieces = realised.pieces();
  out.metrics = piecewiseMetrics(*gen, pieces);
  if (phases->active()) {
    out.timeline = makePhasedMotion(gen, out.motion, phases, realised.curves());
    out.trajectory = SampledTrajectory{};
    out.trajectory.branch = realised.thrustPhase().branch;
    double offset = 0.0;
    for (int i = 0; i < pieces.count; ++i) {
      const SampledTrajectory& piece = *pieces.pieces[static_cast<std::size_t>(i)];
      appendPiece(out.trajectory, piece, offset, i + 1 < pieces.count);
      offset += piece.points.back().t - piece.points.front().t;
    }
  } else {
    out.timeline = makeSplineMotion(gen, out.motion);
    out.trajectory = realised.thrustPhase();
  }
  out.cost = e.cost;
  out.violation = e.violation;
  if (problem.collision) {
    for (const TrajectoryPoint& p : out.trajectory.points) {
      out.minClearance =
          std::min(out.minClearance, problem.collision->clearance(p.state.R, p.state.x));
    }
  }
  if (out.optimizerStatus == CrossEntropyStatus::Cancelled ||
      (problem.freeHorizon && stop.stop_requested())) {
    out.status = PlanStatus::Cancelled;  // (a free horizon: also a stop during a line search)
  } else {
    out.status = e.feasible() ? PlanStatus::Planned : PlanStatus::NoFeasiblePlan;
  }
  return out;
}

}  // namespace cubeplan::planner
