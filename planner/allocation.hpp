#pragma once

#include <Eigen/Core>

namespace cubeplan::planner {

/// Result of solveBoxLeastSquares.
struct BoxLeastSquaresResult {
  Eigen::VectorXd x;       ///< the minimiser, lower ≤ x ≤ upper
  double residual = 0.0;   ///< ‖A x − b‖
  int iterations = 0;      ///< outer iterations (variables released from a bound)
  bool converged = false;  ///< the KKT conditions hold to rounding error
};

/// Bounded-variable least squares: minimises ‖A x − b‖ subject to lower ≤ x ≤ upper.
///
/// Bounds may be ±infinity (a variable with both bounds infinite is unconstrained) and
/// may coincide (a fixed variable). The method is the active-set algorithm of Stark and
/// Parker (BVLS, 1995), i.e. Lawson–Hanson NNLS generalised to two-sided bounds:
/// - start from x = clamp(0, lower, upper); a variable strictly inside its box is free,
///   the others sit on a bound;
/// - inner loop: solve the unconstrained least-squares problem over the free variables
///   (the bound ones held fixed) with a rank-revealing complete orthogonal decomposition,
///   which returns the minimum-norm solution when the free columns of A are dependent;
///   if that point leaves the box, step towards it only until the first free variable
///   reaches a bound, move that variable to the bound set and repeat;
/// - outer loop: release the bound variable whose gradient most strongly points into
///   its box (scaled by its column norm), until no such variable remains (KKT point).
/// Because the problem is convex the KKT point is a global minimiser; it is unique in
/// residual, not necessarily in x when A is rank deficient. A variable that cannot make
/// progress after release (degenerate geometry or rounding) is not released again until
/// the cost decreases, so the method cannot cycle.
///
/// maxIterations bounds the outer iterations; 0 selects the default 3n + 10. When it is
/// reached, the current feasible point is returned with converged = false.
///
/// Throws InvalidInput naming "b", "lower", "upper" (size mismatches), "A" or "b"
/// (non-finite entries), "lower[i]" / "upper[i]" (NaN, lower = +inf, upper = −inf, or
/// lower[i] > upper[i]) and "max_iterations" (negative).
BoxLeastSquaresResult solveBoxLeastSquares(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                                           const Eigen::VectorXd& lower,
                                           const Eigen::VectorXd& upper, int maxIterations = 0);

}  // namespace cubeplan::planner
