// The LED pose estimation on rendered frames of the acceptance set-up (f = 600 px,
// 640×480, 8 LEDs within a 10 cm cube, 1 m): rendering, detection alone, a tracking frame
// (detection, prediction, matching, SQPnP + LM, covariance) and a cold start among two
// patterns with 2 spurious blobs and 1 occluded LED. Accuracy figures and per-frame
// quantiles: `cubeplan-cli vpe --bench`.
#include <benchmark/benchmark.h>

#include <numbers>

#include "planner/so3.hpp"
#include "testbed/led_renderer.hpp"
#include "testbed/led_tracker.hpp"
#include "testbed/led_trials.hpp"

namespace tb = cubeplan::testbed;

namespace {

std::vector<tb::LedRendering> frames(int count, int spurious, int occluded) {
  const tb::CameraModel camera = tb::trialCamera();
  const auto patterns = tb::trialPatterns(2);
  std::vector<tb::LedRendering> out;
  for (int k = 0; k < count; ++k) {
    tb::CameraPose pose;
    pose.t = Eigen::Vector3d(0.05 * std::sin(0.1 * k), 0.04 * std::cos(0.13 * k), 1.0);
    pose.R = cubeplan::planner::so3::exp(
        Eigen::Vector3d(0.3 * std::sin(0.05 * k), 0.2 * std::cos(0.07 * k), 0.1 * k / count));
    tb::LedRenderOptions o;
    o.centreJitter = 0.3;
    o.spuriousBlobs = spurious;
    o.randomOccluded = occluded;
    o.seed = static_cast<std::uint64_t>(k + 1);
    out.push_back(tb::renderLeds(camera, {patterns[0]}, {pose}, o));
  }
  return out;
}

void BM_Render(benchmark::State& state) {
  const tb::CameraModel camera = tb::trialCamera();
  const auto patterns = tb::trialPatterns(1);
  tb::LedRenderOptions o;
  o.centreJitter = 0.3;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    o.seed = seed++;
    benchmark::DoNotOptimize(tb::renderLeds(camera, patterns, {tb::CameraPose{}}, o));
  }
}
BENCHMARK(BM_Render)->Unit(benchmark::kMillisecond);

void BM_Detect(benchmark::State& state) {
  const auto f = frames(64, 0, 0);
  const tb::CameraModel camera = tb::trialCamera();
  std::size_t k = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(tb::detectLeds(f[k++ % f.size()].image, camera));
}
BENCHMARK(BM_Detect)->Unit(benchmark::kMillisecond);

void BM_TrackingFrame(benchmark::State& state) {
  const auto f = frames(256, 0, 0);
  tb::LedTracker tracker(tb::trialCamera(), tb::trialPatterns(2));
  std::size_t k = 0;
  int found = 0;
  for (auto _ : state) {
    // The frames run forward then backward, so the motion stays smooth when they wrap.
    const std::size_t i = k % (2 * f.size());
    const auto& frame = f[i < f.size() ? i : 2 * f.size() - 1 - i];
    const auto r = tracker.process(frame.image, static_cast<double>(k++) / 30.0);
    found += r.frame.poses[0].found() ? 1 : 0;
  }
  state.counters["found"] = benchmark::Counter(found, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_TrackingFrame)->Unit(benchmark::kMillisecond);

void BM_ColdStart(benchmark::State& state) {
  const auto f = frames(64, 2, 1);
  tb::LedTracker tracker(tb::trialCamera(), tb::trialPatterns(2));
  std::size_t k = 0;
  int found = 0;
  for (auto _ : state) {
    tracker.reset();
    const auto r = tracker.process(f[k++ % f.size()].image, 0.0);
    found += r.frame.poses[0].found() ? 1 : 0;
  }
  state.counters["found"] = benchmark::Counter(found, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_ColdStart)->Unit(benchmark::kMillisecond);

}  // namespace
