#include "planner/allocation.hpp"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "planner/errors.hpp"

namespace cubeplan::planner {

namespace {

enum class Status : unsigned char { Free, AtLower, AtUpper, Fixed };

// Relative threshold of the rank-revealing solve on the free columns.
constexpr double kRankThreshold = 1e-11;
// A bound variable is released when its scaled descent slope exceeds this times the
// problem scale ‖b‖ + ‖A‖‖x‖ (rounding in Aᵀr is a few ε times that).
constexpr double kGradientTolerance = 1e-10;

std::string indexed(const char* name, Eigen::Index i) {
  return std::string(name) + "[" + std::to_string(i) + "]";
}

void validate(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const Eigen::VectorXd& lower,
              const Eigen::VectorXd& upper, int maxIterations) {
  const Eigen::Index m = A.rows();
  const Eigen::Index n = A.cols();
  if (b.size() != m) {
    throw InvalidInput("b", "has " + std::to_string(b.size()) + " entries but A has " +
                                std::to_string(m) + " rows");
  }
  if (lower.size() != n) {
    throw InvalidInput("lower", "has " + std::to_string(lower.size()) + " entries but A has " +
                                    std::to_string(n) + " columns");
  }
  if (upper.size() != n) {
    throw InvalidInput("upper", "has " + std::to_string(upper.size()) + " entries but A has " +
                                    std::to_string(n) + " columns");
  }
  if (!A.allFinite()) {
    throw InvalidInput("A", "must contain only finite numbers");
  }
  if (!b.allFinite()) {
    throw InvalidInput("b", "must contain only finite numbers");
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    if (std::isnan(lower[i]) || lower[i] == std::numeric_limits<double>::infinity()) {
      throw InvalidInput(indexed("lower", i), "must be a number below +infinity");
    }
    if (std::isnan(upper[i]) || upper[i] == -std::numeric_limits<double>::infinity()) {
      throw InvalidInput(indexed("upper", i), "must be a number above -infinity");
    }
    if (lower[i] > upper[i]) {
      throw InvalidInput(indexed("lower", i), "exceeds upper[" + std::to_string(i) + "]");
    }
  }
  if (maxIterations < 0) {
    throw InvalidInput("max_iterations", "must not be negative");
  }
}

class Solver {
 public:
  Solver(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const Eigen::VectorXd& lower,
         const Eigen::VectorXd& upper)
      : A_(A),
        b_(b),
        lower_(lower),
        upper_(upper),
        n_(A.cols()),
        x_(A.cols()),
        status_(static_cast<std::size_t>(A.cols())),
        columnNorm_(A.colwise().norm().transpose()) {
    for (Eigen::Index j = 0; j < n_; ++j) {
      Status& s = status_[static_cast<std::size_t>(j)];
      if (lower_[j] == upper_[j]) {
        x_[j] = lower_[j];
        s = Status::Fixed;
      } else if (lower_[j] >= 0.0) {
        x_[j] = lower_[j];
        s = Status::AtLower;
      } else if (upper_[j] <= 0.0) {
        x_[j] = upper_[j];
        s = Status::AtUpper;
      } else {
        x_[j] = 0.0;
        s = Status::Free;
      }
    }
  }

  BoxLeastSquaresResult run(int maxIterations) {
    BoxLeastSquaresResult out;
    if (A_.rows() == 0 || n_ == 0) {
      out.x = x_;
      out.residual = (A_ * x_ - b_).norm();
      out.converged = true;
      return out;
    }
    relax();
    std::vector<bool> stuck(static_cast<std::size_t>(n_), false);
    const double normA = A_.norm();
    const double normB = b_.norm();
    double cost = (b_ - A_ * x_).squaredNorm();
    for (;;) {
      const Eigen::VectorXd r = b_ - A_ * x_;
      const Eigen::VectorXd descent = A_.transpose() * r;  // −∇(½‖Ax − b‖²)
      const double tolerance = kGradientTolerance * (normB + normA * x_.norm());
      Eigen::Index best = -1;
      double bestSlope = tolerance;
      for (Eigen::Index j = 0; j < n_; ++j) {
        const auto sj = static_cast<std::size_t>(j);
        if (stuck[sj] || columnNorm_[j] == 0.0) {
          continue;
        }
        double slope = 0.0;
        if (status_[sj] == Status::AtLower) {
          slope = descent[j];
        } else if (status_[sj] == Status::AtUpper) {
          slope = -descent[j];
        } else {
          continue;
        }
        slope /= columnNorm_[j];
        if (slope > bestSlope) {
          bestSlope = slope;
          best = j;
        }
      }
      if (best < 0) {
        out.converged = true;
        break;
      }
      if (out.iterations >= maxIterations) {
        break;
      }
      ++out.iterations;
      const auto sb = static_cast<std::size_t>(best);
      const Status before = status_[sb];
      status_[sb] = Status::Free;
      relax();
      const double newCost = (b_ - A_ * x_).squaredNorm();
      if (status_[sb] == before && !(newCost < cost)) {
        stuck[sb] = true;  // no progress: do not release it again until the cost drops
      } else if (newCost < cost) {
        std::fill(stuck.begin(), stuck.end(), false);
      }
      cost = std::min(cost, newCost);
    }
    out.x = x_;
    out.residual = (A_ * x_ - b_).norm();
    return out;
  }

 private:
  // Inner loop: least squares over the free variables, stepping back into the box.
  void relax() {
    std::vector<Eigen::Index> freeSet;
    freeSet.reserve(static_cast<std::size_t>(n_));
    for (;;) {
      freeSet.clear();
      for (Eigen::Index j = 0; j < n_; ++j) {
        if (status_[static_cast<std::size_t>(j)] == Status::Free) {
          freeSet.push_back(j);
        }
      }
      if (freeSet.empty()) {
        return;
      }
      const auto k = static_cast<Eigen::Index>(freeSet.size());
      Eigen::MatrixXd Af(A_.rows(), k);
      Eigen::VectorXd rhs = b_;
      for (Eigen::Index j = 0, f = 0; j < n_; ++j) {
        if (status_[static_cast<std::size_t>(j)] == Status::Free) {
          Af.col(f++) = A_.col(j);
        } else if (x_[j] != 0.0) {
          rhs.noalias() -= A_.col(j) * x_[j];
        }
      }
      Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod;
      cod.setThreshold(kRankThreshold);
      cod.compute(Af);
      const Eigen::VectorXd z = cod.solve(rhs);

      double alpha = 1.0;
      Eigen::Index blocking = -1;
      Status blockingStatus = Status::Free;
      for (Eigen::Index f = 0; f < k; ++f) {
        const Eigen::Index j = freeSet[static_cast<std::size_t>(f)];
        if (z[f] < lower_[j]) {
          const double t = (lower_[j] - x_[j]) / (z[f] - x_[j]);
          if (blocking < 0 || t < alpha) {
            alpha = t;
            blocking = j;
            blockingStatus = Status::AtLower;
          }
        } else if (z[f] > upper_[j]) {
          const double t = (upper_[j] - x_[j]) / (z[f] - x_[j]);
          if (blocking < 0 || t < alpha) {
            alpha = t;
            blocking = j;
            blockingStatus = Status::AtUpper;
          }
        }
      }
      if (blocking < 0) {
        for (Eigen::Index f = 0; f < k; ++f) {
          x_[freeSet[static_cast<std::size_t>(f)]] = z[f];
        }
        return;
      }
      alpha = std::clamp(alpha, 0.0, 1.0);
      for (Eigen::Index f = 0; f < k; ++f) {
        const Eigen::Index j = freeSet[static_cast<std::size_t>(f)];
        const double step = z[f] - x_[j];
        x_[j] += alpha * step;
        // Snap variables that moved onto (or, by rounding, across) the bound they head
        // for. A variable moving into its box is left free even when alpha = 0.
        if (step < 0.0 && x_[j] <= lower_[j]) {
          x_[j] = lower_[j];
          status_[static_cast<std::size_t>(j)] = Status::AtLower;
        } else if (step > 0.0 && x_[j] >= upper_[j]) {
          x_[j] = upper_[j];
          status_[static_cast<std::size_t>(j)] = Status::AtUpper;
        }
      }
      x_[blocking] = blockingStatus == Status::AtLower ? lower_[blocking] : upper_[blocking];
      status_[static_cast<std::size_t>(blocking)] = blockingStatus;
    }
  }

  const Eigen::MatrixXd& A_;
  const Eigen::VectorXd& b_;
  const Eigen::VectorXd& lower_;
  const Eigen::VectorXd& upper_;
  Eigen::Index n_;
  Eigen::VectorXd x_;
  std::vector<Status> status_;
  Eigen::VectorXd columnNorm_;
};

}  // namespace

BoxLeastSquaresResult solveBoxLeastSquares(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                                           const Eigen::VectorXd& lower,
                                           const Eigen::VectorXd& upper, int maxIterations) {
  validate(A, b, lower, upper, maxIterations);
  const int limit = maxIterations == 0 ? 3 * static_cast<int>(A.cols()) + 10 : maxIterations;
  Solver solver(A, b, lower, upper);
  return solver.run(limit);
}

}  // namespace cubeplan::planner
