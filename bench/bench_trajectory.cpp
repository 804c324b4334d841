// One full evaluation of an optimizer sample: splines → inversion → allocation → metrics,
// m = 4 waypoints, T = 300 s, controls every h = 0.5 s (601 samples), HCW on.
#include <benchmark/benchmark.h>

#include <numbers>

#include "planner/inversion.hpp"
#include "planner/metrics.hpp"
#include "waypoint_pool.hpp"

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
  const cubeplan::bench::WaypointPool pool(gen, 64);
  cp::Motion motion;
  cp::SampledTrajectory traj;
  std::size_t k = 0;
  double sink = 0.0;
  for (auto _ : state) {
    gen.generate(pool.positions[k % pool.size()], pool.attitudes[k % pool.size()], motion, traj);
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
