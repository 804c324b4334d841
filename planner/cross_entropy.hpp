#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <stop_token>
#include <vector>

#include "planner/gaussian_mixture.hpp"

/// A generic cross-entropy optimizer over R^n with Gaussian-mixture sampling
/// distributions (the paper's Algorithm 1, §V, corrected as docs/engine.md says). It
/// knows nothing of trajectories: a problem supplies the initial distribution, an
/// optional projection of samples and an evaluator.
///
/// One iteration j:
///  0. carry the elite: the feasible members of iteration j−1's elite (c of them, best
///     first) are samples 0..c−1 of iteration j, with their evaluations (they are not
///     evaluated again: evaluations are deterministic), so the elite is the best of the
///     new samples and of the best ones kept; c = 0 in the first iteration;
///  1. draw the other N − c samples sequentially from p_{j−1} with ONE std::mt19937_64
///     seeded once from `settings.seed` (so the samples never depend on the thread
///     count), and apply `problem.project` to each, on the thread that called run();
///  2. evaluate them in parallel on `threads` workers, each with its own evaluator:
///     first SampleEvaluator::screen() for every sample, then evaluate() for the samples
///     the screen left provisional, in order of their screened cost (index on ties), in
///     batches of at least 16 (never fewer than the elite still lacks), until ⌈ρN⌉ are
///     feasible (new ones, and carried ones of a cost at most the next provisional
///     sample's screened cost) or none is left; the provisional samples not needed stay
///     provisional;
///  3. rank them: feasible samples first by (cost, index); then infeasible samples by
///     (violation, cost, index);
///  4. elite = the ⌈ρN⌉ best feasible samples (infeasible samples are discarded). If
///     fewer than `minElite` samples are feasible, the iteration is marked infeasible and
///     the elite is filled up to ⌈ρN⌉ with the infeasible samples of least violation, so
///     the distribution moves toward feasibility;
///  5. refit on the elite, maximising its mean log-likelihood (the text's "argmin" is a
///     typo): K fixed → EM initialised from p_{j−1} (from k-means++ on the first
///     iteration, where p_0 is the single Gaussian N(μ0, Σ0)); K = 0 → Figueiredo–Jain
///     with up to `maxComponents` components;
///  6. smooth: θ_j = α θ_fit + (1 − α) θ_{j−1} for every weight, mean and covariance,
///     α = `smoothing` after an iteration with a feasible elite and α = 1 (no smoothing)
///     after an infeasible one (step 4's fallback: the elite then seeks feasibility, and
///     keeping part of p_{j−1} only slows the move toward it). Components correspond one
///     to one when K is unchanged and fixed;
///     otherwise each new component is paired with the previous component of least
///     KL(new ‖ previous), and a previous weight shared by several new components is
///     split evenly between them;
///  7. stop when KL(p_{j−1} ‖ p_j) < ε (only once a feasible sample has been found), after
///     `maxIterations`, or when the stop token is triggered.
/// Covariance floors: every refitted covariance gets 10⁻⁶ times the elite's
/// per-coordinate variance (MixtureFitOptions::covarianceFloor, keeps it positive
/// definite) plus a search resolution of 10⁻⁶ diag(Σ0), i.e. standard deviations never
/// fall below about 10⁻³ of the initial ones. Without the resolution floor a smooth cost
/// makes the covariance shrink geometrically forever and KL(p_{j−1} ‖ p_j), which is
/// invariant to that scale, never falls below ε; with it the distribution settles and
/// the KL stop can trigger.
namespace cubeplan::planner {

struct CrossEntropySettings {
  int samples = 1000;          ///< N, samples per iteration (≥ 2)
  double eliteFraction = 0.1;  ///< ρ ∈ (0, 1]; the elite has ⌈ρN⌉ samples
  int maxIterations = 20;      ///< ≥ 1
  double klTolerance = 1e-3;   ///< ε ≥ 0: stop when KL(p_{j−1} ‖ p_j) < ε
  double smoothing = 0.7;      ///< α ∈ (0, 1], weight of the new estimate (feasible elites)
  int components = 1;          ///< K ≥ 1 fixed, or 0 = adaptive (Figueiredo–Jain)
  int maxComponents = 4;       ///< K_max for the adaptive choice (≥ 1)
  int minElite = 10;           ///< 1 ≤ minElite ≤ ⌈ρN⌉: fewer feasible → fallback
  std::uint64_t seed = 1;      ///< the one generator's seed; any value is valid
  int threads = 0;             ///< worker threads (0 = hardware_concurrency), ≤ 1024

  /// ⌈ρN⌉ (at least 1, at most N).
  int eliteSize() const;
  /// Throws InvalidInput naming "planner.samples", "planner.elite_fraction",
  /// "planner.max_iterations", "planner.kl_tolerance", "planner.smoothing",
  /// "planner.components", "planner.max_components", "planner.min_elite" or
  /// "planner.threads".
  void validate() const;
};

/// The value of one sample. A sample is feasible when violation ≤ 0. A non-finite cost
/// or a NaN violation marks the sample invalid: the optimizer stores it with
/// violation = +∞ (and a non-finite cost as +∞), i.e. it ranks last.
struct Evaluation {
  double cost = std::numeric_limits<double>::infinity();
  /// 0 when all constraints hold, else > 0, a measure of how much they are violated.
  double violation = std::numeric_limits<double>::infinity();
  /// From SampleEvaluator::screen(): the sample passed the screen (violation 0, cost an
  /// estimate) and only evaluate() can tell whether it is feasible. Not feasible yet; it
  /// ranks after every feasible sample and before every infeasible one.
  bool provisional = false;
  bool feasible() const { return violation <= 0 && !provisional; }
};

/// The one ranking of samples, used by the optimizer and by every planner that compares
/// evaluations (the free-horizon line search, a warm start against the optimizer's best):
/// feasible samples first, by cost; then provisional ones, by cost; then infeasible ones,
/// by violation, then cost. A non-finite cost or NaN violation counts as invalid
/// (violation = cost = +∞, as the optimizer stores it), so it ranks last. Strict: neither
/// ranks before the other on a tie (the optimizer then orders by sample index).
bool ranksBefore(const Evaluation& a, const Evaluation& b);

/// Evaluates samples on one worker thread. The optimizer creates one instance per
/// worker with `CrossEntropyProblem::makeEvaluator` and calls evaluate() on it only from
/// that worker, one sample at a time: an instance may keep mutable scratch data (the
/// Model/Data split) without any locking. Different instances run concurrently, so
/// whatever they share (the model, the environment) must be thread safe for concurrent
/// reading. evaluate() must be deterministic (a function of z alone) for results to be
/// reproducible; an exception thrown from it stops the run and is rethrown by run().
class SampleEvaluator {
 public:
  virtual ~SampleEvaluator() = default;
  virtual Evaluation evaluate(const Eigen::VectorXd& z) = 0;
  /// A cheaper first look at a sample (default: evaluate()). An evaluation that is not
  /// provisional is final: it ranks the sample as evaluate() would (an infeasible
  /// sample's violation may be an estimate). A provisional one (see Evaluation) makes the
  /// optimizer call evaluate() on that sample if it can still enter the elite: in order
  /// of the screened cost, until the elite is full of feasible samples. The same rules
  /// as evaluate() apply (deterministic, one sample at a time per instance).
  virtual Evaluation screen(const Eigen::VectorXd& z) { return evaluate(z); }
};

/// Wraps a stateless function as an evaluator factory. `f` is called concurrently from
/// all workers and must be thread safe.
std::function<std::unique_ptr<SampleEvaluator>()> evaluatorFromFunction(
    std::function<Evaluation(const Eigen::VectorXd&)> f);

/// Evaluates every sample on `threads` workers (0 = all cores; never more than there are
/// samples): SampleEvaluator::screen() first, then evaluate() for the samples the screen
/// left provisional, so every result is final (feasible and the cost of a feasible sample
/// as evaluate() gives them; an infeasible sample's violation may be the screen's
/// estimate). Each worker has its own evaluator from
/// `makeEvaluator`, the calling thread among them, as the optimizer does (the same
/// rules for the evaluators). result[i] belongs to samples[i], whatever the thread count.
/// Returns std::nullopt when `stop` was requested before every sample was evaluated; an
/// exception thrown by an evaluator is rethrown. For work before an optimization, such as
/// ranking candidate means of p_0. Throws InvalidInput naming "planner.threads" or
/// "problem.make_evaluator".
std::optional<std::vector<Evaluation>> evaluateAll(
    const std::vector<Eigen::VectorXd>& samples, int threads,
    const std::function<std::unique_ptr<SampleEvaluator>()>& makeEvaluator,
    std::stop_token stop = {});

struct CrossEntropyProblem {
  Eigen::VectorXd initialMean;        ///< μ0 ∈ R^n, n ≥ 1
  Eigen::MatrixXd initialCovariance;  ///< Σ0, n × n, symmetric positive definite
  /// Optional p_0: when not empty, the first iteration samples from this mixture (of
  /// dimension n) instead of N(μ0, Σ0), and the first refit starts as for a change of K
  /// (k-means++ for fixed K, components paired by least KL in the smoothing). μ0 and Σ0
  /// still set the search resolution floor. Used to seed the search with known paths.
  GaussianMixture initialMixture;
  /// Optional. Applied to every drawn sample, in sample order, on the thread that called
  /// run(), before evaluation; receives the sample (to modify in place) and the mean of
  /// the component it was drawn from (e.g. to normalise quaternion blocks and flip them
  /// to that mean's hemisphere). Must keep the dimension.
  std::function<void(Eigen::VectorXd& z, const Eigen::VectorXd& componentMean)> project;
  /// Called `threads` times on the thread that called run(), before the first
  /// iteration; each call must return a new, non-null evaluator (see SampleEvaluator).
  std::function<std::unique_ptr<SampleEvaluator>()> makeEvaluator;

  int dimension() const { return static_cast<int>(initialMean.size()); }
  /// Throws InvalidInput naming "problem.initial_mean", "problem.initial_covariance",
  /// "problem.initial_mixture" or "problem.make_evaluator".
  void validate() const;
};

/// Summary of one completed iteration.
struct CrossEntropyStatistics {
  int iteration = 0;  ///< 0-based
  /// Best feasible cost found so far, and among this iteration's samples (+∞ if none).
  double bestCost = std::numeric_limits<double>::infinity();
  double iterationBestCost = std::numeric_limits<double>::infinity();
  double eliteThreshold = 0.0;    ///< γ: cost of the worst elite sample
  double feasibleFraction = 0.0;  ///< found feasible (provisional samples not counted)
  int eliteSize = 0;
  int components = 0;           ///< of the refitted, smoothed mixture p_j
  bool infeasible = false;      ///< fewer than minElite feasible: the fallback filled the elite
  double klDivergence = 0.0;    ///< KL(p_{j−1} ‖ p_j)
  double elapsedSeconds = 0.0;  ///< wall time since run() started
};

/// What the observer sees after each completed iteration. The views refer to the
/// optimizer's buffers and are valid only during the call: copy what you keep.
struct CrossEntropyIteration {
  const CrossEntropyStatistics& statistics;
  std::span<const Eigen::VectorXd> samples;  ///< all N (carried first), after projection
  std::span<const Evaluation> evaluations;   ///< evaluations[i] belongs to samples[i]
  std::span<const int> elite;                ///< indices into samples, best first
  const Eigen::VectorXd& bestZ;              ///< best sample so far (any-time)
  const Evaluation& best;          ///< its evaluation; infeasible only while none was feasible
  const GaussianMixture& mixture;  ///< p_j, the distribution of the next iteration
};

enum class CrossEntropyStatus {
  Converged,      ///< KL(p_{j−1} ‖ p_j) < ε with a feasible best
  MaxIterations,  ///< maxIterations reached with a feasible best
  Cancelled,      ///< the stop token was triggered; the best so far is returned
  NoFeasible,     ///< maxIterations reached without any feasible sample
};
const char* toString(CrossEntropyStatus status);

struct CrossEntropyResult {
  CrossEntropyStatus status = CrossEntropyStatus::NoFeasible;
  /// Best sample found over all iterations (also those of an interrupted iteration):
  /// the feasible sample of least cost, or, when none was feasible, the one of least
  /// violation. Empty only when cancelled before any sample was evaluated.
  Eigen::VectorXd bestZ;
  Evaluation best;
  int iterations = 0;                              ///< completed iterations
  std::vector<CrossEntropyStatistics> statistics;  ///< one per completed iteration
  GaussianMixture mixture;                         ///< the final distribution p_j

  bool feasible() const { return bestZ.size() > 0 && best.feasible(); }
};

class CrossEntropyOptimizer {
 public:
  /// Called on the thread that called run(), after each completed iteration. It may
  /// request a stop through the token's stop_source.
  using Observer = std::function<void(const CrossEntropyIteration&)>;

  /// Throws InvalidInput (see CrossEntropySettings::validate).
  explicit CrossEntropyOptimizer(CrossEntropySettings settings = {});

  const CrossEntropySettings& settings() const { return settings_; }
  void setObserver(Observer observer) { observer_ = std::move(observer); }

  /// Runs the optimization. Worker threads live for the duration of the call (one pool,
  /// reused by every iteration); the calling thread samples, ranks, refits and also
  /// evaluates as worker 0. Workers check `stop` between samples, so a stop request is
  /// honoured within about one sample's evaluation time. The result depends only on
  /// the settings (seed included) and the problem, never on the thread count.
  /// Throws InvalidInput for an invalid problem, and rethrows exceptions from the
  /// evaluators, the projection or the observer.
  CrossEntropyResult run(const CrossEntropyProblem& problem, std::stop_token stop = {}) const;

 private:
  CrossEntropySettings settings_;
  Observer observer_;
};

}  // namespace cubeplan::planner
