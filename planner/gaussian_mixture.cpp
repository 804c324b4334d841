#include "planner/gaussian_mixture.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <string>
#include <utility>

#include "planner/errors.hpp"

namespace cubeplan::planner {

namespace variates {

double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

void standardNormal(std::mt19937_64& rng, Eigen::Ref<Eigen::VectorXd> out) {
  const Eigen::Index n = out.size();
  for (Eigen::Index i = 0; i < n; i += 2) {
    double u = 0.0, v = 0.0, s = 0.0;
    do {
      u = 2.0 * uniform01(rng) - 1.0;
      v = 2.0 * uniform01(rng) - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double f = std::sqrt(-2.0 * std::log(s) / s);
    out[i] = u * f;
    if (i + 1 < n) {
      out[i + 1] = v * f;
    }
  }
}

}  // namespace variates

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
const double kLog2Pi = std::log(2.0 * std::numbers::pi);

/// Cholesky factor and log-determinant of a symmetric matrix; `ok` is false when the
/// matrix is not (numerically) positive definite.
struct Factor {
  Eigen::MatrixXd L;
  double logDet = 0.0;
  bool ok = false;
};

Factor factorize(const Eigen::MatrixXd& S) {
  Factor f;
  Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success) {
    return f;
  }
  f.L = llt.matrixL();
  const Eigen::VectorXd d = f.L.diagonal();
  if (!d.allFinite() || (d.array() <= 0.0).any()) {
    return f;
  }
  f.logDet = 2.0 * d.array().log().sum();
  f.ok = std::isfinite(f.logDet);
  return f;
}

/// Symmetrises `S` and makes it factorisable, adding a growing multiple of the identity
/// if rounding left it indefinite (only ever happens for near-singular estimates; the
/// floor normally prevents that).
Factor factorizeRegularised(Eigen::MatrixXd& S) {
  S = 0.5 * (S + S.transpose()).eval();
  Factor f = factorize(S);
  if (f.ok) {
    return f;
  }
  const double scale = std::max(S.diagonal().cwiseAbs().maxCoeff(), 1e-300);
  double jitter = 1e-12 * scale;
  for (int attempt = 0; attempt < 40 && !f.ok; ++attempt, jitter *= 10.0) {
    Eigen::MatrixXd T = S;
    T.diagonal().array() += jitter;
    f = factorize(T);
    if (f.ok) {
      S = T;
    }
  }
  if (!f.ok) {
    throw InvalidInput("mixture.covariances", "cannot be made positive definite");
  }
  return f;
}

/// log-sum-exp of a vector that may contain −∞ entries.
double logSumExp(const Eigen::Ref<const Eigen::VectorXd>& v) {
  const double m = v.maxCoeff();
  if (m == -kInf) {
    return -kInf;
  }
  return m + std::log((v.array() - m).exp().sum());
}

/// out_i = log Σ_k exp(T_ik), row by row (entries may be −∞, at least one finite per row).
void rowLogSumExp(const Eigen::MatrixXd& T, Eigen::VectorXd& out) {
  const Eigen::VectorXd m = T.rowwise().maxCoeff();
  out = m.array() + (T.colwise() - m).array().exp().rowwise().sum().log();
}

/// out_i = log N(x_i | μ, L Lᵀ) for the columns x_i of X.
void columnLogPdfs(const Eigen::MatrixXd& X, const Eigen::VectorXd& mu, const Eigen::MatrixXd& L,
                   double logDet, Eigen::Ref<Eigen::VectorXd> out) {
  Eigen::MatrixXd D = X.colwise() - mu;
  L.triangularView<Eigen::Lower>().solveInPlace(D);
  const double c = -0.5 * (logDet + static_cast<double>(X.rows()) * kLog2Pi);
  out = (-0.5 * D.colwise().squaredNorm().transpose()).array() + c;
}

/// Working copy of mixture parameters during a fit.
struct Params {
  std::vector<double> w;
  std::vector<Eigen::VectorXd> mu;
  std::vector<Eigen::MatrixXd> cov;
  std::vector<Factor> f;

  int size() const { return static_cast<int>(w.size()); }
  void push(double weight, Eigen::VectorXd mean, Eigen::MatrixXd covariance) {
    f.push_back(factorizeRegularised(covariance));
    w.push_back(weight);
    mu.push_back(std::move(mean));
    cov.push_back(std::move(covariance));
  }
  GaussianMixture toMixture() const { return GaussianMixture(w, mu, cov); }
};

/// Data as columns plus normalised sample weights and the per-coordinate floor.
struct Data {
  Eigen::MatrixXd X;  // n × N
  Eigen::VectorXd w;  // N, sums to 1
  Eigen::VectorXd floor;
  Eigen::VectorXd variance;  // weighted per-coordinate variance over all data
  int dim() const { return static_cast<int>(X.rows()); }
  int count() const { return static_cast<int>(X.cols()); }
};

Data prepare(const Eigen::MatrixXd& rows, const Eigen::VectorXd& sampleWeights,
             const MixtureFitOptions& options) {
  options.validate();
  if (rows.rows() < 1 || rows.cols() < 1) {
    throw InvalidInput("mixture_fit.data", "needs at least one sample of dimension ≥ 1");
  }
  if (!rows.allFinite()) {
    throw InvalidInput("mixture_fit.data", "contains non-finite values");
  }
  Data d;
  d.X = rows.transpose();
  const Eigen::Index N = rows.rows();
  if (sampleWeights.size() == 0) {
    d.w = Eigen::VectorXd::Constant(N, 1.0 / static_cast<double>(N));
  } else {
    if (sampleWeights.size() != N) {
      throw InvalidInput("mixture_fit.weights", "needs one weight per sample (row)");
    }
    if (!sampleWeights.allFinite() || (sampleWeights.array() < 0.0).any()) {
      throw InvalidInput("mixture_fit.weights", "must be finite and non-negative");
    }
    const double s = sampleWeights.sum();
    if (!(s > 0.0)) {
      throw InvalidInput("mixture_fit.weights", "must have a positive sum");
    }
    d.w = sampleWeights / s;
  }
  const Eigen::VectorXd mean = d.X * d.w;
  d.variance = ((d.X.colwise() - mean).array().square().matrix() * d.w).cwiseMax(0.0);
  const double meanVar = d.variance.mean();
  if (meanVar > 0.0) {
    d.floor = options.covarianceFloor * d.variance.cwiseMax(1e-6 * meanVar);
  } else {
    d.floor = Eigen::VectorXd::Constant(d.dim(), options.covarianceFloor);
  }
  return d;
}

Eigen::MatrixXd rowsOf(const std::vector<Eigen::VectorXd>& data) {
  if (data.empty()) {
    return Eigen::MatrixXd();
  }
  Eigen::MatrixXd M(static_cast<Eigen::Index>(data.size()), data.front().size());
  for (std::size_t i = 0; i < data.size(); ++i) {
    if (data[i].size() != M.cols()) {
      throw InvalidInput("mixture_fit.data", "samples must all have the same dimension");
    }
    M.row(static_cast<Eigen::Index>(i)) = data[i].transpose();
  }
  return M;
}

/// Weighted covariance of the columns of X around mu with weights r (summing to total).
Eigen::MatrixXd weightedCovariance(const Eigen::MatrixXd& X, const Eigen::VectorXd& mu,
                                   const Eigen::VectorXd& r, double total) {
  const Eigen::MatrixXd D = X.colwise() - mu;
  return (D * (r / total).asDiagonal()) * D.transpose();
}

/// Picks an index with probability proportional to p (non-negative, positive sum).
int pickProportional(std::mt19937_64& rng, const Eigen::VectorXd& p) {
  const double total = p.sum();
  const double u = variates::uniform01(rng) * total;
  double c = 0.0;
  int last = -1;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    if (p[i] <= 0.0) {
      continue;
    }
    c += p[i];
    last = static_cast<int>(i);
    if (u < c) {
      return last;
    }
  }
  return last;
}

/// Weighted k-means++ seeding: K column indices of distinct points where possible.
std::vector<int> kmeansPlusPlus(const Data& d, int K, std::mt19937_64& rng) {
  const int N = d.count();
  std::vector<int> centres;
  centres.push_back(pickProportional(rng, d.w));
  Eigen::VectorXd dist2 = (d.X.colwise() - d.X.col(centres[0])).colwise().squaredNorm().transpose();
  while (static_cast<int>(centres.size()) < K) {
    const Eigen::VectorXd p = dist2.cwiseProduct(d.w);
    int next = -1;
    if (p.sum() > 0.0) {
      next = pickProportional(rng, p);
    } else {
      // All remaining mass sits on chosen centres: take the first unused index.
      for (int i = 0; i < N && next < 0; ++i) {
        if (std::find(centres.begin(), centres.end(), i) == centres.end()) {
          next = i;
        }
      }
    }
    centres.push_back(next);
    dist2 = dist2.cwiseMin((d.X.colwise() - d.X.col(next)).colwise().squaredNorm().transpose());
  }
  return centres;
}

/// Deterministic initial parameters for EM with K components.
Params initialiseKMeans(const Data& d, int K, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const int N = d.count();
  const int n = d.dim();
  // Several k-means++ seedings refined by Lloyd iterations; keep the least inertia.
  constexpr int kRestarts = 5;
  Eigen::MatrixXd C;
  std::vector<int> label;
  double bestInertia = kInf;
  for (int restart = 0; restart < kRestarts; ++restart) {
    const std::vector<int> seeds = kmeansPlusPlus(d, K, rng);
    Eigen::MatrixXd c(n, K);
    for (int k = 0; k < K; ++k) {
      c.col(k) = d.X.col(seeds[k]);
    }
    std::vector<int> lab(N, -1);
    double inertia = 0.0;
    for (int iter = 0; iter < 100; ++iter) {
      bool changed = false;
      inertia = 0.0;
      for (int i = 0; i < N; ++i) {
        int k = 0;
        inertia += d.w[i] * (c.colwise() - d.X.col(i)).colwise().squaredNorm().minCoeff(&k);
        changed = changed || k != lab[i];
        lab[i] = k;
      }
      if (!changed) {
        break;
      }
      Eigen::MatrixXd S = Eigen::MatrixXd::Zero(n, K);
      Eigen::VectorXd W = Eigen::VectorXd::Zero(K);
      for (int i = 0; i < N; ++i) {
        S.col(lab[i]) += d.w[i] * d.X.col(i);
        W[lab[i]] += d.w[i];
      }
      for (int k = 0; k < K; ++k) {
        if (W[k] > 0.0) {
          c.col(k) = S.col(k) / W[k];
        }
      }
    }
    if (inertia < bestInertia) {
      bestInertia = inertia;
      C = std::move(c);
      label = std::move(lab);
    }
  }
  Params p;
  for (int k = 0; k < K; ++k) {
    Eigen::VectorXd r = Eigen::VectorXd::Zero(N);
    int members = 0;
    for (int i = 0; i < N; ++i) {
      if (label[i] == k) {
        r[i] = d.w[i];
        ++members;
      }
    }
    const double total = r.sum();
    Eigen::MatrixXd cov;
    if (members >= 2 && total > 0.0) {
      cov = weightedCovariance(d.X, C.col(k), r, total);
    } else {
      cov = (0.1 * d.variance).asDiagonal();
    }
    cov.diagonal() += d.floor;
    p.push(std::max(total, 1e-3 / K), C.col(k), std::move(cov));
  }
  const double s = std::accumulate(p.w.begin(), p.w.end(), 0.0);
  for (double& w : p.w) {
    w /= s;
  }
  return p;
}

/// E-step: responsibilities R (N × K) and the mean weighted log-likelihood.
double expectation(const Data& d, const Params& p, Eigen::MatrixXd& R) {
  const int N = d.count();
  const int K = p.size();
  R.resize(N, K);
  for (int k = 0; k < K; ++k) {
    if (p.w[k] > 0.0) {
      columnLogPdfs(d.X, p.mu[k], p.f[k].L, p.f[k].logDet, R.col(k));
      R.col(k).array() += std::log(p.w[k]);
    } else {
      R.col(k).setConstant(-kInf);
    }
  }
  Eigen::VectorXd li;
  rowLogSumExp(R, li);
  R = (R.colwise() - li).array().exp();
  return d.w.dot(li);
}

/// M-step for all components.
void maximisation(const Data& d, const Eigen::MatrixXd& R, Params& p) {
  const int K = p.size();
  for (int k = 0; k < K; ++k) {
    const Eigen::VectorXd r = R.col(k).cwiseProduct(d.w);
    const double Nk = r.sum();
    p.w[k] = Nk;
    if (!(Nk > 1e-12)) {
      continue;  // starved: keep mean and covariance
    }
    p.mu[k] = d.X * r / Nk;
    p.cov[k] = weightedCovariance(d.X, p.mu[k], r, Nk);
    p.cov[k].diagonal() += d.floor;
    p.f[k] = factorizeRegularised(p.cov[k]);
  }
  const double s = std::accumulate(p.w.begin(), p.w.end(), 0.0);
  for (double& w : p.w) {
    w /= s;
  }
}

MixtureFitResult runEm(const Data& d, Params p, const MixtureFitOptions& options) {
  MixtureFitResult result;
  Eigen::MatrixXd R;
  double previous = 0.0;
  for (int it = 0;; ++it) {
    const double ll = expectation(d, p, R);
    result.logLikelihood = ll;
    if (it > 0 &&
        std::abs(ll - previous) <= options.tolerance * std::max(1.0, std::abs(previous))) {
      result.converged = true;
      break;
    }
    if (it == options.maxIterations) {
      break;
    }
    maximisation(d, R, p);
    ++result.iterations;
    previous = ll;
  }
  result.mixture = p.toMixture();
  return result;
}

Params paramsOf(const GaussianMixture& m) {
  Params p;
  for (int k = 0; k < m.components(); ++k) {
    p.push(m.weight(k), m.mean(k), m.covariance(k));
  }
  return p;
}

double gaussianKl(const Eigen::VectorXd& mu0, const Eigen::MatrixXd& L0, double logDet0,
                  const Eigen::VectorXd& mu1, const Eigen::MatrixXd& L1, double logDet1) {
  const auto L1v = L1.triangularView<Eigen::Lower>();
  const Eigen::MatrixXd A = L1v.solve(L0);
  const Eigen::VectorXd b = L1v.solve(mu1 - mu0);
  const double n = static_cast<double>(mu0.size());
  return 0.5 * (A.squaredNorm() + b.squaredNorm() - n + logDet1 - logDet0);
}

}  // namespace

// ---------------------------------------------------------------------------------
// GaussianMixture

GaussianMixture::GaussianMixture(std::vector<double> weights, std::vector<Eigen::VectorXd> means,
                                 std::vector<Eigen::MatrixXd> covariances) {
  const std::size_t K = weights.size();
  if (K == 0) {
    throw InvalidInput("mixture.weights", "needs at least one component");
  }
  if (means.size() != K) {
    throw InvalidInput("mixture.means", "needs one mean per weight");
  }
  if (covariances.size() != K) {
    throw InvalidInput("mixture.covariances", "needs one covariance per weight");
  }
  double sum = 0.0;
  for (double w : weights) {
    if (!std::isfinite(w) || w < 0.0) {
      throw InvalidInput("mixture.weights", "must be finite and non-negative");
    }
    sum += w;
  }
  if (!(sum > 0.0)) {
    throw InvalidInput("mixture.weights", "must have a positive sum");
  }
  const Eigen::Index n = means.front().size();
  if (n < 1) {
    throw InvalidInput("mixture.means", "dimension must be at least 1");
  }
  for (std::size_t k = 0; k < K; ++k) {
    if (means[k].size() != n) {
      throw InvalidInput("mixture.means", "dimensions differ");
    }
    if (!means[k].allFinite()) {
      throw InvalidInput("mixture.means", "must be finite");
    }
    Eigen::MatrixXd& S = covariances[k];
    if (S.rows() != n || S.cols() != n) {
      throw InvalidInput("mixture.covariances", "must be n × n with n the mean's dimension");
    }
    if (!S.allFinite()) {
      throw InvalidInput("mixture.covariances", "must be finite");
    }
    const double asym = (S - S.transpose()).cwiseAbs().maxCoeff();
    if (asym > 1e-9 * std::max(S.cwiseAbs().maxCoeff(), 1e-300)) {
      throw InvalidInput("mixture.covariances", "must be symmetric");
    }
    S = 0.5 * (S + S.transpose()).eval();
    Factor f = factorize(S);
    if (!f.ok) {
      throw InvalidInput("mixture.covariances", "must be positive definite");
    }
    factors_.push_back(std::move(f.L));
    logDets_.push_back(f.logDet);
  }
  for (double& w : weights) {
    w /= sum;
  }
  weights_ = std::move(weights);
  means_ = std::move(means);
  covariances_ = std::move(covariances);
}

GaussianMixture GaussianMixture::gaussian(const Eigen::VectorXd& mean,
                                          const Eigen::MatrixXd& covariance) {
  return GaussianMixture({1.0}, {mean}, {covariance});
}

Eigen::VectorXd GaussianMixture::overallMean() const {
  Eigen::VectorXd m = Eigen::VectorXd::Zero(dimension());
  for (int k = 0; k < components(); ++k) {
    m += weights_[k] * means_[k];
  }
  return m;
}

Eigen::MatrixXd GaussianMixture::overallCovariance() const {
  const Eigen::VectorXd m = overallMean();
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(dimension(), dimension());
  for (int k = 0; k < components(); ++k) {
    const Eigen::VectorXd d = means_[k] - m;
    S += weights_[k] * (covariances_[k] + d * d.transpose());
  }
  return S;
}

double GaussianMixture::componentLogPdf(int k, const Eigen::VectorXd& x) const {
  const Eigen::VectorXd y = factors_.at(k).triangularView<Eigen::Lower>().solve(x - means_.at(k));
  return -0.5 * (y.squaredNorm() + logDets_[k] + static_cast<double>(x.size()) * kLog2Pi);
}

Eigen::VectorXd GaussianMixture::weightedLogTerms(const Eigen::VectorXd& x) const {
  if (empty()) {
    throw InvalidInput("mixture", "is empty");
  }
  if (x.size() != dimension()) {
    throw InvalidInput("mixture", "point has the wrong dimension");
  }
  Eigen::VectorXd terms(components());
  for (int k = 0; k < components(); ++k) {
    terms[k] = weights_[k] > 0.0 ? std::log(weights_[k]) + componentLogPdf(k, x) : -kInf;
  }
  return terms;
}

double GaussianMixture::logPdf(const Eigen::VectorXd& x) const {
  return logSumExp(weightedLogTerms(x));
}

int GaussianMixture::likeliestComponent(const Eigen::VectorXd& x) const {
  Eigen::Index k = 0;
  weightedLogTerms(x).maxCoeff(&k);
  return static_cast<int>(k);
}

double GaussianMixture::meanLogLikelihood(const Eigen::MatrixXd& data) const {
  if (empty()) {
    throw InvalidInput("mixture", "is empty");
  }
  if (data.cols() != dimension() || data.rows() < 1) {
    throw InvalidInput("mixture", "data must have one sample of the mixture's dimension per row");
  }
  const Eigen::MatrixXd X = data.transpose();
  Eigen::MatrixXd T(X.cols(), components());
  for (int k = 0; k < components(); ++k) {
    if (weights_[k] > 0.0) {
      columnLogPdfs(X, means_[k], factors_[k], logDets_[k], T.col(k));
      T.col(k).array() += std::log(weights_[k]);
    } else {
      T.col(k).setConstant(-kInf);
    }
  }
  Eigen::VectorXd li;
  rowLogSumExp(T, li);
  return li.mean();
}

int GaussianMixture::sample(std::mt19937_64& rng, Eigen::VectorXd& out) const {
  if (empty()) {
    throw InvalidInput("mixture", "is empty");
  }
  int k = 0;
  if (components() > 1) {
    const double u = variates::uniform01(rng);
    double c = 0.0;
    k = -1;
    for (int j = 0; j < components(); ++j) {
      if (weights_[j] <= 0.0) {
        continue;
      }
      c += weights_[j];
      k = j;
      if (u < c) {
        break;
      }
    }
  }
  out.resize(dimension());
  variates::standardNormal(rng, out);
  out = means_[k] + factors_[k].triangularView<Eigen::Lower>() * out;
  return k;
}

// ---------------------------------------------------------------------------------
// Fitting

void MixtureFitOptions::validate() const {
  if (maxIterations < 1) {
    throw InvalidInput("mixture_fit.max_iterations",
                       "must be at least 1, got " + std::to_string(maxIterations));
  }
  requireNonNegative(tolerance, "mixture_fit.tolerance");
  requireNonNegative(messageLengthTolerance, "mixture_fit.message_length_tolerance");
  requirePositive(covarianceFloor, "mixture_fit.covariance_floor");
}

MixtureFitResult fitEm(const Eigen::MatrixXd& data, const GaussianMixture& initial,
                       const MixtureFitOptions& options, const Eigen::VectorXd& sampleWeights) {
  const Data d = prepare(data, sampleWeights, options);
  if (initial.empty() || initial.dimension() != d.dim()) {
    throw InvalidInput("mixture_fit.initial", "must be a mixture of the data's dimension");
  }
  return runEm(d, paramsOf(initial), options);
}

MixtureFitResult fitEm(const Eigen::MatrixXd& data, int components,
                       const MixtureFitOptions& options, const Eigen::VectorXd& sampleWeights) {
  const Data d = prepare(data, sampleWeights, options);
  if (components < 1 || components > d.count()) {
    throw InvalidInput(
        "mixture_fit.components",
        "must be between 1 and the number of samples, got " + std::to_string(components));
  }
  return runEm(d, initialiseKMeans(d, components, options.seed), options);
}

MixtureFitResult fitEm(const std::vector<Eigen::VectorXd>& data, const GaussianMixture& initial,
                       const MixtureFitOptions& options, const Eigen::VectorXd& sampleWeights) {
  return fitEm(rowsOf(data), initial, options, sampleWeights);
}

MixtureFitResult fitEm(const std::vector<Eigen::VectorXd>& data, int components,
                       const MixtureFitOptions& options, const Eigen::VectorXd& sampleWeights) {
  return fitEm(rowsOf(data), components, options, sampleWeights);
}

MixtureFitResult fitAdaptive(const Eigen::MatrixXd& data, int maxComponents,
                             const MixtureFitOptions& options, int minComponents) {
  const Data d = prepare(data, Eigen::VectorXd(), options);
  const int N = d.count();
  const int n = d.dim();
  if (minComponents < 1 || maxComponents < minComponents) {
    throw InvalidInput("mixture_fit.components", "needs 1 ≤ minComponents ≤ maxComponents, got " +
                                                     std::to_string(minComponents) + " and " +
                                                     std::to_string(maxComponents));
  }
  const int K = std::min(maxComponents, N);
  const int kMin = std::min(minComponents, K);
  const double count = static_cast<double>(N);
  const double params = n + 0.5 * n * (n + 1);  // N in the paper
  const double halfParams = 0.5 * params;

  std::mt19937_64 rng(options.seed);
  const std::vector<int> seeds = kmeansPlusPlus(d, K, rng);
  Params p;
  const double var0 = std::max(d.variance.maxCoeff() / 10.0, 0.0);
  for (int k = 0; k < K; ++k) {
    Eigen::MatrixXd cov = Eigen::MatrixXd::Identity(n, n) * var0;
    cov.diagonal() += d.floor;
    p.push(1.0 / K, d.X.col(seeds[k]), std::move(cov));
  }
  std::vector<bool> alive(K, true);
  int live = K;

  // logU(i, k) = log N(x_i | θ_k).
  Eigen::MatrixXd logU(N, K);
  for (int k = 0; k < K; ++k) {
    columnLogPdfs(d.X, p.mu[k], p.f[k].L, p.f[k].logDet, logU.col(k));
  }

  Eigen::VectorXd logAlpha(K);
  auto refreshLogAlpha = [&]() {
    for (int k = 0; k < K; ++k) {
      logAlpha[k] = alive[k] && p.w[k] > 0.0 ? std::log(p.w[k]) : -kInf;
    }
  };
  auto normaliseWeights = [&]() {
    double s = 0.0;
    for (int k = 0; k < K; ++k) {
      s += alive[k] ? p.w[k] : 0.0;
    }
    for (int k = 0; k < K; ++k) {
      p.w[k] = alive[k] ? p.w[k] / s : 0.0;
    }
    refreshLogAlpha();
  };
  Eigen::MatrixXd T(N, K);
  auto logDensity = [&](Eigen::VectorXd& out) {
    T = logU.rowwise() + logAlpha.transpose();
    rowLogSumExp(T, out);
  };
  auto messageLength = [&](double ll) {
    double s = 0.0;
    for (int k = 0; k < K; ++k) {
      if (alive[k]) {
        s += std::log(count * p.w[k] / 12.0);
      }
    }
    return halfParams * s + 0.5 * live * std::log(count / 12.0) + 0.5 * live * (params + 1.0) - ll;
  };

  refreshLogAlpha();
  MixtureFitResult result;
  result.messageLength = kInf;
  Params best;
  bool bestConverged = false;
  double bestLogLikelihood = 0.0;
  Eigen::VectorXd logDen(N), r(N);

  while (live >= kMin) {
    double previous = kInf;
    bool converged = false;
    double L = kInf, ll = 0.0;
    for (int sweep = 0; sweep < options.maxIterations; ++sweep) {
      for (int m = 0; m < K; ++m) {
        if (!alive[m]) {
          continue;
        }
        logDensity(logDen);
        r = (logU.col(m).array() + logAlpha[m] - logDen.array()).exp();
        const double s = r.sum();
        p.w[m] = live == 1 ? s / count : std::max(0.0, s - halfParams) / count;
        if (p.w[m] > 0.0) {
          normaliseWeights();
          p.mu[m] = d.X * r / s;
          p.cov[m] = weightedCovariance(d.X, p.mu[m], r, s);
          p.cov[m].diagonal() += d.floor;
          p.f[m] = factorizeRegularised(p.cov[m]);
          columnLogPdfs(d.X, p.mu[m], p.f[m].L, p.f[m].logDet, logU.col(m));
        } else {
          alive[m] = false;
          --live;
          normaliseWeights();
        }
      }
      ++result.iterations;
      logDensity(logDen);
      ll = logDen.sum();
      L = messageLength(ll);
      if (std::isfinite(previous) &&
          std::abs(previous - L) <=
              options.messageLengthTolerance * std::max(1.0, std::abs(previous))) {
        converged = true;
        break;
      }
      previous = L;
    }
    result.path.push_back({live, L});
    if (L <= result.messageLength) {
      result.messageLength = L;
      bestConverged = converged;
      bestLogLikelihood = ll / count;
      best = Params();
      for (int k = 0; k < K; ++k) {
        if (alive[k]) {
          best.push(p.w[k], p.mu[k], p.cov[k]);
        }
      }
    }
    if (live <= kMin) {
      break;
    }
    // Annihilate one component and continue with K − 1: the one whose removal (the
    // others renormalised, not refitted) costs the least log-likelihood, ties to the
    // lighter one. Figueiredo & Jain remove the lightest; that would strip a small
    // isolated cluster of its only component while a big cluster keeps two.
    int smallest = -1;
    double bestLoss = kInf;
    for (int k = 0; k < K; ++k) {
      if (!alive[k]) {
        continue;
      }
      const double rest = 1.0 - p.w[k];
      Eigen::VectorXd la = logAlpha.array() - std::log(rest);
      la[k] = -kInf;
      T = logU.rowwise() + la.transpose();
      rowLogSumExp(T, logDen);
      const double loss = ll - logDen.sum();
      if (smallest < 0 || loss < bestLoss || (loss == bestLoss && p.w[k] < p.w[smallest])) {
        bestLoss = loss;
        smallest = k;
      }
    }
    alive[smallest] = false;
    --live;
    normaliseWeights();
  }
  result.mixture = best.toMixture();
  result.converged = bestConverged;
  result.logLikelihood = bestLogLikelihood;
  return result;
}

MixtureFitResult fitAdaptive(const std::vector<Eigen::VectorXd>& data, int maxComponents,
                             const MixtureFitOptions& options, int minComponents) {
  return fitAdaptive(rowsOf(data), maxComponents, options, minComponents);
}

// ---------------------------------------------------------------------------------
// Divergence

double gaussianKlDivergence(const Eigen::VectorXd& mean0, const Eigen::MatrixXd& covariance0,
                            const Eigen::VectorXd& mean1, const Eigen::MatrixXd& covariance1) {
  const GaussianMixture p = GaussianMixture::gaussian(mean0, covariance0);
  const GaussianMixture q = GaussianMixture::gaussian(mean1, covariance1);
  return klDivergence(p, q);
}

double klDivergence(const GaussianMixture& p, const GaussianMixture& q) {
  if (p.empty() || q.empty()) {
    throw InvalidInput("mixture", "is empty");
  }
  if (p.dimension() != q.dimension()) {
    throw InvalidInput("mixture", "dimensions differ");
  }
  auto kl = [](const GaussianMixture& a, int i, const GaussianMixture& b, int j) {
    return gaussianKl(a.mean(i), a.choleskyFactor(i), a.logDeterminant(i), b.mean(j),
                      b.choleskyFactor(j), b.logDeterminant(j));
  };
  if (p.components() == 1 && q.components() == 1) {
    return std::max(0.0, kl(p, 0, q, 0));
  }
  const int A = p.components(), B = q.components();
  double total = 0.0;
  Eigen::VectorXd num(A), den(B);
  for (int a = 0; a < A; ++a) {
    if (p.weight(a) <= 0.0) {
      continue;
    }
    for (int a2 = 0; a2 < A; ++a2) {
      num[a2] =
          p.weight(a2) > 0.0 ? std::log(p.weight(a2)) - (a2 == a ? 0.0 : kl(p, a, p, a2)) : -kInf;
    }
    for (int b = 0; b < B; ++b) {
      den[b] = q.weight(b) > 0.0 ? std::log(q.weight(b)) - kl(p, a, q, b) : -kInf;
    }
    total += p.weight(a) * (logSumExp(num) - logSumExp(den));
  }
  return std::max(0.0, total);
}

}  // namespace cubeplan::planner
