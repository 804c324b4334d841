#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <stop_token>
#include <thread>
#include <vector>

#include "planner/cross_entropy.hpp"
#include "planner/errors.hpp"

namespace planner = cubeplan::planner;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using planner::CrossEntropyOptimizer;
using planner::CrossEntropyProblem;
using planner::CrossEntropySettings;
using planner::CrossEntropyStatus;
using planner::Evaluation;

namespace {

CrossEntropyProblem makeProblem(int n, double sigma, std::function<Evaluation(const VectorXd&)> f) {
  CrossEntropyProblem p;
  p.initialMean = VectorXd::Zero(n);
  p.initialCovariance = sigma * sigma * MatrixXd::Identity(n, n);
  p.makeEvaluator = planner::evaluatorFromFunction(std::move(f));
  return p;
}

VectorXd target10() {
  VectorXd t(10);
  t << 1.0, -0.5, 2.0, 0.3, -1.5, 0.8, 0.0, -2.0, 1.2, 0.6;
  return t;
}

Evaluation quadratic10(const VectorXd& z) {
  VectorXd c(10);
  c << 1, 2, 3, 4, 5, 1, 2, 3, 4, 5;
  return {(c.array() * (z - target10()).array().square()).sum(), 0.0};
}

// Two equally good minima at (±3, 0).
Evaluation twoWells(const VectorXd& z) {
  const double a = (z - (VectorXd(2) << -3, 0).finished()).squaredNorm();
  const double b = (z - (VectorXd(2) << 3, 0).finished()).squaredNorm();
  return {std::min(a, b), 0.0};
}

// Feasible set: a disc of radius 0.3 around (3, −1), which N(0, I) almost never hits;
// cost z0 (the best lies near the disc's left edge).
const VectorXd kDiscCentre = (VectorXd(2) << 3, -1).finished();
CrossEntropyProblem discProblem() {
  return makeProblem(2, 1.0, [](const VectorXd& z) {
    return Evaluation{z[0], std::max(0.0, (z - kDiscCentre).norm() - 0.3)};
  });
}

template <class F>
std::string fieldOf(F&& f) {
  try {
    f();
  } catch (const planner::InvalidInput& e) {
    return e.field();
  }
  return "(no throw)";
}

/// An evaluator with per-thread scratch: counts its own calls, no locking.
struct CountingEvaluator final : planner::SampleEvaluator {
  explicit CountingEvaluator(std::atomic<int>* created) { ++*created; }
  Evaluation evaluate(const VectorXd& z) override {
    ++calls;
    scratch = z;  // mutable per-thread data
    return quadratic10(scratch);
  }
  VectorXd scratch;
  int calls = 0;
};

}  // namespace

TEST(CrossEntropy, MinimisesASmoothQuadraticIn10D) {
  CrossEntropySettings s;
  s.samples = 400;
  s.maxIterations = 40;
  s.threads = 2;
  const CrossEntropyOptimizer ce(s);
  const planner::CrossEntropyResult r = ce.run(makeProblem(10, 2.0, quadratic10));
  // On a smooth cost the KL between successive estimates stays at its sampling-noise
  // level (≈ 0.1 for n = 10 and 40 elite samples), so the run ends on maxIterations.
  EXPECT_EQ(r.status, CrossEntropyStatus::MaxIterations) << planner::toString(r.status);
  EXPECT_EQ(r.iterations, 40);
  ASSERT_TRUE(r.feasible());
  EXPECT_LT((r.bestZ - target10()).norm(), 0.02);
  EXPECT_LT(r.best.cost, 1e-3);
  EXPECT_LT((r.mixture.mean(0) - target10()).norm(), 0.02);
  ASSERT_EQ(static_cast<int>(r.statistics.size()), r.iterations);
  for (std::size_t j = 1; j < r.statistics.size(); ++j) {
    EXPECT_LE(r.statistics[j].bestCost, r.statistics[j - 1].bestCost);  // any-time best
    EXPECT_GE(r.statistics[j].elapsedSeconds, r.statistics[j - 1].elapsedSeconds);
  }
  EXPECT_EQ(r.statistics.front().eliteSize, 40);
  EXPECT_DOUBLE_EQ(r.statistics.front().feasibleFraction, 1.0);
  EXPECT_LT(r.statistics.back().eliteThreshold, 1e-3 * r.statistics.front().eliteThreshold);
}

TEST(CrossEntropy, TheFeasibleEliteIsCarriedIntoTheNextIteration) {
  CrossEntropySettings s;
  s.samples = 100;
  s.maxIterations = 6;
  s.klTolerance = 0.0;
  s.threads = 2;
  std::atomic<int> evaluations{0};
  std::vector<VectorXd> previousElite;
  std::vector<Evaluation> previousValues;
  double previousThreshold = std::numeric_limits<double>::infinity();
  CrossEntropyOptimizer ce(s);
  ce.setObserver([&](const planner::CrossEntropyIteration& it) {
    // The previous elite (all feasible here) opens this iteration's samples, best first,
    // with the same evaluations; the elite is the best of them and the new samples, so
    // its threshold never rises.
    ASSERT_LE(previousElite.size(), it.samples.size());
    for (std::size_t i = 0; i < previousElite.size(); ++i) {
      EXPECT_EQ(it.samples[i], previousElite[i]);
      EXPECT_EQ(it.evaluations[i].cost, previousValues[i].cost);
    }
    EXPECT_LE(it.statistics.eliteThreshold, previousThreshold);
    previousThreshold = it.statistics.eliteThreshold;
    previousElite.clear();
    previousValues.clear();
    for (const int i : it.elite) {
      previousElite.push_back(it.samples[static_cast<std::size_t>(i)]);
      previousValues.push_back(it.evaluations[static_cast<std::size_t>(i)]);
    }
  });
  const planner::CrossEntropyResult r = ce.run(makeProblem(10, 2.0, [&](const VectorXd& z) {
    ++evaluations;
    return quadratic10(z);
  }));
  EXPECT_EQ(r.iterations, 6);
  EXPECT_EQ(evaluations.load(), 100 + 5 * 90);  // carried samples are not evaluated again
  for (std::size_t j = 1; j < r.statistics.size(); ++j) {
    EXPECT_LE(r.statistics[j].eliteThreshold, r.statistics[j - 1].eliteThreshold);
  }
}

TEST(CrossEntropy, StopsWhenTheDistributionSettles) {
  // A flat-bottomed bowl: once the samples lie inside the flat disc the elite is an
  // arbitrary subset, the distribution stops moving and KL(p_{j−1} ‖ p_j) → noise level.
  CrossEntropySettings s;
  s.samples = 4000;
  s.maxIterations = 60;
  s.klTolerance = 0.01;
  s.threads = 2;
  const planner::CrossEntropyResult r =
      CrossEntropyOptimizer(s).run(makeProblem(2, 3.0, [](const VectorXd& z) {
        return Evaluation{std::max(0.0, (z - VectorXd::Constant(2, 1.0)).squaredNorm() - 0.25),
                          0.0};
      }));
  EXPECT_EQ(r.status, CrossEntropyStatus::Converged) << planner::toString(r.status);
  EXPECT_LT(r.iterations, 60);
  EXPECT_LT(r.statistics.back().klDivergence, 0.01);
  EXPECT_EQ(r.best.cost, 0.0);
}

TEST(CrossEntropy, FindsBothModesOfATwoWellFunction) {
  const VectorXd left = (VectorXd(2) << -3, 0).finished();
  const VectorXd right = (VectorXd(2) << 3, 0).finished();
  for (int components : {2, 0}) {
    SCOPED_TRACE("components = " + std::to_string(components));
    CrossEntropySettings s;
    s.samples = 1000;
    s.maxIterations = 12;
    s.components = components;
    s.maxComponents = 4;
    s.threads = 2;
    int maxSeen = 0;
    CrossEntropyOptimizer ce(s);
    ce.setObserver([&](const planner::CrossEntropyIteration& it) {
      maxSeen = std::max(maxSeen, it.statistics.components);
    });
    const planner::CrossEntropyResult r = ce.run(makeProblem(2, 3.0, twoWells));
    ASSERT_TRUE(r.feasible());
    EXPECT_LT(r.best.cost, 1e-3);
    EXPECT_GE(maxSeen, 2);
    if (components == 2) {
      EXPECT_EQ(maxSeen, 2);
    }
    const planner::GaussianMixture& m = r.mixture;
    ASSERT_GE(m.components(), 2);
    // A component of substantial weight sits at each minimum.
    for (const VectorXd& mode : {left, right}) {
      double weightNear = 0.0;
      for (int k = 0; k < m.components(); ++k) {
        if ((m.mean(k) - mode).norm() < 0.1) {
          weightNear += m.weight(k);
        }
      }
      EXPECT_GT(weightNear, 0.1) << "mode " << mode.transpose();
    }
  }
}

TEST(CrossEntropy, ResultsDoNotDependOnTheThreadCount) {
  for (int components : {1, 0}) {
    CrossEntropySettings s;
    s.samples = 300;
    s.maxIterations = 8;
    s.components = components;
    s.seed = 12345;
    std::vector<planner::CrossEntropyResult> results;
    for (int threads : {1, 2, 4}) {
      s.threads = threads;
      results.push_back(CrossEntropyOptimizer(s).run(makeProblem(2, 3.0, [](const VectorXd& z) {
        Evaluation e = twoWells(z);
        e.violation = std::max(0.0, z[1] - 0.5);  // some samples infeasible
        return e;
      })));
    }
    for (std::size_t t = 1; t < results.size(); ++t) {
      const auto& a = results[0];
      const auto& b = results[t];
      EXPECT_EQ(a.status, b.status);
      EXPECT_EQ(a.bestZ, b.bestZ);
      EXPECT_EQ(a.best.cost, b.best.cost);
      ASSERT_EQ(a.statistics.size(), b.statistics.size());
      for (std::size_t j = 0; j < a.statistics.size(); ++j) {
        const auto& x = a.statistics[j];
        const auto& y = b.statistics[j];
        EXPECT_EQ(x.bestCost, y.bestCost);
        EXPECT_EQ(x.iterationBestCost, y.iterationBestCost);
        EXPECT_EQ(x.eliteThreshold, y.eliteThreshold);
        EXPECT_EQ(x.feasibleFraction, y.feasibleFraction);
        EXPECT_EQ(x.eliteSize, y.eliteSize);
        EXPECT_EQ(x.components, y.components);
        EXPECT_EQ(x.klDivergence, y.klDivergence);
      }
      ASSERT_EQ(a.mixture.components(), b.mixture.components());
      for (int k = 0; k < a.mixture.components(); ++k) {
        EXPECT_EQ(a.mixture.mean(k), b.mixture.mean(k));
        EXPECT_EQ(a.mixture.covariance(k), b.mixture.covariance(k));
      }
    }
  }
}

TEST(CrossEntropy, ConstrainedOptimumLiesOnTheBoundary) {
  // min ‖z − (2, 2)‖² subject to z0 + z1 ≤ 2: the optimum (1, 1) is on the boundary.
  CrossEntropySettings s;
  s.samples = 500;
  s.maxIterations = 60;
  s.klTolerance = 1e-5;
  s.threads = 2;
  const VectorXd target = (VectorXd(2) << 2, 2).finished();
  int infeasibleSeen = 0;
  CrossEntropyOptimizer ce(s);
  ce.setObserver([&](const planner::CrossEntropyIteration& it) {
    for (int i : it.elite) {
      infeasibleSeen += it.evaluations[i].feasible() ? 0 : 1;
    }
  });
  const planner::CrossEntropyResult r = ce.run(makeProblem(2, 1.0, [&](const VectorXd& z) {
    return Evaluation{(z - target).squaredNorm(), std::max(0.0, z[0] + z[1] - 2.0)};
  }));
  ASSERT_TRUE(r.feasible());
  EXPECT_EQ(infeasibleSeen, 0);  // enough feasible samples: infeasible ones are discarded
  EXPECT_LE(r.bestZ[0] + r.bestZ[1], 2.0);
  EXPECT_GT(r.bestZ[0] + r.bestZ[1], 2.0 - 0.02);
  EXPECT_LT((r.bestZ - VectorXd::Ones(2)).norm(), 0.05);
  EXPECT_NEAR(r.best.cost, 2.0, 0.05);
}

TEST(CrossEntropy, InfeasibleStartFallsBackToLeastViolationAndReachesFeasibility) {
  const VectorXd& centre = kDiscCentre;
  CrossEntropySettings s;
  s.samples = 300;
  s.maxIterations = 50;
  s.threads = 2;
  int firstFeasible = -1;
  CrossEntropyOptimizer ce(s);
  ce.setObserver([&](const planner::CrossEntropyIteration& it) {
    if (firstFeasible < 0 && it.best.feasible()) {
      firstFeasible = it.statistics.iteration;
    }
  });
  const planner::CrossEntropyResult r = ce.run(discProblem());
  ASSERT_FALSE(r.statistics.empty());
  EXPECT_TRUE(r.statistics.front().infeasible);
  EXPECT_EQ(r.statistics.front().eliteSize, 30);  // filled with the least violation
  EXPECT_EQ(r.statistics.front().bestCost, std::numeric_limits<double>::infinity());
  EXPECT_TRUE(r.feasible()) << planner::toString(r.status);
  EXPECT_NE(r.status, CrossEntropyStatus::NoFeasible);
  EXPECT_LE((r.bestZ - centre).norm(), 0.3);
  EXPECT_GE(firstFeasible, 0);
  EXPECT_FALSE(r.statistics.back().infeasible);
  // Minimising z0 inside the disc: the best lies near its left edge.
  EXPECT_LT(r.bestZ[0], centre[0] - 0.25);

  // A problem with no feasible point reports NoFeasible with the least violation found.
  s.maxIterations = 3;
  const planner::CrossEntropyResult none =
      CrossEntropyOptimizer(s).run(makeProblem(2, 1.0, [](const VectorXd& z) {
        return Evaluation{0.0, 1.0 + z.squaredNorm()};
      }));
  EXPECT_EQ(none.status, CrossEntropyStatus::NoFeasible);
  EXPECT_FALSE(none.feasible());
  EXPECT_GT(none.best.violation, 1.0);
  EXPECT_NEAR(none.best.violation, 1.0, 0.05);
}

TEST(CrossEntropy, StopTokenCancelsPromptlyAndReturnsTheBestSoFar) {
  using Clock = std::chrono::steady_clock;
  CrossEntropySettings s;
  s.samples = 1000;
  s.threads = 2;
  // ~2 ms per sample: one iteration takes ~1 s on two threads.
  auto slow = [](const VectorXd& z) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    return twoWells(z);
  };
  std::stop_source source;
  std::atomic<Clock::time_point::rep> requestedAt{0};
  std::jthread canceller([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(60));
    requestedAt = Clock::now().time_since_epoch().count();
    source.request_stop();
  });
  const planner::CrossEntropyResult r =
      CrossEntropyOptimizer(s).run(makeProblem(2, 3.0, slow), source.get_token());
  const auto returned = Clock::now();
  canceller.join();
  const auto latency = returned - Clock::time_point(Clock::duration(requestedAt.load()));
  EXPECT_EQ(r.status, CrossEntropyStatus::Cancelled);
  EXPECT_LT(std::chrono::duration<double>(latency).count(), 0.25);  // generous: loaded CI
  EXPECT_EQ(r.iterations, 0);
  ASSERT_TRUE(r.feasible());  // samples evaluated before the stop count
  EXPECT_EQ(r.best.cost, twoWells(r.bestZ).cost);

  // A stop requested from the observer ends the run after that iteration.
  std::stop_source fromObserver;
  CrossEntropySettings fast;
  fast.samples = 200;
  fast.threads = 2;
  CrossEntropyOptimizer ce(fast);
  double bestAtStop = 0.0;
  ce.setObserver([&](const planner::CrossEntropyIteration& it) {
    if (it.statistics.iteration == 2) {
      bestAtStop = it.best.cost;
      fromObserver.request_stop();
    }
  });
  const planner::CrossEntropyResult r2 =
      ce.run(makeProblem(2, 3.0, twoWells), fromObserver.get_token());
  EXPECT_EQ(r2.status, CrossEntropyStatus::Cancelled);
  EXPECT_EQ(r2.iterations, 3);
  EXPECT_EQ(r2.best.cost, bestAtStop);
}

TEST(CrossEntropy, ObserverProjectionAndPerThreadEvaluators) {
  CrossEntropySettings s;
  s.samples = 100;
  s.maxIterations = 3;
  s.klTolerance = 0.0;
  s.threads = 3;
  std::atomic<int> created{0};
  CrossEntropyProblem p;
  p.initialMean = VectorXd::Ones(10);
  p.initialCovariance = MatrixXd::Identity(10, 10);
  p.makeEvaluator = [&]() -> std::unique_ptr<planner::SampleEvaluator> {
    return std::make_unique<CountingEvaluator>(&created);
  };
  int projected = 0;
  p.project = [&](VectorXd& z, const VectorXd& componentMean) {
    ++projected;
    EXPECT_EQ(componentMean.size(), 10);
    z.head(4).normalize();  // e.g. a quaternion block
  };
  int calls = 0;
  CrossEntropyOptimizer ce(s);
  ce.setObserver([&](const planner::CrossEntropyIteration& it) {
    EXPECT_EQ(it.statistics.iteration, calls++);
    ASSERT_EQ(it.samples.size(), 100u);
    ASSERT_EQ(it.evaluations.size(), 100u);
    ASSERT_EQ(it.elite.size(), 10u);
    for (const VectorXd& z : it.samples) {
      EXPECT_NEAR(z.head(4).norm(), 1.0, 1e-12);
    }
    for (std::size_t e = 1; e < it.elite.size(); ++e) {
      EXPECT_LE(it.evaluations[it.elite[e - 1]].cost, it.evaluations[it.elite[e]].cost);
    }
    EXPECT_EQ(it.statistics.eliteThreshold, it.evaluations[it.elite.back()].cost);
    EXPECT_LE(it.best.cost, it.evaluations[it.elite.front()].cost);
    EXPECT_EQ(it.best.cost, quadratic10(it.bestZ).cost);
    EXPECT_EQ(it.statistics.components, it.mixture.components());
  });
  const planner::CrossEntropyResult r = ce.run(p);
  EXPECT_EQ(created.load(), 3);
  EXPECT_EQ(calls, 3);
  EXPECT_EQ(projected, 100 + 90 + 90);  // the 10 carried elite samples are not drawn again
  EXPECT_EQ(r.status, CrossEntropyStatus::MaxIterations);
}

TEST(CrossEntropy, EvaluatorExceptionsPropagate) {
  CrossEntropySettings s;
  s.samples = 200;
  s.threads = 3;
  EXPECT_THROW(CrossEntropyOptimizer(s).run(makeProblem(2, 1.0,
                                                        [](const VectorXd& z) -> Evaluation {
                                                          if (z[0] > 1.5) {
                                                            throw std::runtime_error("boom");
                                                          }
                                                          return {z[0], 0.0};
                                                        })),
               std::runtime_error);
  // Non-finite costs rank last instead of poisoning the fit.
  const planner::CrossEntropyResult r =
      CrossEntropyOptimizer(s).run(makeProblem(2, 1.0, [](const VectorXd& z) {
        return Evaluation{z[0] > 0 ? std::nan("") : z.squaredNorm(), 0.0};
      }));
  ASSERT_TRUE(r.feasible());
  EXPECT_LE(r.bestZ[0], 0.0);
}

TEST(CrossEntropy, BadSettingsAndProblemsThrowNamingTheField) {
  auto field = [](auto mutate) {
    CrossEntropySettings s;
    mutate(s);
    return fieldOf([&] { CrossEntropyOptimizer ce(s); });
  };
  EXPECT_EQ(field([](auto& s) { s.samples = 1; }), "planner.samples");
  EXPECT_EQ(field([](auto& s) { s.eliteFraction = 0.0; }), "planner.elite_fraction");
  EXPECT_EQ(field([](auto& s) { s.eliteFraction = 1.5; }), "planner.elite_fraction");
  EXPECT_EQ(field([](auto& s) { s.eliteFraction = std::nan(""); }), "planner.elite_fraction");
  EXPECT_EQ(field([](auto& s) { s.maxIterations = 0; }), "planner.max_iterations");
  EXPECT_EQ(field([](auto& s) { s.klTolerance = -1e-3; }), "planner.kl_tolerance");
  EXPECT_EQ(field([](auto& s) { s.smoothing = 0.0; }), "planner.smoothing");
  EXPECT_EQ(field([](auto& s) { s.smoothing = 1.1; }), "planner.smoothing");
  EXPECT_EQ(field([](auto& s) { s.components = -1; }), "planner.components");
  EXPECT_EQ(field([](auto& s) { s.components = 101; }), "planner.components");
  EXPECT_EQ(field([](auto& s) { s.maxComponents = 0; }), "planner.max_components");
  EXPECT_EQ(field([](auto& s) { s.minElite = 0; }), "planner.min_elite");
  EXPECT_EQ(field([](auto& s) { s.minElite = 101; }), "planner.min_elite");
  EXPECT_EQ(field([](auto& s) { s.threads = -2; }), "planner.threads");
  EXPECT_EQ(field([](auto&) {}), "(no throw)");

  const CrossEntropyOptimizer ce;
  CrossEntropyProblem p = makeProblem(2, 1.0, twoWells);
  p.initialMean = VectorXd();
  EXPECT_EQ(fieldOf([&] { ce.run(p); }), "problem.initial_mean");
  p = makeProblem(2, 1.0, twoWells);
  p.initialCovariance(0, 1) = p.initialCovariance(1, 0) = 2.0;  // indefinite
  EXPECT_EQ(fieldOf([&] { ce.run(p); }), "problem.initial_covariance");
  p = makeProblem(2, 1.0, twoWells);
  p.makeEvaluator = nullptr;
  EXPECT_EQ(fieldOf([&] { ce.run(p); }), "problem.make_evaluator");
  p.makeEvaluator = [] { return std::unique_ptr<planner::SampleEvaluator>(); };
  EXPECT_EQ(fieldOf([&] { ce.run(p); }), "problem.make_evaluator");
}

namespace {

// Screens with the exact cost (provisional for z₀ ≥ −1, else infeasible with the same
// violation evaluate() gives); evaluate() is the constrained quadratic and counts calls.
class ScreenedQuadratic final : public planner::SampleEvaluator {
 public:
  explicit ScreenedQuadratic(std::atomic<int>* fullCalls) : fullCalls_(fullCalls) {}
  static Evaluation exact(const VectorXd& z) {
    Evaluation e = quadratic10(z);
    e.violation = z[0] < -1.0 ? -1.0 - z[0] : 0.0;
    return e;
  }
  Evaluation screen(const VectorXd& z) override {
    Evaluation e = exact(z);
    e.provisional = e.violation <= 0.0;
    return e;
  }
  Evaluation evaluate(const VectorXd& z) override {
    ++*fullCalls_;
    return exact(z);
  }

 private:
  std::atomic<int>* fullCalls_;
};

}  // namespace

TEST(CrossEntropy, ScreenedSamplesAreEvaluatedInCostOrderOnlyUntilTheEliteIsFull) {
  CrossEntropySettings s;
  s.samples = 200;
  s.maxIterations = 8;
  s.klTolerance = 0.0;
  s.seed = 5;
  auto run = [&](bool screened, int threads, std::atomic<int>& calls) {
    CrossEntropySettings t = s;
    t.threads = threads;
    CrossEntropyProblem p = makeProblem(10, 2.0, ScreenedQuadratic::exact);
    if (screened) {
      p.makeEvaluator = [&calls]() -> std::unique_ptr<planner::SampleEvaluator> {
        return std::make_unique<ScreenedQuadratic>(&calls);
      };
    }
    return CrossEntropyOptimizer(t).run(p);
  };
  std::atomic<int> plainCalls{0}, oneCalls{0}, twoCalls{0};
  const auto plain = run(false, 2, plainCalls);
  const auto one = run(true, 1, oneCalls);
  const auto two = run(true, 2, twoCalls);
  // The screened cost is exact here, so the elite, and so every iteration, is the same.
  ASSERT_TRUE(plain.feasible());
  EXPECT_EQ(one.bestZ, plain.bestZ);
  EXPECT_EQ(one.best.cost, plain.best.cost);
  EXPECT_EQ(two.bestZ, one.bestZ);
  EXPECT_EQ(oneCalls.load(), twoCalls.load());
  for (std::size_t j = 0; j < plain.statistics.size(); ++j) {
    EXPECT_EQ(one.statistics[j].eliteThreshold, plain.statistics[j].eliteThreshold) << j;
  }
  // Only the samples needed for the elite (⌈ρN⌉ = 20, batches of at least 16) were
  // evaluated in full: far fewer than the 8 × 200 screened.
  EXPECT_LE(oneCalls.load(), 8 * 40);
  EXPECT_GE(oneCalls.load(), 8 * 20);
}

// evaluateAll screens every sample and fully evaluates only those the screen left
// provisional: results are final (none provisional), the screen's verdict stands for the
// samples it rejected, and evaluate() is not called for them.
TEST(CrossEntropy, EvaluateAllScreensFirst) {
  class Screening final : public planner::SampleEvaluator {
   public:
    explicit Screening(std::atomic<int>* full) : full_(full) {}
    Evaluation screen(const VectorXd& z) override {
      Evaluation e{z[0], z[0] < 1.0 ? 0.0 : z[0]};  // infeasible from 1 on
      e.provisional = e.violation <= 0.0;
      return e;
    }
    Evaluation evaluate(const VectorXd& z) override {
      ++*full_;
      return {2.0 * z[0], 0.0};
    }

   private:
    std::atomic<int>* full_;
  };
  std::vector<VectorXd> samples;
  for (int i = 0; i < 20; ++i) {
    samples.push_back(VectorXd::Constant(1, 0.1 * i));
  }
  for (const int threads : {1, 2}) {
    std::atomic<int> full{0};
    const auto values = planner::evaluateAll(samples, threads, [&]() {
      return std::unique_ptr<planner::SampleEvaluator>(new Screening(&full));
    });
    ASSERT_TRUE(values.has_value());
    EXPECT_EQ(full.load(), 10);  // samples 0.0 … 0.9
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const Evaluation& e = (*values)[i];
      EXPECT_FALSE(e.provisional) << "sample " << i;
      if (i < 10) {
        EXPECT_TRUE(e.feasible());
        EXPECT_DOUBLE_EQ(e.cost, 0.2 * static_cast<double>(i));  // evaluate()'s cost
      } else {
        EXPECT_DOUBLE_EQ(e.violation, 0.1 * static_cast<double>(i));  // the screen's
      }
    }
  }
}

// evaluateAll (used to rank candidate means of p_0 before a run): every sample's own
// evaluation in sample order whatever the thread count, one evaluator per worker, nullopt
// on a stop requested before the end, an evaluator's exception rethrown.
TEST(CrossEntropy, EvaluateAllInParallel) {
  std::vector<VectorXd> samples;
  for (int i = 0; i < 37; ++i) {
    samples.push_back(VectorXd::Constant(10, 0.1 * i));
  }
  for (const int threads : {1, 2, 5}) {
    std::atomic<int> created{0};
    const auto values = planner::evaluateAll(samples, threads, [&]() {
      return std::unique_ptr<planner::SampleEvaluator>(new CountingEvaluator(&created));
    });
    ASSERT_TRUE(values.has_value());
    ASSERT_EQ(values->size(), samples.size());
    for (std::size_t i = 0; i < samples.size(); ++i) {
      EXPECT_EQ((*values)[i].cost, quadratic10(samples[i]).cost) << "sample " << i;
    }
    EXPECT_EQ(created.load(), threads);
  }
  std::stop_source stopped;
  stopped.request_stop();
  EXPECT_FALSE(planner::evaluateAll(samples, 2, planner::evaluatorFromFunction(quadratic10),
                                    stopped.get_token())
                   .has_value());
  EXPECT_THROW((void)planner::evaluateAll(
                   samples, 2, planner::evaluatorFromFunction([](const VectorXd& z) -> Evaluation {
                     if (z[0] > 2.0) {
                       throw std::runtime_error("boom");
                     }
                     return {z[0], 0.0};
                   })),
               std::runtime_error);
  EXPECT_EQ(fieldOf([&] {
              (void)planner::evaluateAll(samples, -1, planner::evaluatorFromFunction(quadratic10));
            }),
            "planner.threads");
}

// Step 6: an iteration whose elite is the infeasible fallback is not smoothed (p_j is the
// fit: its mean is the elite's mean), a feasible one is (p_j's mean lies α of the way from
// p_{j−1}'s mean to the elite's). K = 1, so the fit's mean is exactly the elite's mean.
TEST(CrossEntropy, NoSmoothingAfterAnInfeasibleIteration) {
  CrossEntropySettings s;
  s.samples = 300;
  s.maxIterations = 30;
  s.smoothing = 0.5;
  s.klTolerance = 0.0;
  s.threads = 2;
  VectorXd previousMean = VectorXd::Zero(2);  // μ0
  int infeasibleSeen = 0, feasibleSeen = 0;
  CrossEntropyOptimizer ce(s);
  ce.setObserver([&](const planner::CrossEntropyIteration& it) {
    VectorXd eliteMean = VectorXd::Zero(2);
    for (const int i : it.elite) {
      eliteMean += it.samples[static_cast<std::size_t>(i)];
    }
    eliteMean /= static_cast<double>(it.elite.size());
    const VectorXd mean = it.mixture.mean(0);
    if (it.statistics.infeasible) {
      ++infeasibleSeen;
      EXPECT_LT((mean - eliteMean).norm(), 1e-9) << "iteration " << it.statistics.iteration;
    } else {
      ++feasibleSeen;
      EXPECT_LT((mean - (0.5 * eliteMean + 0.5 * previousMean)).norm(), 1e-9)
          << "iteration " << it.statistics.iteration;
    }
    previousMean = mean;
  });
  const planner::CrossEntropyResult r = ce.run(discProblem());
  EXPECT_TRUE(r.feasible());
  EXPECT_GT(infeasibleSeen, 0);
  EXPECT_GT(feasibleSeen, 0);
}
