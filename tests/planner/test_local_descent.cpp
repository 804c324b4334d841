#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stop_token>
#include <string>
#include <vector>

#include "planner/errors.hpp"
#include "planner/local_descent.hpp"

namespace cp = cubeplan::planner;
using Eigen::Vector2d;
using Eigen::VectorXd;

namespace {

// A toy problem in the plane: cost ‖z − (3, 1)‖², one obstacle face at z₀ = 2 whose margin
// (the key 0) is 2 − z₀, a second one (key 1) at z₁ = −1 that stays far. The screen passes
// where both margins are ≥ 0 and gives the cost; the full evaluation agrees, except that
// it can be made stricter than the screen (z₀ ≤ fullLimit) to exercise the verification.
class Toy final : public cp::DescentEvaluator {
 public:
  double fullLimit = std::numeric_limits<double>::infinity();
  int screens = 0, evaluations = 0;

  cp::Evaluation screen(const VectorXd& z) override {
    ++screens;
    last_ = z;
    cp::Evaluation e = score(z);
    e.provisional = e.violation <= 0.0;
    return e;
  }
  cp::Evaluation evaluate(const VectorXd& z) override {
    ++evaluations;
    cp::Evaluation e = score(z);
    if (z[0] > fullLimit) {
      e.violation = 1.0;
    }
    return e;
  }
  double criticalMargins(double band, std::vector<double>& keys,
                         std::vector<double>& margins) override {
    const double m[2] = {2.0 - last_[0], last_[1] + 1.0};
    const double least = std::min(m[0], m[1]);
    keys.clear();
    margins.clear();
    for (int k = 0; k < 2; ++k) {
      if (m[k] < least + band) {
        keys.push_back(k);
        margins.push_back(m[k]);
      }
    }
    return least;
  }
  void marginsAt(const std::vector<double>& keys, std::vector<double>& margins) override {
    margins.resize(keys.size());
    for (std::size_t q = 0; q < keys.size(); ++q) {
      margins[q] = keys[q] == 0.0 ? 2.0 - last_[0] : last_[1] + 1.0;
    }
  }

  static cp::Evaluation score(const VectorXd& z) {
    cp::Evaluation e;
    e.cost = (z - Vector2d(3.0, 1.0)).squaredNorm();
    e.violation = std::max(0.0, z[0] - 2.0) + std::max(0.0, -1.0 - z[1]);
    return e;
  }

 private:
  VectorXd last_ = VectorXd::Zero(2);
};

const VectorXd kStart = Vector2d(0.0, -0.5);

// The descent from kStart in the plane's own coordinates, with a band that holds both faces.
cp::DescentResult descendFromStart(Toy& toy, int steps) {
  cp::DescentSettings s;
  s.maxSteps = steps;
  s.band = 0.5;
  return cp::descend(toy, kStart, Toy::score(kStart), Eigen::Matrix2d::Identity(), s);
}

}  // namespace

TEST(LocalDescent, ReachesTheConstrainedMinimumAndKeepsTheBuffer) {
  // The optimum on the face z₀ = 2 is (2, 1), cost 1. The descent slides along the face
  // (the active margin is held) and keeps the buffer: z₀ ≤ 2 − buffer.
  Toy toy;
  const cp::DescentResult r = descendFromStart(toy, 40);
  const double buffer = cp::DescentSettings{}.buffer;
  ASSERT_TRUE(r.best.feasible());
  // From 10.25 at the start to within 10⁻³ of the best the buffer leaves, (1 + buffer)².
  EXPECT_LT(r.best.cost, std::pow(1.0 + buffer, 2) + 1e-3);
  EXPECT_LE(r.z[0], 2.0 - 0.5 * buffer);
  EXPECT_NEAR(r.z[1], 1.0, 0.03);
  EXPECT_EQ(r.best.cost, Toy::score(r.z).cost);
  EXPECT_EQ(r.verified, r.accepted);
  EXPECT_EQ(toy.evaluations, 1);  // only the last accepted sample is evaluated in full
}

TEST(LocalDescent, ScalesByTheGivenFactor) {
  // In coordinates scaled by L the same descent reaches the same minimum.
  Toy toy;
  cp::DescentSettings s;
  s.maxSteps = 60;
  s.band = 0.5;
  Eigen::Matrix2d L;
  L << 0.5, 0.0, 0.2, 0.3;
  const cp::DescentResult r = cp::descend(toy, kStart, Toy::score(kStart), L, s);
  ASSERT_TRUE(r.best.feasible());
  EXPECT_LT(r.best.cost, 1.0 + 1e-2);
}

TEST(LocalDescent, AStricterFullEvaluationIsBisectedBack) {
  // The full evaluation rejects z₀ > 1: the last accepted samples fail it, and the result
  // is an accepted sample that passes, cheaper than the start, found by bisection.
  Toy toy;
  toy.fullLimit = 1.0;
  const cp::DescentResult r = descendFromStart(toy, 30);
  ASSERT_TRUE(r.best.feasible());
  EXPECT_LE(r.z[0], 1.0);
  EXPECT_LT(r.best.cost, Toy::score(kStart).cost);
  EXPECT_GT(r.verified, 0);
  EXPECT_LT(r.verified, r.accepted);
  // Bisection over the accepted samples: about log₂ of their number.
  EXPECT_LE(toy.evaluations, 2 + static_cast<int>(std::ceil(std::log2(r.accepted + 1))));
}

TEST(LocalDescent, NothingToDoReturnsTheStart) {
  Toy toy;
  cp::DescentSettings s;
  const cp::Evaluation e0 = Toy::score(kStart);
  s.maxSteps = 0;
  cp::DescentResult r = cp::descend(toy, kStart, e0, Eigen::Matrix2d::Identity(), s);
  EXPECT_EQ(r.z, kStart);
  EXPECT_EQ(r.steps, 0);
  EXPECT_EQ(toy.screens + toy.evaluations, 0);
  // A stop already requested: no step, the start.
  s.maxSteps = 10;
  std::stop_source stopped;
  stopped.request_stop();
  r = cp::descend(toy, kStart, e0, Eigen::Matrix2d::Identity(), s, stopped.get_token());
  EXPECT_EQ(r.z, kStart);
  EXPECT_EQ(r.steps, 0);
  // An infeasible start is returned as it is.
  cp::Evaluation bad = e0;
  bad.violation = 0.5;
  r = cp::descend(toy, kStart, bad, Eigen::Matrix2d::Identity(), s);
  EXPECT_EQ(r.z, kStart);
  EXPECT_FALSE(r.best.feasible());
}

TEST(LocalDescent, SettingsAreValidatedNamingTheField) {
  EXPECT_NO_THROW(cp::DescentSettings{}.validate());
  auto rejects = [](auto change, const std::string& field) {
    cp::DescentSettings s;
    change(s);
    try {
      s.validate();
      ADD_FAILURE() << field << ": no error";
    } catch (const cp::InvalidInput& e) {
      EXPECT_EQ(e.field(), field);
    }
  };
  rejects([](cp::DescentSettings& s) { s.maxSteps = -1; }, "planner.descent_steps");
  rejects([](cp::DescentSettings& s) { s.probe = 0.0; }, "descent.probe");
  rejects([](cp::DescentSettings& s) { s.band = std::nan(""); }, "descent.band");
  rejects([](cp::DescentSettings& s) { s.buffer = -1e-3; }, "descent.buffer");
  rejects([](cp::DescentSettings& s) { s.active = std::numeric_limits<double>::infinity(); },
          "descent.active");
  rejects([](cp::DescentSettings& s) { s.shortestStep = 2.0; }, "descent.shortest_step");
}

TEST(LocalDescent, Deterministic) {
  Toy a, b;
  const cp::DescentResult ra = descendFromStart(a, 14);
  const cp::DescentResult rb = descendFromStart(b, 14);
  EXPECT_EQ(ra.z, rb.z);
  EXPECT_EQ(ra.best.cost, rb.best.cost);
  EXPECT_EQ(a.screens, b.screens);
}
