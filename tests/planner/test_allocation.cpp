#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "planner/allocation.hpp"
#include "planner/errors.hpp"
#include "planner/thrusters.hpp"

using cubeplan::planner::InvalidInput;
using cubeplan::planner::solveBoxLeastSquares;
using cubeplan::planner::ThrusterLayout;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Minimum-norm least-squares solution by a two-sided Jacobi SVD of A padded to a square
// matrix (independent of the complete orthogonal decomposition used by the solver).
VectorXd minNormSolve(const MatrixXd& A, const VectorXd& b) {
  const Eigen::Index N = std::max(A.rows(), A.cols());
  MatrixXd square = MatrixXd::Zero(N, N);
  square.topLeftCorner(A.rows(), A.cols()) = A;
  VectorXd rhs = VectorXd::Zero(N);
  rhs.head(A.rows()) = b;
  Eigen::JacobiSVD<MatrixXd, Eigen::NoQRPreconditioner> svd(
      square, Eigen::ComputeFullU | Eigen::ComputeFullV);
  svd.setThreshold(1e-12);
  return svd.solve(rhs).head(A.cols());
}

// Global minimum of ‖Ax − b‖ over the box by enumerating every assignment of each
// variable to {lower, upper, free}: the optimum lies on a face whose free columns are
// independent, where the least-squares point is unique, so the best feasible candidate
// is optimal.
double bruteForceResidual(const MatrixXd& A, const VectorXd& b, const VectorXd& lo,
                          const VectorXd& hi) {
  const int n = static_cast<int>(A.cols());
  int total = 1;
  for (int i = 0; i < n; ++i) {
    total *= 3;
  }
  double best = kInf;
  for (int code = 0; code < total; ++code) {
    VectorXd x = VectorXd::Zero(n);
    std::vector<int> freeIdx;
    bool valid = true;
    int c = code;
    for (int i = 0; i < n; ++i, c /= 3) {
      const int choice = c % 3;
      if (choice == 0) {
        freeIdx.push_back(i);
      } else if (choice == 1) {
        if (!std::isfinite(lo[i])) {
          valid = false;
        }
        x[i] = lo[i];
      } else {
        if (!std::isfinite(hi[i]) || hi[i] == lo[i]) {
          valid = false;
        }
        x[i] = hi[i];
      }
    }
    if (!valid) {
      continue;
    }
    if (!freeIdx.empty()) {
      MatrixXd Af(A.rows(), static_cast<Eigen::Index>(freeIdx.size()));
      VectorXd rhs = b;
      for (int i = 0; i < n; ++i) {
        if (std::find(freeIdx.begin(), freeIdx.end(), i) == freeIdx.end()) {
          rhs -= A.col(i) * x[i];
        }
      }
      for (std::size_t k = 0; k < freeIdx.size(); ++k) {
        Af.col(static_cast<Eigen::Index>(k)) = A.col(freeIdx[k]);
      }
      const VectorXd z = minNormSolve(Af, rhs);
      for (std::size_t k = 0; k < freeIdx.size(); ++k) {
        x[freeIdx[k]] = z[static_cast<Eigen::Index>(k)];
      }
    }
    bool feasible = true;
    for (int i = 0; i < n; ++i) {
      const double slack = 1e-12 * (1.0 + std::abs(x[i]));
      if (x[i] < lo[i] - slack || x[i] > hi[i] + slack) {
        feasible = false;
      }
    }
    if (feasible) {
      best = std::min(best, (A * x - b).norm());
    }
  }
  return best;
}

// KKT conditions of min ½‖Ax − b‖² on the box, to a tolerance.
void expectKkt(const MatrixXd& A, const VectorXd& b, const VectorXd& lo, const VectorXd& hi,
               const VectorXd& x) {
  const VectorXd g = A.transpose() * (A * x - b);
  const double tol = 1e-8 * (1.0 + A.norm() * (b.norm() + A.norm() * x.norm()));
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    ASSERT_GE(x[i], lo[i]);
    ASSERT_LE(x[i], hi[i]);
    if (x[i] > lo[i] && x[i] < hi[i]) {
      EXPECT_NEAR(g[i], 0.0, tol) << "free variable " << i;
    } else if (x[i] == lo[i] && x[i] < hi[i]) {
      EXPECT_GE(g[i], -tol) << "variable " << i << " at its lower bound";
    } else if (x[i] == hi[i] && x[i] > lo[i]) {
      EXPECT_LE(g[i], tol) << "variable " << i << " at its upper bound";
    }
  }
}

struct Problem {
  MatrixXd A;
  VectorXd b, lo, hi;
};

// kind: 0 unbounded, 1 lower only, 2 upper only, 3 two-sided, 4 fixed, 5 mixed.
Problem randomProblem(std::mt19937_64& rng, int kind, bool rankDeficient) {
  std::uniform_int_distribution<int> dimM(1, 7);
  std::uniform_int_distribution<int> dimN(1, 6);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Problem p;
  const int m = dimM(rng);
  const int n = dimN(rng);
  if (rankDeficient && n >= 2) {
    const int r = std::max(1, std::min(m, n) - 1 - static_cast<int>(rng() % 2));
    MatrixXd L(m, r);
    MatrixXd R(r, n);
    for (auto* M : {&L, &R}) {
      for (Eigen::Index i = 0; i < M->size(); ++i) {
        M->data()[i] = g(rng);
      }
    }
    p.A = L * R;
  } else {
    p.A.resize(m, n);
    for (Eigen::Index i = 0; i < p.A.size(); ++i) {
      p.A.data()[i] = g(rng);
    }
  }
  p.b.resize(m);
  for (int i = 0; i < m; ++i) {
    p.b[i] = 2.0 * g(rng);
  }
  p.lo.resize(n);
  p.hi.resize(n);
  for (int i = 0; i < n; ++i) {
    const int k = kind == 5 ? static_cast<int>(rng() % 5) : kind;
    const double a = u(rng);
    const double w = 0.05 + std::abs(u(rng));
    switch (k) {
      case 0:
        p.lo[i] = -kInf;
        p.hi[i] = kInf;
        break;
      case 1:
        p.lo[i] = a;
        p.hi[i] = kInf;
        break;
      case 2:
        p.lo[i] = -kInf;
        p.hi[i] = a;
        break;
      case 3:
        p.lo[i] = a;
        p.hi[i] = a + w;
        break;
      default:
        p.lo[i] = a;
        p.hi[i] = a;
        break;
    }
  }
  return p;
}

void checkAgainstBruteForce(int kind, bool rankDeficient, unsigned seed, int count) {
  std::mt19937_64 rng(seed);
  for (int trial = 0; trial < count; ++trial) {
    const Problem p = randomProblem(rng, kind, rankDeficient);
    const auto r = solveBoxLeastSquares(p.A, p.b, p.lo, p.hi);
    SCOPED_TRACE("kind " + std::to_string(kind) + " trial " + std::to_string(trial));
    EXPECT_TRUE(r.converged);
    EXPECT_NEAR(r.residual, (p.A * r.x - p.b).norm(), 1e-12);
    const double best = bruteForceResidual(p.A, p.b, p.lo, p.hi);
    EXPECT_NEAR(r.residual, best, 1e-9 * (1.0 + p.b.norm()));
    expectKkt(p.A, p.b, p.lo, p.hi, r.x);
  }
}

}  // namespace

TEST(AllocationBoxLeastSquares, UnboundedMatchesLeastSquares) {
  std::mt19937_64 rng(1);
  for (int trial = 0; trial < 50; ++trial) {
    const Problem p = randomProblem(rng, 0, trial % 2 == 1);
    const auto r = solveBoxLeastSquares(p.A, p.b, p.lo, p.hi);
    const VectorXd x = minNormSolve(p.A, p.b);
    EXPECT_TRUE(r.converged);
    EXPECT_NEAR(r.residual, (p.A * x - p.b).norm(), 1e-10);
  }
}

TEST(AllocationBoxLeastSquares, MatchesBruteForceOneSidedLower) {
  checkAgainstBruteForce(1, false, 11, 200);
}
TEST(AllocationBoxLeastSquares, MatchesBruteForceOneSidedUpper) {
  checkAgainstBruteForce(2, false, 12, 200);
}
TEST(AllocationBoxLeastSquares, MatchesBruteForceTwoSided) {
  checkAgainstBruteForce(3, false, 13, 200);
}
TEST(AllocationBoxLeastSquares, MatchesBruteForceMixedAndFixed) {
  checkAgainstBruteForce(5, false, 14, 300);
}
TEST(AllocationBoxLeastSquares, MatchesBruteForceRankDeficient) {
  for (int kind : {0, 1, 3, 5}) {
    checkAgainstBruteForce(kind, true, 20u + static_cast<unsigned>(kind), 200);
  }
}

TEST(AllocationBoxLeastSquares, DuplicateColumnsAndZeroColumn) {
  MatrixXd A(3, 4);
  A << 1, 1, 0, 0,  //
      2, 2, 0, 1,   //
      0, 0, 0, 1;
  const VectorXd b = (VectorXd(3) << 3, 6, -1).finished();
  const VectorXd lo = VectorXd::Zero(4);
  const VectorXd hi = VectorXd::Constant(4, 1.0);
  const auto r = solveBoxLeastSquares(A, b, lo, hi);
  EXPECT_TRUE(r.converged);
  // Columns 0 and 1 are equal (only x0 + x1 matters, capped at 2), column 2 is zero;
  // with x0 + x1 = 2 the residual is (1, 2 − x3, −1 − x3), smallest at x3 = 0.5.
  EXPECT_NEAR(r.x[0] + r.x[1], 2.0, 1e-12);
  EXPECT_NEAR(r.x[3], 0.5, 1e-12);
  EXPECT_NEAR(r.residual, std::sqrt(1.0 + 2.0 * 1.5 * 1.5), 1e-12);
  EXPECT_NEAR(r.residual, bruteForceResidual(A, b, lo, hi), 1e-12);
}

TEST(AllocationBoxLeastSquares, ClassicNonNegativeExample) {
  // min ‖Ax − b‖, x ≥ 0, with the unconstrained solution negative in one entry.
  MatrixXd A(4, 2);
  A << 1, 0, 0, 1, 1, 1, 1, -1;
  const VectorXd b = (VectorXd(4) << 2, -1, 1, 3).finished();
  const auto r = solveBoxLeastSquares(A, b, VectorXd::Zero(2), VectorXd::Constant(2, kInf));
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.x[1], 0.0, 1e-15);
  EXPECT_NEAR(r.x[0], 2.0, 1e-12);  // (2 + 1 + 3) / 3
  EXPECT_LE(r.iterations, 3 * 2 + 10);
}

TEST(AllocationBoxLeastSquares, EmptyProblems) {
  const auto r = solveBoxLeastSquares(MatrixXd(2, 0), VectorXd::Ones(2), VectorXd(0), VectorXd(0));
  EXPECT_EQ(r.x.size(), 0);
  EXPECT_NEAR(r.residual, std::sqrt(2.0), 1e-15);
  EXPECT_TRUE(r.converged);
}

TEST(AllocationBoxLeastSquares, IterationLimitReportsNotConverged) {
  MatrixXd A = MatrixXd::Identity(5, 5);
  const VectorXd b = VectorXd::Constant(5, 2.0);
  const auto r = solveBoxLeastSquares(A, b, VectorXd::Zero(5), VectorXd::Constant(5, 1.0), 1);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.iterations, 1);
}

TEST(AllocationBoxLeastSquares, InvalidInputNamesTheField) {
  const MatrixXd A = MatrixXd::Identity(3, 2);
  const VectorXd b = VectorXd::Ones(3);
  const VectorXd lo = VectorXd::Zero(2);
  const VectorXd hi = VectorXd::Ones(2);
  auto fieldOf = [](auto&& f) -> std::string {
    try {
      f();
    } catch (const InvalidInput& e) {
      return e.field();
    }
    return "<no throw>";
  };
  EXPECT_EQ(fieldOf([&] { solveBoxLeastSquares(A, VectorXd::Ones(2), lo, hi); }), "b");
  EXPECT_EQ(fieldOf([&] { solveBoxLeastSquares(A, b, VectorXd::Zero(3), hi); }), "lower");
  EXPECT_EQ(fieldOf([&] { solveBoxLeastSquares(A, b, lo, VectorXd::Ones(1)); }), "upper");
  MatrixXd bad = A;
  bad(1, 1) = std::nan("");
  EXPECT_EQ(fieldOf([&] { solveBoxLeastSquares(bad, b, lo, hi); }), "A");
  VectorXd badB = b;
  badB[2] = kInf;
  EXPECT_EQ(fieldOf([&] { solveBoxLeastSquares(A, badB, lo, hi); }), "b");
  VectorXd crossed = lo;
  crossed[1] = 2.0;
  EXPECT_EQ(fieldOf([&] { solveBoxLeastSquares(A, b, crossed, hi); }), "lower[1]");
  VectorXd nanHi = hi;
  nanHi[0] = std::nan("");
  EXPECT_EQ(fieldOf([&] { solveBoxLeastSquares(A, b, lo, nanHi); }), "upper[0]");
  VectorXd infLo = lo;
  infLo[0] = kInf;
  EXPECT_EQ(fieldOf([&] { solveBoxLeastSquares(A, b, infLo, VectorXd::Constant(2, kInf)); }),
            "lower[0]");
  EXPECT_EQ(fieldOf([&] { solveBoxLeastSquares(A, b, lo, hi, -1); }), "max_iterations");
}

// ---- Allocation on thruster layouts ----------------------------------------------------

namespace {

ThrusterLayout::WrenchVector randomFeasibleWrench(const ThrusterLayout& layout,
                                                  std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const VectorXd lo = layout.lowerBounds();
  const VectorXd hi = layout.upperBounds();
  VectorXd u(layout.actuatorCount());
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    u[i] = lo[i] + (hi[i] - lo[i]) * u01(rng);
  }
  return cubeplan::planner::wrenchOf(layout, u);
}

void expectWithinBounds(const ThrusterLayout& layout, const VectorXd& u) {
  const VectorXd lo = layout.lowerBounds();
  const VectorXd hi = layout.upperBounds();
  ASSERT_EQ(u.size(), layout.actuatorCount());
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    EXPECT_GE(u[i], lo[i]) << "actuator " << i;
    EXPECT_LE(u[i], hi[i]) << "actuator " << i;
  }
}

// 12 thrusters: for each axis k and with j = k + 1, l = k + 2 (mod 3), four thrusters
// pushing ±e_k located at ±0.05 e_j; they give forces ±e_k and torques ±e_l.
ThrusterLayout twelveThrusters() {
  std::vector<cubeplan::planner::Thruster> t;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d ek = Eigen::Vector3d::Unit(k);
    const Eigen::Vector3d ej = Eigen::Vector3d::Unit((k + 1) % 3);
    for (double push : {1.0, -1.0}) {
      for (double side : {1.0, -1.0}) {
        t.push_back({"c" + std::to_string(t.size()), 0.05 * side * ej, 2.0 * push * ek, 0.03, 0.0});
      }
    }
  }
  return ThrusterLayout("cube12", std::move(t), std::nullopt);
}

}  // namespace

TEST(AllocationLayout, T10ReproducesRandomFeasibleWrenches) {
  const ThrusterLayout layout = ThrusterLayout::t10();
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 2000; ++trial) {
    const auto w = randomFeasibleWrench(layout, rng);
    const auto a = layout.allocate(w);
    ASSERT_TRUE(a.feasible) << "trial " << trial;
    expectWithinBounds(layout, a.u);
    EXPECT_LE((cubeplan::planner::wrenchOf(layout, a.u) - w).norm(), 1e-9 * (1 + w.norm()));
    EXPECT_NEAR(a.residual, (layout.B() * a.u - w).norm(), 1e-15);
  }
}

TEST(AllocationLayout, T10SmallWrenchesInEveryDirection) {
  const ThrusterLayout layout = ThrusterLayout::t10();
  std::mt19937_64 rng(6);
  std::normal_distribution<double> g;
  for (int trial = 0; trial < 500; ++trial) {
    ThrusterLayout::WrenchVector w;
    for (int k = 0; k < 6; ++k) {
      w[k] = g(rng);
    }
    w *= 1e-3 / w.norm();
    const auto a = layout.allocate(w);
    ASSERT_TRUE(a.feasible);
    expectWithinBounds(layout, a.u);
    EXPECT_LE(a.residual, 1e-12);
    // The fast path leaves at least one thruster off.
    EXPECT_EQ(a.u.minCoeff(), 0.0);
  }
}

TEST(AllocationLayout, TooLargeWrenchIsInfeasibleWithResidual) {
  const ThrusterLayout layout = ThrusterLayout::t10();
  ThrusterLayout::WrenchVector w = ThrusterLayout::WrenchVector::Zero();
  w[3] = 1.0;  // 1 N along x; two thrusters give at most 0.04 N
  const auto a = layout.allocate(w);
  EXPECT_FALSE(a.feasible);
  expectWithinBounds(layout, a.u);
  EXPECT_NEAR(a.residual, 1.0 - 0.04, 1e-9);
  EXPECT_NEAR(a.residual, (layout.B() * a.u - w).norm(), 1e-12);
}

TEST(AllocationLayout, AcsPlusMinusXFiresOneThrusterAtATime) {
  const ThrusterLayout layout = ThrusterLayout::acsPlusMinusX();
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 500; ++trial) {
    ThrusterLayout::WrenchVector w = ThrusterLayout::WrenchVector::Zero();
    // Mostly feasible, sometimes beyond the thrust or the torque bound.
    const double scale = trial % 5 == 0 ? 2.0 : 1.0;
    w.head<3>() << 1e-3 * scale * u(rng), 1e-3 * u(rng), 1e-3 * u(rng);
    w[3] = 0.05 * scale * u(rng);
    const auto a = layout.allocate(w);
    expectWithinBounds(layout, a.u);
    EXPECT_TRUE(a.u[0] == 0.0 || a.u[1] == 0.0) << a.u.transpose();
    const bool fits = std::abs(w[0]) <= 1e-3 && std::abs(w[3]) <= 0.05;
    EXPECT_EQ(a.feasible, fits);
    if (fits) {
      EXPECT_NEAR(a.u[0] - a.u[1], w[3], 1e-15);
    }
  }
}

TEST(AllocationLayout, AcsPlusZCannotPull) {
  const ThrusterLayout layout = ThrusterLayout::acsPlusZ();
  ThrusterLayout::WrenchVector w;
  w << 1e-4, -2e-4, 3e-4, 0.0, 0.0, 0.03;
  auto a = layout.allocate(w);
  EXPECT_TRUE(a.feasible);
  EXPECT_NEAR(a.u[0], 0.03, 1e-15);
  EXPECT_NEAR(a.u[1], 1e-4, 1e-15);
  w[5] = -0.03;
  a = layout.allocate(w);
  EXPECT_FALSE(a.feasible);
  EXPECT_EQ(a.u[0], 0.0);
  EXPECT_NEAR(a.residual, 0.03, 1e-12);
}

TEST(AllocationLayout, VaccoAllocatesWithinItsRange) {
  const ThrusterLayout layout = ThrusterLayout::vacco();
  std::mt19937_64 rng(9);
  for (int trial = 0; trial < 500; ++trial) {
    const auto w = randomFeasibleWrench(layout, rng);
    const auto a = layout.allocate(w);
    ASSERT_TRUE(a.feasible);
    expectWithinBounds(layout, a.u);
  }
  ThrusterLayout::WrenchVector w = ThrusterLayout::WrenchVector::Zero();
  w[4] = 1e-3;  // force along body y: impossible
  const auto a = layout.allocate(w);
  EXPECT_FALSE(a.feasible);
  EXPECT_NEAR(a.residual, 1e-3, 1e-12);
}

TEST(AllocationLayout, CustomTwelveThrusterLayout) {
  const ThrusterLayout layout = twelveThrusters();
  EXPECT_EQ(layout.rank(), 6);
  EXPECT_TRUE(layout.positivelySpans());
  EXPECT_EQ(layout.mode(), cubeplan::planner::ActuationMode::FullyActuated);
  EXPECT_TRUE(layout.limitations().empty());
  EXPECT_LE((layout.B() * VectorXd::Ones(12)).norm(), 1e-15);
  std::mt19937_64 rng(10);
  for (int trial = 0; trial < 1000; ++trial) {
    const auto w = randomFeasibleWrench(layout, rng);
    const auto a = layout.allocate(w);
    ASSERT_TRUE(a.feasible);
    expectWithinBounds(layout, a.u);
    EXPECT_LE(a.residual, 1e-9 * (1 + w.norm()));
  }
}

TEST(AllocationLayout, AgreesWithBoxLeastSquaresOnInfeasibleWrenches) {
  const ThrusterLayout layout = ThrusterLayout::t10();
  std::mt19937_64 rng(12);
  std::normal_distribution<double> g;
  for (int trial = 0; trial < 200; ++trial) {
    ThrusterLayout::WrenchVector w;
    for (int k = 0; k < 6; ++k) {
      w[k] = 0.05 * g(rng);
    }
    const auto a = layout.allocate(w);
    const auto r = solveBoxLeastSquares(layout.B(), w, layout.lowerBounds(), layout.upperBounds());
    expectWithinBounds(layout, a.u);
    EXPECT_LE(a.residual, r.residual + 1e-12);
    EXPECT_EQ(a.feasible, r.residual <= 1e-9 * (1 + w.norm()));
  }
}

TEST(AllocationLayout, RejectsNonFiniteWrench) {
  const ThrusterLayout layout = ThrusterLayout::t10();
  ThrusterLayout::WrenchVector w = ThrusterLayout::WrenchVector::Zero();
  w[2] = std::nan("");
  try {
    (void)layout.allocate(w);
    FAIL() << "no throw";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "wrench");
  }
}
