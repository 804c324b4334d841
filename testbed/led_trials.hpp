#pragma once

#include <cstdint>
#include <vector>

#include "testbed/camera.hpp"
#include "testbed/led_pattern.hpp"
#include "testbed/led_renderer.hpp"
#include "testbed/led_tracker.hpp"

/// Monte-Carlo trials of the LED pose estimation on rendered frames: the acceptance set-up
/// of the testbed (f = 600 px, 640×480, 8 LEDs within a 10 cm cube, 0.3 px noise on each
/// spot's centre), used by the tests, the benchmark and `cubeplan-cli vpe --bench`.
namespace cubeplan::testbed {

/// The trial camera: 640×480, fx = fy = 600 px, principal point at the image centre,
/// a mild barrel distortion (k1 = −0.12, k2 = 0.08, p1 = 5e-4, p2 = −3e-4).
CameraModel trialCamera();

/// `count` (1..3) different 8-LED patterns within a 10 cm cube (none symmetric, none
/// congruent to another), named "chaser", "target", "third".
std::vector<LedVehicle> trialPatterns(int count);

struct LedTrialOptions {
  int frames = 1000;
  double range = 1.0;  ///< m, the vehicle's mean distance along the optical axis
  /// true: one vehicle moving smoothly (30 frames/s), one tracker for the whole sequence;
  /// false: independent random poses, each frame a cold start (fresh tracker) with the
  /// visible vehicle drawn at random among the patterns.
  bool tracking = true;
  int patterns = 1;         ///< vehicles in the pattern set (the tracker looks for all of them)
  LedRenderOptions render;  ///< seed, spurious blobs and random occlusions are taken here
  std::uint64_t seed = 1;   ///< frame k renders with seed + k
  LedTrackerOptions tracker;
};

/// The acceptance limits a trial is judged by (RMS), and the per-frame "within 2×" test.
struct LedAccuracyLimits {
  double lateral = 0.5e-3;  ///< m
  double depth = 4e-3;      ///< m
  double rotationDeg = 0.5;
};

/// One frame of a trial, for diagnosis: the estimate's errors, how its LEDs were matched,
/// and the noise floor: the same solver on the frame's true correspondences.
struct LedTrialFrame {
  bool found = false;    ///< the visible vehicle got a pose
  bool within = false;   ///< ... the right vehicle only, every error within 2× the limits
  double lateral = 0.0;  ///< m
  double depth = 0.0;    ///< m, signed (truth − estimate)
  double rotationDeg = 0.0;
  int visibleLeds = 0;  ///< LEDs drawn that the detector found as their own spot
  int inliers = 0;
  int spuriousInliers = 0;  ///< LEDs matched to a spurious blob
  int misassigned = 0;      ///< LEDs matched to another LED's spot (or to no drawn spot)
  /// solveLedPose on the true correspondences (every detected LED, no spurious blob).
  bool oracle = false;
  bool oracleWithin = false;
  double oracleLateral = 0.0, oracleDepth = 0.0, oracleRotationDeg = 0.0;
};

struct LedTrialStats {
  int frames = 0;
  int found = 0;          ///< frames where the visible vehicle got a pose
  int wrongVehicle = 0;   ///< frames where a vehicle not in view got a pose
  int wrongStatus = 0;    ///< found frames whose pose misses 10× the limits (a wrong pose)
  double lateralRms = 0;  ///< m, √mean(ex² + ey²) over found frames
  double depthRms = 0;    ///< m
  double rotationRmsDeg = 0;
  double centroidRms = 0;  ///< px, per axis, isolated spots (≥ 8 px from any other)
  int centroidSamples = 0;
  double meanNees = 0;  ///< mean of eᵀ Σ⁻¹ e over found frames (6 for a consistent Σ)
  /// Fraction of frames with the right vehicle and its errors within twice the limits.
  double withinTwice = 0;
  /// The noise floor: the fraction of frames whose pose from the true correspondences
  /// (solveLedPose on the detected spots of the visible LEDs) is within twice the limits.
  double oracleWithinTwice = 0;
  std::vector<LedTrialFrame> perFrame;  ///< one per frame
  /// CPU time of the calling thread in LedTracker::process per frame, ms (one core's
  /// work, independent of what else the machine runs).
  std::vector<double> frameMs;
};

/// Runs the trials on the calling thread; deterministic for given options (but frameMs).
LedTrialStats runLedTrials(const LedTrialOptions& options, const LedAccuracyLimits& limits = {});

/// The q-quantile (0..1) of `values` (nearest rank); 0 when empty.
double quantile(std::vector<double> values, double q);

}  // namespace cubeplan::testbed
