#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <vector>

/// Gaussian mixture models: density, sampling, fitting and divergence.
///
/// A mixture p(x) = Σ_k w_k N(x | μ_k, Σ_k) over R^n (n up to a few dozen). Every
/// covariance is symmetric positive definite and its Cholesky factor L_k (Σ_k = L_k L_kᵀ)
/// is cached, so log-densities and samples cost O(n²) per component.
///
/// Reproducibility: all random numbers are drawn from a caller-supplied
/// std::mt19937_64 through the transforms in `variates` (53-bit uniforms and the
/// Marsaglia polar method), never through std::*_distribution, whose algorithms differ
/// between standard libraries. The same seed gives the same samples and fits with any
/// conforming library.
namespace cubeplan::planner {

namespace variates {
/// Uniform on [0, 1) with 53 random bits: (rng() >> 11) · 2⁻⁵³.
double uniform01(std::mt19937_64& rng);
/// Fills `out` with independent standard normal variates (Marsaglia polar method; the
/// values are produced in pairs, the spare of an odd-sized vector is discarded).
void standardNormal(std::mt19937_64& rng, Eigen::Ref<Eigen::VectorXd> out);
}  // namespace variates

class GaussianMixture {
 public:
  /// An empty mixture (no components, dimension 0).
  GaussianMixture() = default;

  /// Weights must be finite, non-negative and have a positive sum (they are normalised
  /// to sum to one; a zero weight is allowed and never sampled). Means and covariances
  /// must all have the same dimension n ≥ 1; covariances must be symmetric positive
  /// definite. Throws InvalidInput naming "mixture.weights", "mixture.means" or
  /// "mixture.covariances".
  GaussianMixture(std::vector<double> weights, std::vector<Eigen::VectorXd> means,
                  std::vector<Eigen::MatrixXd> covariances);

  /// A single Gaussian N(mean, covariance).
  static GaussianMixture gaussian(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance);

  int components() const { return static_cast<int>(weights_.size()); }
  int dimension() const { return means_.empty() ? 0 : static_cast<int>(means_.front().size()); }
  bool empty() const { return weights_.empty(); }

  const std::vector<double>& weights() const { return weights_; }
  double weight(int k) const { return weights_.at(k); }
  const Eigen::VectorXd& mean(int k) const { return means_.at(k); }
  const Eigen::MatrixXd& covariance(int k) const { return covariances_.at(k); }
  /// Lower-triangular Cholesky factor L_k with Σ_k = L_k L_kᵀ.
  const Eigen::MatrixXd& choleskyFactor(int k) const { return factors_.at(k); }
  /// log det Σ_k.
  double logDeterminant(int k) const { return logDets_.at(k); }

  /// Mean Σ_k w_k μ_k and covariance of the whole mixture.
  Eigen::VectorXd overallMean() const;
  Eigen::MatrixXd overallCovariance() const;

  /// log N(x | μ_k, Σ_k).
  double componentLogPdf(int k, const Eigen::VectorXd& x) const;
  /// log p(x), by log-sum-exp over the components (no underflow far from the modes).
  double logPdf(const Eigen::VectorXd& x) const;
  /// The component k with the largest w_k N(x | μ_k, Σ_k) (the lowest index on ties).
  int likeliestComponent(const Eigen::VectorXd& x) const;
  /// Mean log-likelihood (1/N) Σ_i log p(x_i) of the rows of `data`.
  double meanLogLikelihood(const Eigen::MatrixXd& data) const;

  /// Draws one sample into `out` (resized to n) and returns the index of the component
  /// it was drawn from. Deterministic for a given generator state.
  int sample(std::mt19937_64& rng, Eigen::VectorXd& out) const;

 private:
  std::vector<double> weights_;
  std::vector<Eigen::VectorXd> means_;
  std::vector<Eigen::MatrixXd> covariances_;
  std::vector<Eigen::MatrixXd> factors_;
  std::vector<double> logDets_;

  // log w_k + log N(x | μ_k, Σ_k), −∞ for a zero weight; throws on an empty mixture or a
  // point of the wrong dimension.
  Eigen::VectorXd weightedLogTerms(const Eigen::VectorXd& x) const;
};

/// Settings shared by the fitting routines.
struct MixtureFitOptions {
  int maxIterations = 200;  ///< EM iterations (fitEm) or CEM² sweeps per K (fitAdaptive)
  /// fitEm: stop when the mean log-likelihood changes by less than
  /// tolerance · max(1, |value|) between iterations.
  double tolerance = 1e-7;
  /// fitAdaptive: the same test on the message length. Figueiredo & Jain use 1e-4; much
  /// tighter values let components holding a handful of points collapse onto them (the
  /// likelihood is unbounded) before they are annihilated.
  double messageLengthTolerance = 1e-4;
  /// Covariance floor, relative to the data scale: every covariance estimate gets
  /// floor_i = covarianceFloor · max(s_i², 10⁻⁶ · mean_j s_j²) added to its diagonal,
  /// where s_i² is the (weighted) variance of coordinate i over all the data
  /// (covarianceFloor itself when all the data coincide). Keeps every Σ_k positive
  /// definite, also for components that own fewer than n + 1 points.
  double covarianceFloor = 1e-6;
  std::uint64_t seed = 1;  ///< for the initialisation (k-means++ seeding)

  /// Throws InvalidInput naming "mixture_fit.max_iterations", ".tolerance",
  /// ".message_length_tolerance", ".covariance_floor".
  void validate() const;
};

struct MixtureFitResult {
  GaussianMixture mixture;
  double logLikelihood = 0.0;  ///< mean (weighted) log-likelihood of the data under `mixture`
  int iterations = 0;          ///< EM iterations, or CEM² sweeps in total
  bool converged = false;      ///< the tolerance was met (for the final K when adaptive)

  /// fitAdaptive only: the message length of `mixture`, and one entry per K visited
  /// (K after convergence, its message length), in the order visited (decreasing K).
  double messageLength = 0.0;
  struct Step {
    int components;
    double messageLength;
  };
  std::vector<Step> path;
};

/// Expectation–maximisation for a mixture with a fixed number of components, started
/// from `initial` (its K and dimension are kept). `data` has one sample per row.
/// Optional `sampleWeights` (one non-negative weight per row, positive sum) turn it into
/// weighted EM; empty means all ones. A component that receives (almost) no
/// responsibility keeps its previous mean and covariance and gets the (tiny) weight it
/// earned. Throws InvalidInput ("mixture_fit.data", "mixture_fit.weights",
/// "mixture_fit.initial").
MixtureFitResult fitEm(const Eigen::MatrixXd& data, const GaussianMixture& initial,
                       const MixtureFitOptions& options = {},
                       const Eigen::VectorXd& sampleWeights = Eigen::VectorXd());
/// EM with K components initialised deterministically from `options.seed`: the best
/// (least inertia) of 5 k-means++ seedings refined by Lloyd's algorithm, then
/// per-cluster weights, means and covariances.
/// Throws InvalidInput("mixture_fit.components") unless 1 ≤ K ≤ rows.
MixtureFitResult fitEm(const Eigen::MatrixXd& data, int components,
                       const MixtureFitOptions& options = {},
                       const Eigen::VectorXd& sampleWeights = Eigen::VectorXd());
MixtureFitResult fitEm(const std::vector<Eigen::VectorXd>& data, const GaussianMixture& initial,
                       const MixtureFitOptions& options = {},
                       const Eigen::VectorXd& sampleWeights = Eigen::VectorXd());
MixtureFitResult fitEm(const std::vector<Eigen::VectorXd>& data, int components,
                       const MixtureFitOptions& options = {},
                       const Eigen::VectorXd& sampleWeights = Eigen::VectorXd());

/// Unsupervised selection of K (Figueiredo & Jain, "Unsupervised learning of finite
/// mixture models", IEEE TPAMI 24(3), 2002): component-wise EM (CEM²) with the
/// minimum-message-length criterion
///   L(θ) = (N/2) Σ_{k: w_k>0} log(n w_k / 12) + (K/2) log(n / 12) + K (N + 1)/2 − log p(X|θ),
/// N = d + d(d+1)/2 parameters per full-covariance component, n samples. It starts from
/// min(maxComponents, n) components (means at data points chosen by k-means++ seeding,
/// covariances (max_i s_i² / 10) I, equal weights); each sweep updates the
/// components one at a time with the weight update w_k ∝ max(0, Σ_i r_ik − N/2),
/// annihilating those whose weight reaches zero (the last one is never annihilated).
/// After convergence at K (relative change of L below messageLengthTolerance) one
/// component is removed and the process repeats down to minComponents; the mixture of
/// smallest message length over all K visited is returned. Two deviations, both so that
/// small isolated clusters keep a component when maxComponents is small: the paper puts
/// the initial means at data points drawn uniformly (we spread them by k-means++), and
/// removes the lightest component (we remove the one whose removal costs the least
/// log-likelihood, so a redundant component splitting a large cluster goes first).
/// Deterministic for a given `options.seed`. With few
/// samples per parameter (n < N/2) the criterion annihilates all but one component, i.e. it falls
/// back to a single Gaussian.
/// Throws InvalidInput ("mixture_fit.data", "mixture_fit.components").
MixtureFitResult fitAdaptive(const Eigen::MatrixXd& data, int maxComponents,
                             const MixtureFitOptions& options = {}, int minComponents = 1);
MixtureFitResult fitAdaptive(const std::vector<Eigen::VectorXd>& data, int maxComponents,
                             const MixtureFitOptions& options = {}, int minComponents = 1);

/// KL(N(μ0, Σ0) ‖ N(μ1, Σ1)), closed form.
double gaussianKlDivergence(const Eigen::VectorXd& mean0, const Eigen::MatrixXd& covariance0,
                            const Eigen::VectorXd& mean1, const Eigen::MatrixXd& covariance1);

/// KL(p ‖ q). Exact (closed form) when both are single Gaussians. For mixtures, which
/// have no closed form, the deterministic variational approximation of Hershey & Olsen
/// ("Approximating the Kullback Leibler divergence between Gaussian mixture models",
/// ICASSP 2007), eq. (20):
///   D_var(p‖q) = Σ_a π_a log( Σ_a' π_a' e^{−D(p_a‖p_a')} / Σ_b ω_b e^{−D(p_a‖q_b)} ),
/// built from the closed-form component divergences. It is zero when p = q and exact
/// for single Gaussians; it is not a bound and can come out slightly negative, in which
/// case 0 is returned. Throws InvalidInput("mixture") when p or q is empty or the
/// dimensions differ.
double klDivergence(const GaussianMixture& p, const GaussianMixture& q);

}  // namespace cubeplan::planner
