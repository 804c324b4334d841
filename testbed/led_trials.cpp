#include "testbed/led_trials.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <numbers>
#include <random>
#include <stdexcept>

#include "planner/so3.hpp"

namespace cubeplan::testbed {

namespace so3 = planner::so3;

namespace {

double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

CameraPose trajectoryPose(double range, double time) {
  CameraPose p;
  p.t = Eigen::Vector3d(0.10 * range * std::sin(0.7 * time),
                        0.08 * range * std::sin(0.5 * time + 1.0),
                        range * (1.0 + 0.05 * std::sin(0.3 * time)));
  p.R = so3::exp(Eigen::Vector3d(0.25 * std::sin(0.4 * time), 0.20 * std::sin(0.33 * time + 0.5),
                                 0.35 * std::sin(0.25 * time)));
  return p;
}

CameraPose randomPose(double range, std::mt19937_64& rng) {
  CameraPose p;
  p.t = Eigen::Vector3d((2.0 * uniform01(rng) - 1.0) * 0.12 * range,
                        (2.0 * uniform01(rng) - 1.0) * 0.09 * range,
                        range * (1.0 + 0.05 * (2.0 * uniform01(rng) - 1.0)));
  // A uniformly random axis, an angle up to 40°.
  const double z = 2.0 * uniform01(rng) - 1.0;
  const double phi = 2.0 * std::numbers::pi * uniform01(rng);
  const double s = std::sqrt(1.0 - z * z);
  const Eigen::Vector3d axis(s * std::cos(phi), s * std::sin(phi), z);
  p.R = so3::exp(axis * (40.0 * std::numbers::pi / 180.0) * uniform01(rng));
  return p;
}

}  // namespace

CameraModel trialCamera() {
  CameraModel c;
  c.width = 640;
  c.height = 480;
  c.K << 600.0, 0.0, 319.5, 0.0, 600.0, 239.5, 0.0, 0.0, 1.0;
  c.distortion = {-0.12, 0.08, 5e-4, -3e-4, 0.0};
  c.name = "trial";
  return c;
}

std::vector<LedVehicle> trialPatterns(int count) {
  if (count < 1 || count > 3)
    throw std::invalid_argument("trialPatterns: 1 to 3 patterns");
  // Cube corners moved apart irregularly (cm), so that no rotation maps one pattern onto
  // itself or onto another, and the near and far faces' LEDs do not line up face-on.
  const double cm = 0.01;
  const std::vector<std::vector<Eigen::Vector3d>> sets = {
      {{-5, -5, -5},
       {5, -5, -3},
       {5, 5, -5},
       {-4, 4, -2},
       {-2, -5, 5},
       {5, -1, 5},
       {2, 5, 4},
       {-5, 1, 5}},
      {{-5, -3, -5},
       {4, -5, -5},
       {5, 5, -1},
       {-2, 5, -5},
       {-5, -5, 3},
       {5, -2, 5},
       {0, 3, 5},
       {-5, 5, 5}},
      {{-5, 0, -5},
       {1, -5, -5},
       {5, 2, -4},
       {-5, 5, -1},
       {-3, -5, 4},
       {5, -5, 1},
       {4, 5, 5},
       {-1, 1, 5}},
  };
  const char* names[] = {"chaser", "target", "third"};
  std::vector<LedVehicle> out;
  for (int i = 0; i < count; ++i) {
    LedVehicle v;
    v.name = names[i];
    for (const Eigen::Vector3d& p : sets[static_cast<std::size_t>(i)])
      v.leds.push_back(p * cm);
    out.push_back(std::move(v));
  }
  return out;
}

double quantile(std::vector<double> values, double q) {
  if (values.empty())
    return 0.0;
  std::sort(values.begin(), values.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size())));
  return values[std::min(values.size() - 1, rank == 0 ? 0 : rank - 1)];
}

LedTrialStats runLedTrials(const LedTrialOptions& o, const LedAccuracyLimits& lim) {
  const CameraModel camera = trialCamera();
  const std::vector<LedVehicle> patterns = trialPatterns(o.patterns);
  std::mt19937_64 rng(o.seed ^ 0x9e3779b97f4a7c15ull);
  LedTracker tracker(camera, patterns, o.tracker);
  LedTrialStats st;
  double sLat = 0, sDepth = 0, sRot = 0, sCentroid = 0, sNees = 0;
  int within = 0, oracleWithin = 0;
  for (int k = 0; k < o.frames; ++k) {
    const double time = k / 30.0;
    int visible = 0;
    CameraPose truth;
    if (o.tracking) {
      truth = trajectoryPose(o.range, time);
    } else {
      visible = static_cast<int>(uniform01(rng) * o.patterns);
      visible = std::min(visible, o.patterns - 1);
      truth = randomPose(o.range, rng);
      tracker.reset();
    }
    LedRenderOptions ro = o.render;
    ro.seed = o.seed + static_cast<std::uint64_t>(k);
    const LedRendering frame =
        renderLeds(camera, {patterns[static_cast<std::size_t>(visible)]}, {truth}, ro);
    // The thread's CPU time: what one core spends, whatever else the machine runs.
    timespec c0{}, c1{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c0);
    const LedTrackResult r = tracker.process(frame.image, time);
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c1);
    st.frameMs.push_back(1e3 * static_cast<double>(c1.tv_sec - c0.tv_sec) +
                         1e-6 * static_cast<double>(c1.tv_nsec - c0.tv_nsec));
    ++st.frames;
    // Each detected spot's identity: the LED (index) or spurious blob (−2) drawn nearest
    // it within 1.5 px, else −1. Centroids of isolated spots against where they were drawn.
    const LedVehicle& pattern = patterns[static_cast<std::size_t>(visible)];
    std::vector<Eigen::Vector2d> drawn;
    std::vector<int> drawnId;
    for (const RenderedLed& l : frame.leds)
      if (l.visible) {
        drawn.push_back(l.centre);
        drawnId.push_back(l.led);
      }
    for (const Eigen::Vector2d& c : frame.spurious) {
      drawn.push_back(c);
      drawnId.push_back(-2);
    }
    std::vector<int> spotId(r.detection.spots.size(), -1);
    std::vector<Eigen::Vector3d> trueBody;
    std::vector<Eigen::Vector2d> truePx;
    for (std::size_t si = 0; si < r.detection.spots.size(); ++si) {
      const LedSpot& s = r.detection.spots[si];
      std::size_t nearest = drawn.size();
      double dn = 1e9, second = 1e9;
      for (std::size_t i = 0; i < drawn.size(); ++i) {
        const double d = (drawn[i] - s.pixel).norm();
        if (d < dn) {
          second = dn;
          dn = d;
          nearest = i;
        } else {
          second = std::min(second, d);
        }
      }
      if (dn > 1.5)
        nearest = drawn.size();
      if (nearest < drawn.size()) {
        spotId[si] = drawnId[nearest];
        if (drawnId[nearest] >= 0) {
          trueBody.push_back(pattern.leds[static_cast<std::size_t>(drawnId[nearest])]);
          truePx.push_back(s.undistorted);
        }
      }
      if (nearest < drawn.size() && second >= 8.0) {
        sCentroid += (s.pixel - drawn[nearest]).squaredNorm();
        st.centroidSamples += 2;
      }
    }
    auto withinTwice = [&](double lat, double depth, double rotDeg) {
      return lat <= 2 * lim.lateral && std::abs(depth) <= 2 * lim.depth &&
             rotDeg <= 2 * lim.rotationDeg;
    };
    LedTrialFrame tf;
    tf.visibleLeds = static_cast<int>(trueBody.size());
    if (const LedPoseSolution floor = solveLedPose(camera, trueBody, truePx, o.tracker.minSigmaPx);
        floor.ok) {
      const Eigen::Vector3d dt = truth.t - floor.t;
      tf.oracle = true;
      tf.oracleLateral = std::hypot(dt.x(), dt.y());
      tf.oracleDepth = dt.z();
      tf.oracleRotationDeg =
          so3::log(truth.R * floor.R.transpose()).norm() * 180.0 / std::numbers::pi;
      tf.oracleWithin = withinTwice(tf.oracleLateral, tf.oracleDepth, tf.oracleRotationDeg);
    }
    if (tf.oracleWithin)
      ++oracleWithin;
    const std::vector<int>& spotOfLed = r.matches[static_cast<std::size_t>(visible)].spotOfLed;
    for (std::size_t i = 0; i < spotOfLed.size(); ++i) {
      if (spotOfLed[i] < 0)
        continue;
      const int id = spotId[static_cast<std::size_t>(spotOfLed[i])];
      if (id == -2)
        ++tf.spuriousInliers;
      else if (id != static_cast<int>(i))
        ++tf.misassigned;
    }
    bool wrong = false;
    for (std::size_t v = 0; v < r.frame.poses.size(); ++v)
      if (static_cast<int>(v) != visible && r.frame.poses[v].found())
        wrong = true;
    st.wrongVehicle += wrong ? 1 : 0;
    const PoseEstimate& e = r.frame.poses[static_cast<std::size_t>(visible)];
    if (!e.found()) {
      st.perFrame.push_back(tf);
      continue;
    }
    ++st.found;
    const Eigen::Vector3d dt = truth.t - e.t;
    const Eigen::Vector3d dth = so3::log(truth.R * e.R.transpose());
    const double lat = std::hypot(dt.x(), dt.y());
    const double rotDeg = dth.norm() * 180.0 / std::numbers::pi;
    sLat += lat * lat;
    sDepth += dt.z() * dt.z();
    sRot += rotDeg * rotDeg;
    Eigen::Matrix<double, 6, 1> err;
    err << dth, dt;
    sNees += err.dot(e.covariance.ldlt().solve(err));
    if (lat > 10 * lim.lateral || std::abs(dt.z()) > 10 * lim.depth ||
        rotDeg > 10 * lim.rotationDeg)
      ++st.wrongStatus;
    tf.found = true;
    tf.lateral = lat;
    tf.depth = dt.z();
    tf.rotationDeg = rotDeg;
    tf.inliers = e.inliers;
    tf.within = !wrong && withinTwice(lat, dt.z(), rotDeg);
    if (tf.within)
      ++within;
    st.perFrame.push_back(tf);
  }
  if (st.found > 0) {
    st.lateralRms = std::sqrt(sLat / st.found);
    st.depthRms = std::sqrt(sDepth / st.found);
    st.rotationRmsDeg = std::sqrt(sRot / st.found);
    st.meanNees = sNees / st.found;
  }
  if (st.centroidSamples > 0)
    st.centroidRms = std::sqrt(sCentroid / st.centroidSamples);
  st.withinTwice = st.frames > 0 ? static_cast<double>(within) / st.frames : 0.0;
  st.oracleWithinTwice = st.frames > 0 ? static_cast<double>(oracleWithin) / st.frames : 0.0;
  return st;
}

}  // namespace cubeplan::testbed
