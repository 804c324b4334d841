#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "planner/errors.hpp"
#include "planner/gaussian_mixture.hpp"

namespace planner = cubeplan::planner;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using planner::GaussianMixture;

namespace {

MatrixXd drawRows(const GaussianMixture& m, int count, std::uint64_t seed,
                  std::vector<int>* labels = nullptr) {
  std::mt19937_64 rng(seed);
  MatrixXd X(count, m.dimension());
  VectorXd x;
  for (int i = 0; i < count; ++i) {
    const int k = m.sample(rng, x);
    if (labels) {
      labels->push_back(k);
    }
    X.row(i) = x.transpose();
  }
  return X;
}

MatrixXd cov2(double sx, double sy, double rho) {
  MatrixXd S(2, 2);
  S << sx * sx, rho * sx * sy, rho * sx * sy, sy * sy;
  return S;
}

VectorXd vec2(double x, double y) {
  return (VectorXd(2) << x, y).finished();
}

GaussianMixture threeClusters() {
  return GaussianMixture({0.5, 0.3, 0.2}, {vec2(0, 0), vec2(6, 1), vec2(-2, 7)},
                         {cov2(1.0, 0.7, 0.3), cov2(0.6, 1.2, -0.4), cov2(0.8, 0.8, 0.0)});
}

/// Index of the component of `m` whose mean is nearest to `x`.
int nearest(const GaussianMixture& m, const VectorXd& x) {
  int best = 0;
  for (int k = 1; k < m.components(); ++k) {
    if ((m.mean(k) - x).norm() < (m.mean(best) - x).norm()) {
      best = k;
    }
  }
  return best;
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

}  // namespace

TEST(MixtureVariates, UniformAndNormalAreDeterministicWithTheRightMoments) {
  std::mt19937_64 a(42), b(42);
  VectorXd x(200001), y(200001);  // odd size: the spare of the last pair is dropped
  planner::variates::standardNormal(a, x);
  planner::variates::standardNormal(b, y);
  EXPECT_EQ(x, y);
  EXPECT_NEAR(x.mean(), 0.0, 0.01);
  EXPECT_NEAR((x.array() - x.mean()).square().mean(), 1.0, 0.01);
  EXPECT_NEAR(x.array().pow(4).mean(), 3.0, 0.05);
  double lo = 1.0, hi = 0.0, sum = 0.0;
  for (int i = 0; i < 100000; ++i) {
    const double u = planner::variates::uniform01(a);
    lo = std::min(lo, u);
    hi = std::max(hi, u);
    sum += u;
  }
  EXPECT_GE(lo, 0.0);
  EXPECT_LT(hi, 1.0);
  EXPECT_NEAR(sum / 100000, 0.5, 0.005);
}

TEST(MixtureDensity, SingleGaussianMatchesClosedFormAndMixtureIsStableFarAway) {
  const VectorXd mu = vec2(1.0, -2.0);
  const MatrixXd S = cov2(2.0, 0.5, 0.6);
  const GaussianMixture g = GaussianMixture::gaussian(mu, S);
  const VectorXd x = vec2(0.3, -1.1);
  const double expected = -0.5 * ((x - mu).dot(S.inverse() * (x - mu)) + std::log(S.determinant()) +
                                  2 * std::log(2 * std::numbers::pi));
  EXPECT_NEAR(g.logPdf(x), expected, 1e-12);
  EXPECT_NEAR(g.logDeterminant(0), std::log(S.determinant()), 1e-12);
  EXPECT_TRUE((g.choleskyFactor(0) * g.choleskyFactor(0).transpose()).isApprox(S, 1e-14));

  const GaussianMixture m = threeClusters();
  const VectorXd far = vec2(1e3, -1e3);  // every component density underflows to 0
  const double lp = m.logPdf(far);
  EXPECT_TRUE(std::isfinite(lp));
  double direct = 0.0;
  for (int k = 0; k < 3; ++k) {
    direct += m.weight(k) * std::exp(m.componentLogPdf(k, x));
  }
  EXPECT_NEAR(m.logPdf(x), std::log(direct), 1e-12);
  EXPECT_NEAR(m.meanLogLikelihood(x.transpose()), m.logPdf(x), 1e-12);
}

TEST(MixtureDensity, LikeliestComponentWeighsTheDensities) {
  // Two unit Gaussians at 0 and 4 on a line: the midpoint 2 goes to the heavier one, a
  // point by either mean to that mean's component, and a zero weight never wins.
  const planner::GaussianMixture g({0.3, 0.7},
                                   {VectorXd::Constant(1, 0.0), VectorXd::Constant(1, 4.0)},
                                   {MatrixXd::Identity(1, 1), MatrixXd::Identity(1, 1)});
  EXPECT_EQ(g.likeliestComponent(VectorXd::Constant(1, 2.0)), 1);
  EXPECT_EQ(g.likeliestComponent(VectorXd::Constant(1, 0.1)), 0);
  EXPECT_EQ(g.likeliestComponent(VectorXd::Constant(1, 3.9)), 1);
  const planner::GaussianMixture z({0.0, 1.0},
                                   {VectorXd::Constant(1, 0.0), VectorXd::Constant(1, 4.0)},
                                   {MatrixXd::Identity(1, 1), MatrixXd::Identity(1, 1)});
  EXPECT_EQ(z.likeliestComponent(VectorXd::Constant(1, 0.0)), 1);
  EXPECT_THROW(g.likeliestComponent(VectorXd::Zero(2)), planner::InvalidInput);
}

TEST(MixtureSampling, SampleMomentsMatchTheMixture) {
  const GaussianMixture m = threeClusters();
  const MatrixXd X = drawRows(m, 60000, 3);
  const VectorXd mean = X.colwise().mean().transpose();
  const MatrixXd C = (X.rowwise() - mean.transpose()).transpose() *
                     (X.rowwise() - mean.transpose()) / (X.rows() - 1.0);
  EXPECT_LT((mean - m.overallMean()).norm(), 0.05);
  EXPECT_LT((C - m.overallCovariance()).norm() / m.overallCovariance().norm(), 0.02);
  // Same seed, same samples.
  EXPECT_EQ(drawRows(m, 10, 9), drawRows(m, 10, 9));
}

TEST(MixtureConstruction, RejectsBadInputNamingTheField) {
  const VectorXd mu = vec2(0, 0);
  const MatrixXd I = MatrixXd::Identity(2, 2);
  MatrixXd notPd(2, 2);
  notPd << 1, 2, 2, 1;
  MatrixXd asym(2, 2);
  asym << 1, 0.5, 0, 1;
  EXPECT_EQ(fieldOf([&] { GaussianMixture({-1.0}, {mu}, {I}); }), "mixture.weights");
  EXPECT_EQ(fieldOf([&] { GaussianMixture({0.0}, {mu}, {I}); }), "mixture.weights");
  EXPECT_EQ(fieldOf([&] { GaussianMixture({1.0, 1.0}, {mu}, {I, I}); }), "mixture.means");
  EXPECT_EQ(fieldOf([&] { GaussianMixture({1.0}, {mu}, {notPd}); }), "mixture.covariances");
  EXPECT_EQ(fieldOf([&] { GaussianMixture({1.0}, {mu}, {asym}); }), "mixture.covariances");
  EXPECT_EQ(fieldOf([&] { GaussianMixture({1.0}, {mu}, {MatrixXd::Identity(3, 3)}); }),
            "mixture.covariances");
  const GaussianMixture g = GaussianMixture({2.0, 6.0}, {mu, mu}, {I, I});
  EXPECT_DOUBLE_EQ(g.weight(0), 0.25);  // normalised
  planner::MixtureFitOptions bad;
  bad.covarianceFloor = 0.0;
  EXPECT_EQ(fieldOf([&] { planner::fitEm(MatrixXd::Ones(5, 2), 1, bad); }),
            "mixture_fit.covariance_floor");
  EXPECT_EQ(fieldOf([&] { planner::fitEm(MatrixXd::Ones(5, 2), 6); }), "mixture_fit.components");
  EXPECT_EQ(fieldOf([&] { planner::fitEm(MatrixXd::Ones(5, 2), 1, {}, VectorXd::Ones(4)); }),
            "mixture_fit.weights");
}

TEST(MixtureEm, RecoversAKnownThreeComponentMixture) {
  const GaussianMixture truth = threeClusters();
  const MatrixXd X = drawRows(truth, 3000, 11);
  const planner::MixtureFitResult fit = planner::fitEm(X, 3);
  ASSERT_EQ(fit.mixture.components(), 3);
  EXPECT_TRUE(fit.converged);
  std::vector<bool> used(3, false);
  for (int k = 0; k < 3; ++k) {
    const int j = nearest(fit.mixture, truth.mean(k));
    EXPECT_FALSE(used[j]);
    used[j] = true;
    // Standard error of each coordinate of the mean: σ / √(N w).
    const double count = 3000 * truth.weight(k);
    for (int c = 0; c < 2; ++c) {
      const double se = std::sqrt(truth.covariance(k)(c, c) / count);
      EXPECT_NEAR(fit.mixture.mean(j)[c], truth.mean(k)[c], 4 * se) << "component " << k;
    }
    EXPECT_NEAR(fit.mixture.weight(j), truth.weight(k), 0.03);
    EXPECT_LT((fit.mixture.covariance(j) - truth.covariance(k)).norm(),
              0.15 * truth.covariance(k).norm());
  }
  // The fit is at least as likely as the truth on its own data.
  EXPECT_GE(fit.logLikelihood, truth.meanLogLikelihood(X) - 1e-9);
  EXPECT_NEAR(fit.logLikelihood, fit.mixture.meanLogLikelihood(X), 1e-9);
  // The std::vector overload agrees, and a restart from the fit is a fixed point.
  std::vector<VectorXd> rows;
  for (int i = 0; i < X.rows(); ++i) {
    rows.push_back(X.row(i).transpose());
  }
  EXPECT_EQ(planner::fitEm(rows, 3).mixture.mean(0), fit.mixture.mean(0));
  const planner::MixtureFitResult again = planner::fitEm(X, fit.mixture);
  EXPECT_NEAR(again.logLikelihood, fit.logLikelihood, 1e-6);
  // From a poor start (means 1.5 off, unit covariances, equal weights) EM reaches the
  // same maximum.
  const GaussianMixture poor(
      {1.0, 1.0, 1.0},
      {truth.mean(0) + vec2(1.5, 0), truth.mean(1) + vec2(0, -1.5), truth.mean(2) + vec2(-1, 1)},
      {MatrixXd::Identity(2, 2), MatrixXd::Identity(2, 2), MatrixXd::Identity(2, 2)});
  const planner::MixtureFitResult fromPoor = planner::fitEm(X, poor);
  EXPECT_TRUE(fromPoor.converged);
  EXPECT_NEAR(fromPoor.logLikelihood, fit.logLikelihood, 1e-5);
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(
        (fromPoor.mixture.mean(k) - fit.mixture.mean(nearest(fit.mixture, truth.mean(k)))).norm(),
        1e-3);
  }
}

TEST(MixtureEm, SampleWeightsActLikeRepeatedSamples) {
  const MatrixXd X = drawRows(threeClusters(), 300, 5);
  MatrixXd doubled(400, 2);
  doubled << X, X.topRows(100);
  VectorXd w = VectorXd::Ones(300);
  w.head(100).setConstant(2.0);
  const GaussianMixture init = planner::fitEm(X, 3).mixture;
  planner::MixtureFitOptions o;
  o.maxIterations = 30;
  o.tolerance = 0.0;
  const planner::MixtureFitResult a = planner::fitEm(X, init, o, w);
  const planner::MixtureFitResult b = planner::fitEm(doubled, init, o);
  for (int k = 0; k < 3; ++k) {
    EXPECT_TRUE(a.mixture.mean(k).isApprox(b.mixture.mean(k), 1e-6));
    EXPECT_NEAR(a.mixture.weight(k), b.mixture.weight(k), 1e-8);
    // The floors differ slightly (weighted vs duplicated data scale): loose tolerance.
    EXPECT_TRUE(a.mixture.covariance(k).isApprox(b.mixture.covariance(k), 1e-4));
  }
}

TEST(MixtureEm, CovariancesStayPositiveDefiniteOnDegenerateData) {
  // All points identical, and points on a line in 3-D: the floor keeps Σ invertible.
  const MatrixXd same = MatrixXd::Constant(20, 3, 2.5);
  const planner::MixtureFitResult a = planner::fitEm(same, 2);
  for (int k = 0; k < a.mixture.components(); ++k) {
    Eigen::SelfAdjointEigenSolver<MatrixXd> es(a.mixture.covariance(k));
    EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
  }
  EXPECT_TRUE(std::isfinite(a.mixture.logPdf(same.row(0).transpose())));
  MatrixXd line(50, 3);
  for (int i = 0; i < 50; ++i) {
    line.row(i) << i, 2.0 * i, -i;
  }
  const planner::MixtureFitResult b = planner::fitEm(line, 2);
  for (int k = 0; k < 2; ++k) {
    Eigen::SelfAdjointEigenSolver<MatrixXd> es(b.mixture.covariance(k));
    EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
  }
  const planner::MixtureFitResult c = planner::fitAdaptive(line, 4);
  EXPECT_GE(c.mixture.components(), 1);
  EXPECT_TRUE(std::isfinite(c.messageLength));
}

TEST(MixtureAdaptive, ChoosesThreeComponentsOnSeparatedDataFromEight) {
  const GaussianMixture truth = threeClusters();
  const MatrixXd X = drawRows(truth, 900, 21);
  const planner::MixtureFitResult fit = planner::fitAdaptive(X, 8);
  ASSERT_EQ(fit.mixture.components(), 3);
  for (int k = 0; k < 3; ++k) {
    const int j = nearest(fit.mixture, truth.mean(k));
    EXPECT_LT((fit.mixture.mean(j) - truth.mean(k)).norm(), 0.25);
    EXPECT_NEAR(fit.mixture.weight(j), truth.weight(k), 0.05);
  }
  // The path visits decreasing K down to 1 and K = 3 has the least message length.
  ASSERT_FALSE(fit.path.empty());
  EXPECT_EQ(fit.path.back().components, 1);
  for (const auto& step : fit.path) {
    EXPECT_GE(step.messageLength, fit.messageLength);
    if (step.components == 3) {
      EXPECT_EQ(step.messageLength, fit.messageLength);
    }
  }
  // Deterministic for a given seed.
  const planner::MixtureFitResult again = planner::fitAdaptive(X, 8);
  EXPECT_EQ(again.mixture.mean(0), fit.mixture.mean(0));
  EXPECT_EQ(again.messageLength, fit.messageLength);
}

TEST(MixtureAdaptive, FallsBackToOneComponentWithTooFewSamplesPerParameter) {
  // 20-D, 60 samples: N/2 = 115 parameters per component > samples, so MML keeps one.
  const GaussianMixture g =
      GaussianMixture::gaussian(VectorXd::Zero(20), MatrixXd::Identity(20, 20));
  const MatrixXd X = drawRows(g, 60, 4);
  const planner::MixtureFitResult fit = planner::fitAdaptive(X, 4);
  EXPECT_EQ(fit.mixture.components(), 1);
  EXPECT_LT((fit.mixture.mean(0) - X.colwise().mean().transpose()).norm(), 1e-9);
}

TEST(MixtureKl, ClosedFormForGaussiansAndVariationalForMixtures) {
  // 1-D: KL(N(0,1) ‖ N(1,4)) = log 2 + (1 + 1)/8 − 1/2.
  const double k1 = planner::gaussianKlDivergence(VectorXd::Zero(1), MatrixXd::Identity(1, 1),
                                                  VectorXd::Ones(1), 4 * MatrixXd::Identity(1, 1));
  EXPECT_NEAR(k1, std::log(2.0) + 0.25 - 0.5, 1e-14);
  // n-D against the textbook formula.
  const VectorXd m0 = vec2(0.2, -0.1), m1 = vec2(1.0, 0.5);
  const MatrixXd S0 = cov2(1.0, 0.5, 0.2), S1 = cov2(2.0, 1.5, -0.3);
  const double textbook =
      0.5 * ((S1.inverse() * S0).trace() + (m1 - m0).dot(S1.inverse() * (m1 - m0)) - 2 +
             std::log(S1.determinant() / S0.determinant()));
  EXPECT_NEAR(planner::gaussianKlDivergence(m0, S0, m1, S1), textbook, 1e-12);

  const GaussianMixture p = threeClusters();
  EXPECT_EQ(planner::klDivergence(p, p), 0.0);
  // Reordering the components changes nothing.
  const GaussianMixture permuted({p.weight(2), p.weight(0), p.weight(1)},
                                 {p.mean(2), p.mean(0), p.mean(1)},
                                 {p.covariance(2), p.covariance(0), p.covariance(1)});
  EXPECT_NEAR(planner::klDivergence(p, permuted), 0.0, 1e-12);
  // Against a Monte-Carlo estimate for a shifted copy (well separated components).
  const GaussianMixture q({0.4, 0.4, 0.2}, {vec2(0.3, 0), vec2(6, 1.2), vec2(-2, 7)},
                          {p.covariance(0), p.covariance(1), 1.3 * p.covariance(2)});
  const MatrixXd X = drawRows(p, 40000, 8);
  double mc = 0.0;
  for (int i = 0; i < X.rows(); ++i) {
    mc += p.logPdf(X.row(i).transpose()) - q.logPdf(X.row(i).transpose());
  }
  mc /= X.rows();
  const double var = planner::klDivergence(p, q);
  EXPECT_GT(var, 0.0);
  EXPECT_NEAR(var, mc, 0.1 * mc);
  EXPECT_EQ(fieldOf([&] {
              planner::klDivergence(
                  p, GaussianMixture::gaussian(VectorXd::Zero(3), MatrixXd::Identity(3, 3)));
            }),
            "mixture");
}
