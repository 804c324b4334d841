#include "planner/local_descent.hpp"

#include <cmath>
#include <string>

#include "planner/errors.hpp"

namespace cubeplan::planner {

void DescentSettings::validate() const {
  if (maxSteps < 0) {
    throw InvalidInput("planner.descent_steps",
                       "expected an integer ≥ 0, found " + std::to_string(maxSteps));
  }
  const std::pair<double, const char*> positive[] = {{probe, "descent.probe"},
                                                     {band, "descent.band"},
                                                     {buffer, "descent.buffer"},
                                                     {active, "descent.active"},
                                                     {shortestStep, "descent.shortest_step"}};
  for (const auto& [value, field] : positive) {
    requirePositive(value, field);
  }
  if (shortestStep > 1.0) {
    throw InvalidInput("descent.shortest_step", "must be at most 1 (the unit step)");
  }
}

DescentResult descend(DescentEvaluator& ev, const Eigen::VectorXd& start,
                      const Evaluation& startEvaluation, const Eigen::MatrixXd& L,
                      const DescentSettings& s, std::stop_token stop) {
  DescentResult out;
  out.z = start;
  out.best = startEvaluation;
  const Eigen::Index n = L.cols();
  if (s.maxSteps <= 0 || n == 0 || !startEvaluation.feasible()) {
    return out;
  }
  std::vector<Eigen::VectorXd> accepted{start};
  Eigen::VectorXd current = start;
  double currentCost = ev.screen(current).cost;
  std::vector<double> keys, margins, trialKeys, trialMargins, probed;
  ev.criticalMargins(s.band, keys, margins);
  Eigen::VectorXd gradient(n), w(n), wt(n);
  std::vector<Eigen::VectorXd> marginGradients;
  for (int step = 0; step < s.maxSteps && !stop.stop_requested(); ++step) {
    ++out.steps;
    // 1. Forward differences of the screened cost and of the critical margins.
    marginGradients.assign(keys.size(), Eigen::VectorXd::Zero(n));
    for (Eigen::Index j = 0; j < n; ++j) {
      gradient[j] = (ev.screen(current + s.probe * L.col(j)).cost - currentCost) / s.probe;
      ev.marginsAt(keys, probed);
      for (std::size_t q = 0; q < keys.size(); ++q) {
        marginGradients[q][j] = (probed[q] - margins[q]) / s.probe;
      }
    }
    // 2. −∇, without the components that would lower an active margin (one pass, in
    // order). Holding every critical minimum this way stalls the descent (the direction
    // left is nearly uphill); the others are kept at the buffer in step 3.
    w = -gradient;
    for (std::size_t q = 0; q < keys.size(); ++q) {
      if (margins[q] > s.active) {
        continue;  // kept by the trial step's correction only
      }
      const Eigen::VectorXd& g = marginGradients[q];
      const double along = g.dot(w);
      const double g2 = g.squaredNorm();
      if (along < 0.0 && g2 > 0.0) {
        w -= (along / g2) * g;
      }
    }
    const double norm = w.norm();
    if (!(norm > 0.0) || !std::isfinite(norm)) {
      break;
    }
    w /= norm;
    // 3. Line search: the unit step, halved down to the shortest.
    bool improved = false;
    for (double t = 1.0; t >= s.shortestStep && !improved; t *= 0.5) {
      wt = t * w;
      for (int pass = 0; pass < 2; ++pass) {  // keep the linearised margins at the buffer
        for (std::size_t q = 0; q < keys.size(); ++q) {
          const double predicted = margins[q] + marginGradients[q].dot(wt);
          const double g2 = marginGradients[q].squaredNorm();
          if (predicted < s.buffer && g2 > 0.0) {
            wt += ((s.buffer - predicted) / g2) * marginGradients[q];
          }
        }
      }
      const Eigen::VectorXd trial = current + L * wt;
      const Evaluation e = ev.screen(trial);
      if (!e.provisional || !(e.cost < currentCost)) {
        continue;
      }
      if (ev.criticalMargins(s.band, trialKeys, trialMargins) < 0.0) {
        continue;
      }
      current = trial;
      currentCost = e.cost;
      keys.swap(trialKeys);
      margins.swap(trialMargins);
      accepted.push_back(trial);
      improved = true;
    }
    if (!improved) {
      break;
    }
  }
  out.accepted = static_cast<int>(accepted.size()) - 1;
  // 4. Verify: the last accepted sample, else bisect for the latest that passes.
  std::size_t lo = 0, hi = accepted.size();  // accepted[lo] passes (the start does)
  while (hi - lo > 1 && !stop.stop_requested()) {
    const std::size_t mid = hi == accepted.size() ? hi - 1 : (lo + hi) / 2;
    const Evaluation e = ev.evaluate(accepted[mid]);
    if (e.feasible() && e.cost < startEvaluation.cost) {
      lo = mid;
      out.best = e;
      out.z = accepted[mid];
      if (mid == accepted.size() - 1) {
        break;
      }
    } else {
      hi = mid;
    }
  }
  out.verified = static_cast<int>(lo);
  return out;
}

}  // namespace cubeplan::planner
