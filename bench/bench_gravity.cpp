// The polyhedron gravity (Werner–Scheeres): one exact field evaluation of a 5120-facet
// icosphere (the 5 000-facet model) near its surface, the acceleration alone, the
// cached field the planner uses (warm lattice), and the planner's own sample evaluation
// (crater-like descent, ACS+Z) in that field against constant gravity; and what the
// desktop application pays for the crater body of crater-acsz-polyhedron (11 232 facets):
// building its field from the imported mesh (the mesh already in the repository) and one
// exact acceleration at the start (the view's "down" arrow).
#include <benchmark/benchmark.h>

#include <random>

#include "../tests/planner/polyhedra.hpp"
#include "planner/environment.hpp"
#include "planner/inversion.hpp"
#include "planner/metrics.hpp"
#include "planner/polyhedron_gravity.hpp"
#include "scene/problem.hpp"
#include "scene/scenario.hpp"
#include "waypoint_pool.hpp"

namespace cp = cubeplan::planner;

namespace {

const cp::PolyhedronGravity& sphere5120() {
  static const cubeplan::testing::Polyhedron p = cubeplan::testing::icosphere(4, 100.0);
  static const cp::PolyhedronGravity g(p.vertices, p.triangles, 2000.0, 0.0, 0.25);
  return g;
}

std::vector<Eigen::Vector3d> pointsNearSurface(int n) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> d;
  std::vector<Eigen::Vector3d> out;
  for (int k = 0; k < n; ++k) {
    out.push_back(Eigen::Vector3d(d(rng), d(rng), d(rng)).normalized() * 101.0);
  }
  return out;
}

void BM_PolyhedronField5120Facets(benchmark::State& state) {
  const cp::PolyhedronGravity& g = sphere5120();
  const auto points = pointsNearSurface(64);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(g.evaluate(points[k++ % points.size()]));
  }
}

void BM_PolyhedronAcceleration5120Facets(benchmark::State& state) {
  const cp::PolyhedronGravity& g = sphere5120();
  const auto points = pointsNearSurface(64);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(g.acceleration(points[k++ % points.size()]));
  }
}

// The cached field with its Jacobian and Hessians, lattice already filled around a 2 m
// path (what the flatness map calls per control point).
void BM_PolyhedronCachedField(benchmark::State& state) {
  const cp::PolyhedronGravity& g = sphere5120();
  std::vector<Eigen::Vector3d> points;
  for (int k = 0; k < 256; ++k) {
    points.push_back(Eigen::Vector3d(0.0078 * k, 0.003 * k, 101.0 + 0.001 * k));
  }
  for (const auto& p : points) {
    (void)g.smooth(p);
  }
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(g.smooth(points[k++ % points.size()]));
  }
}

// One ACS+Z sample evaluation (T = 300 s, h = 0.5 s, m = 4) of a 3 m descent to 0.3 m
// above the sphere's north pole; arg 0: constant gravity of the same magnitude, arg 1:
// the polyhedron (warm cache).
void BM_SampleEvaluationInField(benchmark::State& state) {
  const bool polyhedron = state.range(0) == 1;
  auto field = std::shared_ptr<const cp::PolyhedronGravity>(&sphere5120(),
                                                            [](const cp::PolyhedronGravity*) {});
  const double g0 = field->acceleration(Eigen::Vector3d(0, 0, 100.3)).norm();
  const cp::Environment env = polyhedron
                                  ? cp::Environment::polyhedronGravity(field)
                                  : cp::Environment::constantGravity(Eigen::Vector3d(0, 0, -g0));
  cp::BoundaryConditions bc;
  bc.start.x = Eigen::Vector3d(-2.0, 0.0, 103.0);
  bc.goalPosition = Eigen::Vector3d(0.0, 0.0, 100.3);
  cp::GeneratorOptions opt;
  opt.horizon = 300.0;
  opt.waypoints = 4;
  const cp::TrajectoryGenerator gen(cp::Vehicle{}, env, cp::ThrusterLayout::acsPlusZ(), bc, opt);
  const cubeplan::bench::WaypointPool pool(gen, 64);
  cp::Motion motion;
  cp::SampledTrajectory traj;
  for (int s = 0; s < 64; ++s) {  // fill the lattice first
    gen.generate(pool.positions[s], pool.attitudes[s], motion, traj);
  }
  std::size_t k = 0;
  for (auto _ : state) {
    gen.generate(pool.positions[k % pool.size()], pool.attitudes[k % pool.size()], motion, traj);
    benchmark::DoNotOptimize(cp::computeMetrics(gen, traj));
    ++k;
  }
}

const cubeplan::scene::Scenario& craterScenario() {
  static const cubeplan::scene::Scenario s =
      cubeplan::scene::loadBuiltinScenario("crater-acsz-polyhedron").scenario;
  return s;
}

void BM_CraterBodyFieldBuild(benchmark::State& state) {
  const cubeplan::scene::Scenario& s = craterScenario();
  (void)cubeplan::scene::makePolyhedronGravity(s);  // imports the mesh once
  for (auto _ : state) {
    benchmark::DoNotOptimize(cubeplan::scene::makePolyhedronGravity(s));
  }
}

void BM_CraterBodyAcceleration(benchmark::State& state) {
  const cubeplan::scene::Scenario& s = craterScenario();
  const auto field = cubeplan::scene::makePolyhedronGravity(s);
  for (auto _ : state) {
    benchmark::DoNotOptimize(field->acceleration(s.start.x));
  }
}

}  // namespace

BENCHMARK(BM_CraterBodyFieldBuild)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CraterBodyAcceleration)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PolyhedronField5120Facets)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PolyhedronAcceleration5120Facets)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PolyhedronCachedField)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SampleEvaluationInField)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
