// One re-plan cycle of the air-table receding-horizon planner (testbed/receding_horizon),
// one thread, in the closed loop of airtable-docking against the simulated puck: each
// benchmark iteration is one 50 ms cycle (pose sample, estimate, re-plan with the wall-time
// deadline, fan commands); the simulator's step is not timed. Episodes (seeds 1, 2, …, start
// offset ±10 cm / ±20°) restart when the puck docks. Counters: the cycle's wall time p50,
// p99 and max in ms, the same for the thread's CPU time (cpu_*: the cost on a core of its
// own), and the fraction of cycles that found a feasible plan.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <memory>
#include <numbers>

#include "scene/problem.hpp"
#include "scene/scenario.hpp"
#include "testbed/receding_horizon.hpp"

namespace tb = cubeplan::testbed;
namespace cs = cubeplan::scene;

namespace {

// CPU time of the calling thread, ms: what the cycle costs on a core of its own (the wall
// time also counts the waits of a shared machine).
double threadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

struct Episode {
  std::unique_ptr<tb::PuckSimulator> sim;
  std::unique_ptr<tb::PlanarEstimator> estimator;
  std::unique_ptr<tb::RecedingHorizonPlanner> planner;
  std::shared_ptr<const cubeplan::planner::PlanarWorld> world;
  double z = 0.0;
  double end = 0.0;
  bool first = true;
};

Episode startEpisode(const cs::Scenario& s, std::uint64_t seed,
                     const tb::RecedingHorizonSettings& rh) {
  Episode e;
  cs::ScenarioProblem sp = cs::makePlanningProblem(s);
  e.world = sp.planarWorld;
  tb::PuckConfig c = tb::puckConfigFor(s.vehicle.body, sp.problem.layout);
  c.thrustNoise = 1e-4;
  c.positionNoise = 0.001;
  c.attitudeNoise = 0.005;
  c.seed = seed;
  const double a = 0.1 * std::sin(1.7 * static_cast<double>(seed));
  const double b = 0.1 * std::cos(2.3 * static_cast<double>(seed));
  const double th = 20.0 * std::numbers::pi / 180.0 * std::sin(0.9 * static_cast<double>(seed));
  e.sim = std::make_unique<tb::PuckSimulator>(
      c, tb::PuckState{s.start.x.x() + a, s.start.x.y() + b, th, 0, 0, 0});
  tb::PuckConfig model = c;
  model.thrustNoise = 0.0;
  e.estimator = std::make_unique<tb::PlanarEstimator>(model, 0.001, 0.005);
  e.estimator->reset(e.sim->measurePose());
  e.z = s.start.x.z();
  cubeplan::planner::PlanningProblem p = sp.problem;
  p.boundary.start = tb::engineState(e.estimator->state(), e.z);
  p.optimizer.threads = 1;
  e.planner = std::make_unique<tb::RecedingHorizonPlanner>(p, rh);
  e.end = p.generator.horizon + 2.0 * rh.minimumHorizon + 30.0;
  return e;
}

void BM_ReplanCycle(benchmark::State& state) {
  const cs::Scenario s = cs::loadBuiltinScenario("airtable-docking").scenario;
  tb::RecedingHorizonSettings rh;
  rh.lockStep = false;  // the hard wall-time deadline
  std::uint64_t seed = 1;
  Episode e = startEpisode(s, seed, rh);
  std::vector<double> ms, cpu;
  int feasible = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = threadCpuMs();
    if (!e.first) {
      e.estimator->update(e.sim->measurePose());
    }
    e.first = false;
    tb::CycleReport rep;
    const std::vector<double> u =
        e.planner->cycle(e.sim->time(), tb::engineState(e.estimator->state(), e.z), &rep);
    const auto t1 = std::chrono::steady_clock::now();
    cpu.push_back(threadCpuMs() - c0);
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    feasible += rep.feasible ? 1 : 0;
    state.PauseTiming();
    e.sim->step(rh.period, u);
    e.estimator->predict(rh.period, u);
    const int dock = e.world->dockIndex();
    const bool docked =
        dock >= 0 && e.world->shapeClearance(static_cast<std::size_t>(dock),
                                             {e.sim->state().x, e.sim->state().y}) <= 0.0;
    if (docked || e.sim->time() >= e.end) {
      e = startEpisode(s, ++seed, rh);
    }
    state.ResumeTiming();
  }
  auto q = [](std::vector<double> v, double p) {
    std::sort(v.begin(), v.end());
    const auto k = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size())) - 1);
    return v[std::min(v.size() - 1, k)];
  };
  state.counters["p50_ms"] = q(ms, 0.5);
  state.counters["p99_ms"] = q(ms, 0.99);
  state.counters["max_ms"] = q(ms, 1.0);
  state.counters["cpu_p50_ms"] = q(cpu, 0.5);
  state.counters["cpu_p99_ms"] = q(cpu, 0.99);
  state.counters["cpu_max_ms"] = q(cpu, 1.0);
  state.counters["feasible"] = static_cast<double>(feasible) / static_cast<double>(ms.size());
  state.counters["episodes"] = static_cast<double>(seed);
}
BENCHMARK(BM_ReplanCycle)->Unit(benchmark::kMillisecond)->Iterations(3000);

}  // namespace
