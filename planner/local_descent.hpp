#pragma once

#include <Eigen/Core>

#include <stop_token>
#include <vector>

#include "planner/cross_entropy.hpp"

namespace cubeplan::planner {

/// What the local descent evaluates: a sample's screen and full evaluation
/// (SampleEvaluator), and the margin of its collision test along the motion, a function of
/// a key (the time) that is ≥ 0 where the test passes. Stateful (the margins are those of
/// the sample screened last) and used by one thread.
class DescentEvaluator {
 public:
  virtual ~DescentEvaluator() = default;

  virtual Evaluation screen(const Eigen::VectorXd& z) = 0;
  virtual Evaluation evaluate(const Eigen::VectorXd& z) = 0;

  /// Of the sample screened last: the least margin over its motion (+∞ without
  /// obstacles), and in `keys`, `margins` the margin's local minima within `band` of it.
  virtual double criticalMargins(double band, std::vector<double>& keys,
                                 std::vector<double>& margins) = 0;
  /// Of the sample screened last: the margins at `keys` (resized to match).
  virtual void marginsAt(const std::vector<double>& keys, std::vector<double>& margins) = 0;
};

struct DescentSettings {
  int maxSteps = 14;      ///< descent steps (each a gradient and a line search), ≥ 0
  double probe = 1e-3;    ///< finite-difference step, in the scaled coordinates
  double band = 0.02;     ///< m: minima of the margin this close to the least are kept
  double buffer = 0.001;  ///< m: the margin a step aims to keep at those minima
  double active = 0.002;  ///< m: minima below this margin must not fall along the direction
  double shortestStep = 1.0 / 32.0;  ///< the line search halves the step down to this

  /// InvalidInput naming "planner.descent_steps" (< 0) or "descent.probe", ".band",
  /// ".buffer", ".active", ".shortest_step" (each must be positive and finite,
  /// shortest_step ≤ 1).
  void validate() const;
};

struct DescentResult {
  Eigen::VectorXd z;  ///< the sample reached (the start when nothing was gained)
  Evaluation best;    ///< its full evaluation
  int steps = 0;      ///< steps taken (a gradient each)
  int accepted = 0;   ///< of those, the ones whose line search found a better sample
  int verified = 0;   ///< index of the returned sample among the accepted (0: the start)
};

/// A projected, preconditioned descent on the screened cost from a feasible sample
/// (docs/engine.md, "Local descent"). In the coordinates w of z = z₀ + L w it takes the
/// gradient of the screened cost by forward differences, removes from −∇ the components
/// that would lower the collision margin at its critical minima (their gradients by the
/// same differences), and searches along the result with halving steps; a trial step is
/// moved back along those gradients so that their linearised margins keep `buffer`. A
/// trial is accepted when its screen passes at a lower screened cost and its margin stays
/// ≥ 0. Only the last accepted sample is evaluated in full; when that fails (or does not
/// beat `start`), the accepted ones are bisected for the latest that passes. So the result
/// is `start` or a sample whose full evaluation is feasible and cheaper. Deterministic;
/// returns what it has when `stop` is requested.
DescentResult descend(DescentEvaluator& evaluator, const Eigen::VectorXd& start,
                      const Evaluation& startEvaluation, const Eigen::MatrixXd& L,
                      const DescentSettings& settings, std::stop_token stop = {});

}  // namespace cubeplan::planner
