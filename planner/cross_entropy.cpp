#include "planner/cross_entropy.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <numeric>
#include <string>
#include <thread>
#include <utility>

#include "planner/errors.hpp"

namespace cubeplan::planner {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// Relative covariance floor for the refits (see MixtureFitOptions::covarianceFloor).
constexpr double kCovarianceFloor = 1e-6;
/// Search resolution: kResolution · diag(Σ0) is added to every refitted covariance.
constexpr double kResolution = 1e-6;

std::string str(int v) {
  return std::to_string(v);
}

/// planner.threads: 0 (all cores) up to 1024.
void requireThreadCount(int threads) {
  if (threads < 0 || threads > 1024) {
    throw InvalidInput("planner.threads",
                       "must be between 0 (all cores) and 1024, got " + str(threads));
  }
}

/// The workers for `items` pieces of work: `threads` (0 = hardware_concurrency), at least
/// one and never more than the items.
int workerCount(int threads, int items) {
  const int t = threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency());
  return std::clamp(t, 1, std::max(1, items));
}

/// Evaluates batches of samples on a fixed set of threads. The calling thread works as
/// worker 0; workers 1..T−1 sleep on `generation_` between batches. Within a batch the
/// only shared write is the atomic claim counter `next_`: each sample's result goes to
/// its own slot, so there are no locks on the hot path.
class EvaluationPool {
 public:
  EvaluationPool(int threads, const std::function<std::unique_ptr<SampleEvaluator>()>& factory)
      : errors_(static_cast<std::size_t>(threads)) {
    for (int t = 0; t < threads; ++t) {
      std::unique_ptr<SampleEvaluator> e = factory();
      if (!e) {
        throw InvalidInput("problem.make_evaluator", "returned a null evaluator");
      }
      evaluators_.push_back(std::move(e));
    }
    workers_.reserve(static_cast<std::size_t>(threads - 1));
    try {
      for (int t = 1; t < threads; ++t) {
        workers_.emplace_back([this, t] { workerLoop(t); });
      }
    } catch (...) {
      shutdown();
      throw;
    }
  }

  EvaluationPool(const EvaluationPool&) = delete;
  EvaluationPool& operator=(const EvaluationPool&) = delete;

  ~EvaluationPool() { shutdown(); }

  /// Evaluates every sample into `out` and returns true, or returns false when `stop`
  /// was requested before all were evaluated (then `done[i]` tells which were).
  /// `indices`: the samples to evaluate (screen(): all of them; evaluate(): a batch).
  bool evaluate(const std::vector<Eigen::VectorXd>& samples, const std::vector<int>& indices,
                bool screen, std::vector<Evaluation>& out, std::vector<unsigned char>& done,
                std::stop_token stop) {
    for (const int i : indices) {
      done[static_cast<std::size_t>(i)] = 0;
    }
    samples_ = &samples;
    indices_ = &indices;
    screen_ = screen;
    out_ = &out;
    done_ = &done;
    stop_ = std::move(stop);
    next_.store(0, std::memory_order_relaxed);
    pending_.store(static_cast<int>(workers_.size()), std::memory_order_relaxed);
    generation_.fetch_add(1, std::memory_order_release);
    generation_.notify_all();
    drain(0);
    for (int p = pending_.load(std::memory_order_acquire); p != 0;
         p = pending_.load(std::memory_order_acquire)) {
      pending_.wait(p, std::memory_order_acquire);
    }
    for (std::exception_ptr& e : errors_) {
      if (e) {
        std::exception_ptr first = std::move(e);
        std::fill(errors_.begin(), errors_.end(), nullptr);
        abort_.store(false, std::memory_order_relaxed);
        std::rethrow_exception(first);
      }
    }
    return std::all_of(indices.begin(), indices.end(),
                       [&](int i) { return done[static_cast<std::size_t>(i)] != 0; });
  }

 private:
  void shutdown() {
    quit_.store(true, std::memory_order_relaxed);
    generation_.fetch_add(1, std::memory_order_release);
    generation_.notify_all();
    workers_.clear();  // joins
  }

  void workerLoop(int t) {
    std::uint32_t seen = 0;
    for (;;) {
      generation_.wait(seen, std::memory_order_acquire);
      seen = generation_.load(std::memory_order_acquire);
      if (quit_.load(std::memory_order_relaxed)) {
        return;
      }
      drain(t);
      if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
        pending_.notify_one();
      }
    }
  }

  void drain(int t) {
    const std::size_t n = indices_->size();
    SampleEvaluator& evaluator = *evaluators_[static_cast<std::size_t>(t)];
    for (;;) {
      if (abort_.load(std::memory_order_relaxed) || stop_.stop_requested()) {
        return;
      }
      const std::size_t claimed = next_.fetch_add(1, std::memory_order_relaxed);
      if (claimed >= n) {
        return;
      }
      const auto i = static_cast<std::size_t>((*indices_)[claimed]);
      try {
        (*out_)[i] =
            screen_ ? evaluator.screen((*samples_)[i]) : evaluator.evaluate((*samples_)[i]);
        (*done_)[i] = 1;
      } catch (...) {
        errors_[static_cast<std::size_t>(t)] = std::current_exception();
        abort_.store(true, std::memory_order_relaxed);
        return;
      }
    }
  }

  std::vector<std::unique_ptr<SampleEvaluator>> evaluators_;
  std::vector<std::exception_ptr> errors_;
  // The batch, published to the workers by the release increment of generation_.
  const std::vector<Eigen::VectorXd>* samples_ = nullptr;
  const std::vector<int>* indices_ = nullptr;
  bool screen_ = true;
  std::vector<Evaluation>* out_ = nullptr;
  std::vector<unsigned char>* done_ = nullptr;
  std::stop_token stop_;
  std::atomic<std::size_t> next_{0};
  std::atomic<int> pending_{0};
  std::atomic<std::uint32_t> generation_{0};
  std::atomic<bool> quit_{false};
  std::atomic<bool> abort_{false};
  std::vector<std::jthread> workers_;  // last: joined before the members above go away
};

/// Invalid values rank last (see Evaluation).
Evaluation sanitize(Evaluation e, const Eigen::VectorXd& z) {
  if (e.provisional) {
    e.violation = 0.0;
  }
  if (!std::isfinite(e.cost) || std::isnan(e.violation) || !z.allFinite()) {
    e.provisional = false;
    e.violation = kInf;
    if (!std::isfinite(e.cost)) {
      e.cost = kInf;
    }
  }
  return e;
}

/// θ = α θ_fit + (1 − α) θ_prev with components paired as documented in the header.
GaussianMixture smooth(const GaussianMixture& fit, const GaussianMixture& prev, double alpha,
                       bool identity) {
  const int K = fit.components();
  std::vector<int> pair(static_cast<std::size_t>(K));
  for (int k = 0; k < K; ++k) {
    if (identity) {
      pair[k] = k;
      continue;
    }
    int best = 0;
    double bestKl = kInf;
    const GaussianMixture fk = GaussianMixture::gaussian(fit.mean(k), fit.covariance(k));
    for (int j = 0; j < prev.components(); ++j) {
      const double d =
          klDivergence(fk, GaussianMixture::gaussian(prev.mean(j), prev.covariance(j)));
      if (d < bestKl) {
        bestKl = d;
        best = j;
      }
    }
    pair[k] = best;
  }
  std::vector<int> shares(static_cast<std::size_t>(prev.components()), 0);
  for (int j : pair) {
    ++shares[j];
  }
  std::vector<double> w(static_cast<std::size_t>(K));
  std::vector<Eigen::VectorXd> mu(static_cast<std::size_t>(K));
  std::vector<Eigen::MatrixXd> cov(static_cast<std::size_t>(K));
  for (int k = 0; k < K; ++k) {
    const int j = pair[k];
    w[k] = alpha * fit.weight(k) + (1.0 - alpha) * prev.weight(j) / shares[j];
    mu[k] = alpha * fit.mean(k) + (1.0 - alpha) * prev.mean(j);
    cov[k] = alpha * fit.covariance(k) + (1.0 - alpha) * prev.covariance(j);
  }
  return GaussianMixture(std::move(w), std::move(mu), std::move(cov));
}

/// Adds diag(floor) to every covariance.
GaussianMixture withResolution(const GaussianMixture& m, const Eigen::VectorXd& floor) {
  std::vector<Eigen::VectorXd> mu;
  std::vector<Eigen::MatrixXd> cov;
  for (int k = 0; k < m.components(); ++k) {
    mu.push_back(m.mean(k));
    cov.push_back(m.covariance(k));
    cov.back().diagonal() += floor;
  }
  return GaussianMixture(m.weights(), std::move(mu), std::move(cov));
}

/// Seed for the adaptive refit of iteration j (SplitMix64 of seed and j).
std::uint64_t iterationSeed(std::uint64_t seed, int j) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (static_cast<std::uint64_t>(j) + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

class FunctionEvaluator final : public SampleEvaluator {
 public:
  explicit FunctionEvaluator(
      std::shared_ptr<const std::function<Evaluation(const Eigen::VectorXd&)>> f)
      : f_(std::move(f)) {}
  Evaluation evaluate(const Eigen::VectorXd& z) override { return (*f_)(z); }

 private:
  std::shared_ptr<const std::function<Evaluation(const Eigen::VectorXd&)>> f_;
};

}  // namespace

bool ranksBefore(const Evaluation& x, const Evaluation& y) {
  // As the optimizer stores them (sanitize): invalid values rank last.
  const Eigen::VectorXd none;
  const Evaluation a = sanitize(x, none);
  const Evaluation b = sanitize(y, none);
  if (a.feasible() != b.feasible()) {
    return a.feasible();
  }
  if (a.feasible()) {
    return a.cost < b.cost;
  }
  if (a.provisional != b.provisional) {
    return a.provisional;
  }
  if (a.violation != b.violation) {
    return a.violation < b.violation;
  }
  return a.cost < b.cost;
}

std::optional<std::vector<Evaluation>> evaluateAll(
    const std::vector<Eigen::VectorXd>& samples, int threads,
    const std::function<std::unique_ptr<SampleEvaluator>()>& makeEvaluator, std::stop_token stop) {
  requireThreadCount(threads);
  if (!makeEvaluator) {
    throw InvalidInput("problem.make_evaluator", "is not set");
  }
  std::vector<Evaluation> out(samples.size());
  if (samples.empty()) {
    return out;
  }
  const int t = workerCount(threads, static_cast<int>(samples.size()));
  std::vector<int> indices(samples.size());
  std::iota(indices.begin(), indices.end(), 0);
  std::vector<unsigned char> done(samples.size(), 0);
  EvaluationPool pool(t, makeEvaluator);
  if (!pool.evaluate(samples, indices, true, out, done, stop)) {
    return std::nullopt;
  }
  indices.clear();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (out[i].provisional) {
      indices.push_back(static_cast<int>(i));
    }
  }
  if (!indices.empty() && !pool.evaluate(samples, indices, false, out, done, std::move(stop))) {
    return std::nullopt;
  }
  return out;
}

std::function<std::unique_ptr<SampleEvaluator>()> evaluatorFromFunction(
    std::function<Evaluation(const Eigen::VectorXd&)> f) {
  if (!f) {
    throw InvalidInput("problem.make_evaluator", "the evaluation function is empty");
  }
  auto shared =
      std::make_shared<const std::function<Evaluation(const Eigen::VectorXd&)>>(std::move(f));
  return [shared]() -> std::unique_ptr<SampleEvaluator> {
    return std::make_unique<FunctionEvaluator>(shared);
  };
}

const char* toString(CrossEntropyStatus status) {
  switch (status) {
    case CrossEntropyStatus::Converged:
      return "converged";
    case CrossEntropyStatus::MaxIterations:
      return "max_iterations";
    case CrossEntropyStatus::Cancelled:
      return "cancelled";
    case CrossEntropyStatus::NoFeasible:
      return "no_feasible";
  }
  return "unknown";
}

int CrossEntropySettings::eliteSize() const {
  const double e = std::ceil(eliteFraction * samples - 1e-9);
  return std::clamp(static_cast<int>(e), 1, std::max(samples, 1));
}

void CrossEntropySettings::validate() const {
  if (samples < 2) {
    throw InvalidInput("planner.samples", "must be at least 2, got " + str(samples));
  }
  requirePositive(eliteFraction, "planner.elite_fraction");
  if (eliteFraction > 1.0) {
    throw InvalidInput("planner.elite_fraction", "must not exceed 1");
  }
  if (maxIterations < 1) {
    throw InvalidInput("planner.max_iterations", "must be at least 1, got " + str(maxIterations));
  }
  requireNonNegative(klTolerance, "planner.kl_tolerance");
  requirePositive(smoothing, "planner.smoothing");
  if (smoothing > 1.0) {
    throw InvalidInput("planner.smoothing", "must not exceed 1");
  }
  const int elite = eliteSize();
  if (components < 0) {
    throw InvalidInput("planner.components",
                       "must be 0 (adaptive) or a positive count, got " + str(components));
  }
  if (components > elite) {
    throw InvalidInput("planner.components", "must not exceed the elite size ⌈ρN⌉ = " + str(elite) +
                                                 ", got " + str(components));
  }
  if (maxComponents < 1) {
    throw InvalidInput("planner.max_components", "must be at least 1, got " + str(maxComponents));
  }
  if (minElite < 1 || minElite > elite) {
    throw InvalidInput("planner.min_elite", "must be between 1 and the elite size ⌈ρN⌉ = " +
                                                str(elite) + ", got " + str(minElite));
  }
  requireThreadCount(threads);
}

void CrossEntropyProblem::validate() const {
  const Eigen::Index n = initialMean.size();
  if (n < 1) {
    throw InvalidInput("problem.initial_mean", "must have dimension at least 1");
  }
  if (!initialMean.allFinite()) {
    throw InvalidInput("problem.initial_mean", "must be finite");
  }
  if (initialCovariance.rows() != n || initialCovariance.cols() != n) {
    throw InvalidInput("problem.initial_covariance", "must be n × n with n = " + str(int(n)));
  }
  try {
    (void)GaussianMixture::gaussian(initialMean, initialCovariance);
  } catch (const InvalidInput&) {
    throw InvalidInput("problem.initial_covariance",
                       "must be finite, symmetric and positive definite");
  }
  if (!initialMixture.empty() && initialMixture.dimension() != n) {
    throw InvalidInput("problem.initial_mixture", "must have dimension n = " + str(int(n)) +
                                                      ", got " + str(initialMixture.dimension()));
  }
  if (!makeEvaluator) {
    throw InvalidInput("problem.make_evaluator", "is empty");
  }
}

CrossEntropyOptimizer::CrossEntropyOptimizer(CrossEntropySettings settings) : settings_(settings) {
  settings_.validate();
}

CrossEntropyResult CrossEntropyOptimizer::run(const CrossEntropyProblem& problem,
                                              std::stop_token stop) const {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  problem.validate();
  const CrossEntropySettings& s = settings_;
  const int N = s.samples;
  const int n = problem.dimension();
  const int eliteTarget = s.eliteSize();
  const int threads = workerCount(s.threads, N);

  CrossEntropyResult result;
  GaussianMixture current =
      problem.initialMixture.empty()
          ? GaussianMixture::gaussian(problem.initialMean, problem.initialCovariance)
          : problem.initialMixture;
  std::mt19937_64 rng(s.seed);
  EvaluationPool pool(threads, problem.makeEvaluator);

  std::vector<Eigen::VectorXd> samples(static_cast<std::size_t>(N), Eigen::VectorXd(n));
  std::vector<Evaluation> evaluations(static_cast<std::size_t>(N));
  std::vector<unsigned char> done(static_cast<std::size_t>(N), 0);
  std::vector<int> order(static_cast<std::size_t>(N));
  std::vector<int> all(static_cast<std::size_t>(N));
  std::iota(all.begin(), all.end(), 0);
  std::vector<int> pending, batch, fresh;
  // Provisional samples are evaluated in batches of at least this many (parallel work).
  constexpr int kMinBatch = 16;
  std::vector<int> elite;
  elite.reserve(static_cast<std::size_t>(eliteTarget));

  const Eigen::VectorXd resolution = kResolution * problem.initialCovariance.diagonal();
  MixtureFitOptions fitOptions;
  fitOptions.maxIterations = 100;
  fitOptions.tolerance = 1e-6;
  fitOptions.covarianceFloor = kCovarianceFloor;

  auto consider = [&](int i) {
    if (result.bestZ.size() == 0 || ranksBefore(evaluations[i], result.best)) {
      result.best = evaluations[i];
      result.bestZ = samples[i];
    }
  };

  // Carried elite: the feasible elite members of the previous iteration, kept (with their
  // evaluations) in samples[0, carried) of the next one, so that only N − carried samples
  // are drawn and evaluated and the elite is the best of all samples seen recently.
  int carried = 0;
  std::vector<Eigen::VectorXd> carriedZ;
  std::vector<Evaluation> carriedE;

  bool finished = false;
  for (int j = 0; j < s.maxIterations && !finished; ++j) {
    if (stop.stop_requested()) {
      result.status = CrossEntropyStatus::Cancelled;
      finished = true;
      break;
    }
    carried = static_cast<int>(carriedZ.size());
    for (int i = 0; i < carried; ++i) {
      samples[i] = carriedZ[i];
      evaluations[i] = carriedE[i];
      done[i] = 1;
    }
    fresh.assign(all.begin() + carried, all.end());
    // 1. Sample sequentially with the one generator, and project.
    for (int i = carried; i < N; ++i) {
      Eigen::VectorXd& z = samples[i];
      const int k = current.sample(rng, z);
      if (problem.project) {
        problem.project(z, current.mean(k));
        if (z.size() != n) {
          throw InvalidInput("problem.project", "changed the sample's dimension");
        }
      }
    }
    // 2. Evaluate in parallel: screen every sample, then evaluate the provisional ones
    // that can still enter the elite, in order of screened cost.
    bool complete = pool.evaluate(samples, fresh, true, evaluations, done, stop);
    for (int i = carried; i < N; ++i) {
      if (done[i]) {
        evaluations[i] = sanitize(evaluations[i], samples[i]);
      }
    }
    if (complete) {
      pending.clear();
      int feasibleSoFar = 0;
      for (int i = carried; i < N; ++i) {
        pending.push_back(i);
        feasibleSoFar += evaluations[i].feasible() ? 1 : 0;
      }
      std::erase_if(pending, [&](int i) { return !evaluations[i].provisional; });
      std::sort(pending.begin(), pending.end(), [&](int a, int b) {
        return evaluations[a].cost < evaluations[b].cost ||
               (evaluations[a].cost == evaluations[b].cost && a < b);
      });
      // Carried samples (ascending cost) count towards the elite once they beat the
      // screened cost of the next provisional sample.
      int carriedBelow = 0;
      auto enough = [&](std::size_t next) {
        while (carriedBelow < carried &&
               evaluations[carriedBelow].cost <= evaluations[pending[next]].cost) {
          ++carriedBelow;
        }
        return feasibleSoFar + carriedBelow >= eliteTarget;
      };
      std::size_t next = 0;
      while (complete && next < pending.size() && !enough(next)) {
        const auto size = static_cast<std::size_t>(
            std::max(kMinBatch, eliteTarget - feasibleSoFar - carriedBelow));
        batch.assign(
            pending.begin() + static_cast<std::ptrdiff_t>(next),
            pending.begin() + static_cast<std::ptrdiff_t>(std::min(pending.size(), next + size)));
        next += batch.size();
        complete = pool.evaluate(samples, batch, false, evaluations, done, stop);
        for (const int i : batch) {
          if (done[i]) {
            evaluations[i] = sanitize(evaluations[i], samples[i]);
            evaluations[i].provisional = false;
            feasibleSoFar += evaluations[i].feasible() ? 1 : 0;
          } else {
            done[i] = 1;  // keeps its provisional screen result
          }
        }
      }
    }
    if (!complete) {
      for (int i = 0; i < N; ++i) {
        if (done[i]) {
          consider(i);
        }
      }
      result.status = CrossEntropyStatus::Cancelled;
      finished = true;
      break;
    }
    // 3. Rank.
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      const Evaluation& A = evaluations[a];
      const Evaluation& B = evaluations[b];
      if (ranksBefore(A, B)) {
        return true;
      }
      if (ranksBefore(B, A)) {
        return false;
      }
      return a < b;
    });
    consider(order[0]);
    int feasible = 0;
    while (feasible < N && evaluations[order[feasible]].feasible()) {
      ++feasible;
    }

    // 4. Elite (with the documented fallback).
    CrossEntropyStatistics st;
    st.iteration = j;
    st.feasibleFraction = static_cast<double>(feasible) / N;
    st.iterationBestCost = feasible > 0 ? evaluations[order[0]].cost : kInf;
    st.infeasible = feasible < s.minElite;
    elite.clear();
    const int wanted = st.infeasible ? eliteTarget : std::min(eliteTarget, feasible);
    for (int r = 0; r < N && static_cast<int>(elite.size()) < wanted; ++r) {
      const int i = order[r];
      if (std::isinf(evaluations[i].violation)) {
        break;  // invalid samples rank last
      }
      elite.push_back(i);
    }
    st.eliteSize = static_cast<int>(elite.size());
    carriedZ.clear();
    carriedE.clear();
    for (const int i : elite) {
      if (evaluations[i].feasible()) {  // ranked first, so the carried are ascending
        carriedZ.push_back(samples[i]);
        carriedE.push_back(evaluations[i]);
      }
    }
    st.eliteThreshold = elite.empty() ? kInf : evaluations[elite.back()].cost;

    // 5.–6. Refit on the elite and smooth.
    GaussianMixture next = current;
    if (!elite.empty()) {
      Eigen::MatrixXd data(static_cast<Eigen::Index>(elite.size()), n);
      for (std::size_t r = 0; r < elite.size(); ++r) {
        data.row(static_cast<Eigen::Index>(r)) = samples[elite[r]].transpose();
      }
      const int m = static_cast<int>(elite.size());
      fitOptions.seed = iterationSeed(s.seed, j);
      MixtureFitResult fit;
      bool identity = false;
      if (s.components == 0) {
        // Figueiredo–Jain chooses K and the starting point; EM then gives the
        // maximum-likelihood parameters (the MML weight update, w ∝ max(0, Σr − N/2), is
        // biased against small components and would make CE drop modes).
        const MixtureFitResult selected =
            fitAdaptive(data, std::min(s.maxComponents, m), fitOptions);
        fit = fitEm(data, selected.mixture, fitOptions);
      } else if (current.components() == s.components) {
        fit = fitEm(data, current, fitOptions);
        identity = true;
      } else {
        fit = fitEm(data, std::min(s.components, m), fitOptions);
      }
      next = smooth(withResolution(fit.mixture, resolution), current,
                    st.infeasible ? 1.0 : s.smoothing, identity);
    }
    st.klDivergence = klDivergence(current, next);
    st.components = next.components();
    st.bestCost = result.feasible() ? result.best.cost : kInf;
    st.elapsedSeconds = std::chrono::duration<double>(Clock::now() - start).count();
    current = std::move(next);
    result.statistics.push_back(st);
    result.iterations = j + 1;

    if (observer_) {
      const CrossEntropyIteration it{result.statistics.back(),
                                     samples,
                                     evaluations,
                                     elite,
                                     result.bestZ,
                                     result.best,
                                     current};
      observer_(it);
    }
    // 7. Stop?
    if (!elite.empty() && result.feasible() && st.klDivergence < s.klTolerance) {
      result.status = CrossEntropyStatus::Converged;
      finished = true;
    }
  }
  if (!finished) {
    result.status =
        result.feasible() ? CrossEntropyStatus::MaxIterations : CrossEntropyStatus::NoFeasible;
  }
  result.mixture = std::move(current);
  return result;
}

}  // namespace cubeplan::planner
