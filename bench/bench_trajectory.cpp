// One full evaluation of an optimizer sample: splines → inversion → allocation → metrics,
// m = 4 waypoints, T = 300 s, controls every h = 0.5 s (601 samples), HCW on.
#include <benchmark/benchmark.h>

#include <numbers>
#include <random>

#include "planner/inversion.hpp"
#include "planner/metrics.hpp"
#include "planner/so3.hpp"

namespace cp = cubeplan::planner;

namespace {

void evaluateSample(benchmark::State& state, const cp::ThrusterLayout& layout) {
  cp::BoundaryConditions bc;
  bc.goalPosition = Eigen::Vector3d(1.0, 0.0, 0.0);
  cp::GeneratorOptions opt;
  opt.horizon = 300.0;
  opt.waypoints = 4;
  opt.controlStep = 0.5;
  const cp::TrajectoryGenerator gen(cp::Vehicle{}, cp::Environment::hcw(), layout, bc, opt);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> n;
  // A pool of random waypoint sets, cycled through, so the branch predictor and the
  // allocation fast path see varied inputs.
  std::vector<Eigen::Matrix3Xd> positions(64);
  std::vector<std::vector<Eigen::Matrix3d>> attitudes(64);
  for (int s = 0; s < 64; ++s) {
    gen.straightLineWaypoints(positions[s], attitudes[s]);
    for (int i = 0; i < 4; ++i) {
      positions[s].col(i) += 0.3 * Eigen::Vector3d(n(rng), n(rng), n(rng));
      attitudes[s][i] =
          attitudes[s][i] * cp::so3::exp(0.3 * Eigen::Vector3d(n(rng), n(rng), n(rng)));
    }
  }
  cp::Motion motion;
  cp::SampledTrajectory traj;
  std::size_t k = 0;
  double sink = 0.0;
  for (auto _ : state) {
    gen.generate(positions[k % 64], attitudes[k % 64], motion, traj);
    const cp::Metrics m = cp::computeMetrics(gen, traj);
    sink += m.deltaV;
    ++k;
  }
  benchmark::DoNotOptimize(sink);
  state.counters["controls"] = gen.sampleCount();
  state.counters["ns_per_control"] = benchmark::Counter(
      static_cast<double>(gen.sampleCount()),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_SampleEvaluation_AcsPlusZ(benchmark::State& state) {
  evaluateSample(state, cp::ThrusterLayout::acsPlusZ());
}
void BM_SampleEvaluation_T10(benchmark::State& state) {
  evaluateSample(state, cp::ThrusterLayout::t10());
}
void BM_SampleEvaluation_AcsPlusMinusX(benchmark::State& state) {
  evaluateSample(state, cp::ThrusterLayout::acsPlusMinusX());
}

}  // namespace

BENCHMARK(BM_SampleEvaluation_AcsPlusZ)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SampleEvaluation_T10)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SampleEvaluation_AcsPlusMinusX)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
