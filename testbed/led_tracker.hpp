#pragma once

#include <Eigen/Core>
#include <array>
#include <functional>
#include <optional>
#include <stop_token>
#include <string>
#include <vector>

#include "testbed/camera.hpp"
#include "testbed/image.hpp"
#include "testbed/led_pattern.hpp"
#include "testbed/pose_source.hpp"

/// Visual pose estimation from LED markers: finds the LEDs in a camera frame, tells the
/// vehicles apart by their patterns and solves each vehicle's 6-DOF pose with its
/// covariance. The steps (docs/testbed.md, "LED pose estimation"):
///
/// 1. Detection (detectLeds): the frame's background level and noise from its histogram;
///    threshold, 8-connected components (cv::connectedComponentsWithStats), filtered by
///    area and bounding-box aspect; each spot's centre is the background-subtracted,
///    intensity-weighted centroid over its bounding box grown by a pixel; the centres are
///    undistorted (cv::undistortPoints) into the pinhole image of the same K.
/// 2. Cold start: pose hypotheses from P3P on ordered triples of spots against a few
///    well-shaped LED triples of each pattern (at most one shared LED pair, so that an
///    occluded LED leaves most of them whole); the rest of the pattern is reprojected and
///    a reprojected LED within hitPx of a spot is a hit. The vehicle is the pattern with
///    the most hits (ties: the lowest residual); each vehicle takes its spots, one spot
///    belongs to one vehicle.
/// 3. Tracking: a vehicle found in the previous frame is predicted at constant velocity
///    and its LEDs are matched to the nearest spots inside windowPx; it falls back to the
///    cold start when that fails.
/// 4. The pose: cv::solvePnP with SOLVEPNP_SQPNP on the matched LEDs, refined with
///    cv::solvePnPRefineLM, matches redone at the refined pose; the covariance is
///    (JᵀJ)⁻¹ scaled by the residual variance.
/// 5. Gates: a pose is reported only with at least minInliers LEDs and an RMS residual of
///    at most maxRmsPx; otherwise "no pose" with the reason (PoseStatus).
namespace cubeplan::testbed {

struct LedDetectorOptions {
  int minPeak = 40;                   ///< DN: a frame whose brightest pixel is below is black
  double maxSaturatedFraction = 0.2;  ///< above this fraction of pixels ≥ 250 DN: saturated
  double minContrast = 20.0;          ///< DN: the threshold is at least this above background
  double noiseFactor = 6.0;           ///< ... and at least this many background noise σ above it
  int minArea = 3;                    ///< px, the smallest spot
  int maxArea = 400;                  ///< px, the largest spot
  double maxAspect = 2.5;             ///< the longer over the shorter side of a spot's bounding box
  int maxSpots = 16;                  ///< only the brightest spots (by flux) are kept (at most 32)
};

struct LedTrackerOptions {
  LedDetectorOptions detector;
  double hitPx = 3.0;      ///< px: a reprojected LED this close to a spot supports a pose
  double windowPx = 12.0;  ///< px: tracking search radius around a predicted LED
  /// px: after a fit, a matched LED whose residual exceeds this (a merged or stray spot)
  /// is dropped and the pose fitted again, one at a time, the worst first.
  double outlierPx = 1.0;
  /// LEDs a tracked pose needs; 0: max(4, ⌊n/2⌋ + 1) for a pattern of n LEDs (5 of 8).
  int minInliers = 0;
  /// LEDs a cold-start pose needs (no prediction to lean on, so chance alignments of
  /// clutter must be ruled out); 0: max(minInliers, n − 3) (5 of 8).
  int coldMinInliers = 0;
  /// px: the largest RMS residual of a pose; a cold-start pose on fewer than n − 2 LEDs
  /// must stay within two thirds of it (chance alignments of clutter fit 5 points loosely).
  double maxRmsPx = 0.75;
  double minRange = 0.1;     ///< m: a pose nearer than this (or behind) is refused
  double minSigmaPx = 0.05;  ///< px: the floor of the residual σ that scales the covariance
};

/// A spot found in a frame.
struct LedSpot {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();        ///< centroid, px (distorted image)
  Eigen::Vector2d undistorted = Eigen::Vector2d::Zero();  ///< pinhole image of the same K, px
  int area = 0;                                           ///< pixels above threshold
  double peak = 0.0;                                      ///< DN above background
  double flux = 0.0;                                      ///< Σ DN above background
};

/// The spots of a frame, or why the frame is unusable (status not Found).
struct LedDetection {
  PoseStatus status = PoseStatus::Found;
  std::string reason;
  std::vector<LedSpot> spots;  ///< brightest first
  double background = 0.0;     ///< DN, the median
  double noise = 0.0;          ///< DN, robust σ of the background
  double threshold = 0.0;      ///< DN
};

/// Finds the LED spots of a frame (grey or B, G, R) of `camera`. Never throws for a bad
/// frame: the status says what is wrong with it (WrongSize, BlackImage, SaturatedImage).
LedDetection detectLeds(const Image& image, const CameraModel& camera,
                        const LedDetectorOptions& options = {});

/// How one vehicle was matched in a frame (for display and diagnosis).
struct LedVehicleMatch {
  std::vector<int> spotOfLed;  ///< for each LED, its spot's index in the frame, or −1
  /// Each LED reprojected at the estimated pose into the (distorted) image, px; empty
  /// without a pose.
  std::vector<Eigen::Vector2d> reprojected;
  bool tracked = false;  ///< found by tracking (true) or by the cold start (false)
};

struct LedTrackResult {
  PoseFrame frame;  ///< one estimate per vehicle, in pattern order
  LedDetection detection;
  std::vector<LedVehicleMatch> matches;  ///< one per vehicle
};

/// A frame for a tracker fed by a provider: the image and its time, s.
struct TimedImage {
  Image image;
  double time = 0.0;
};
/// Yields the next frame, or std::nullopt at the end (or when stop is requested); throws
/// for an input that cannot be read, naming it.
using FrameProvider = std::function<std::optional<TimedImage>(std::stop_token)>;

/// P3P (Grunert's quartic): the poses (R, t), p_cam = R p_body + t, that put the three
/// body points `body` on the three unit bearing vectors `bearing`; up to four. Exposed
/// for the tests (compared with cv::solveP3P there); hand-written because the cold start
/// runs thousands per frame and cv::solveP3P's per-call overhead is tens of µs.
int solveP3P(const std::array<Eigen::Vector3d, 3>& body,
             const std::array<Eigen::Vector3d, 3>& bearing, std::array<Eigen::Matrix3d, 4>& R,
             std::array<Eigen::Vector3d, 4>& t);

/// A pose solved from given correspondences by the tracker's own solver.
struct LedPoseSolution {
  bool ok = false;
  std::string reason;  ///< why not, when !ok
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  double rmsPx = 0.0;  ///< RMS residual in the pinhole image, px
};

/// The tracker's pose fit (cv::solvePnP with SOLVEPNP_SQPNP, cv::solvePnPRefineLM, the
/// covariance σ² (JᵀJ)⁻¹ with σ² = SSR / (2N − 6), at least minSigmaPx²) on given
/// correspondences: `body[i]` seen at `undistorted[i]` (pinhole pixels of camera.K), at
/// least 4. No matching and no outlier rejection: what the tracker would get were its
/// correspondences right (the noise floor of the trials).
LedPoseSolution solveLedPose(const CameraModel& camera, const std::vector<Eigen::Vector3d>& body,
                             const std::vector<Eigen::Vector2d>& undistorted,
                             double minSigmaPx = 0.05);

/// The LED tracker: one camera, the vehicles of a pattern file.
///
/// Thread-safety: as PoseSource. process() and next() change the tracks and must not run
/// concurrently; the tracker may move between threads between calls. Const members may
/// be called from any thread while no process() runs.
class LedTracker : public PoseSource {
 public:
  /// Throws std::invalid_argument for a camera without a size or no vehicles; the
  /// patterns are checked (checkLedVehicle). `provider` feeds next(); without one, next()
  /// returns std::nullopt and frames are given to process().
  LedTracker(CameraModel camera, std::vector<LedVehicle> vehicles, LedTrackerOptions options = {},
             FrameProvider provider = {});

  /// Estimates every vehicle's pose in `image` taken at `time` (s; increasing from frame
  /// to frame for the prediction).
  LedTrackResult process(const Image& image, double time);
  /// Forgets the tracks: the next frame starts cold.
  void reset();

  const std::vector<std::string>& vehicles() const override { return names_; }
  std::optional<PoseFrame> next(std::stop_token stop) override;

  const CameraModel& camera() const { return camera_; }
  const std::vector<LedVehicle>& patterns() const { return patterns_; }
  const LedTrackerOptions& options() const { return options_; }

 private:
  struct Track {
    bool active = false;
    double time = 0.0;
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    bool hasVelocity = false;
    Eigen::Vector3d omega = Eigen::Vector3d::Zero();     ///< rad/s, camera axes
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  ///< m/s
  };
  struct Pattern {
    std::vector<std::array<int, 3>> baseTriples;
    int minInliers = 4;
    int coldMinInliers = 4;
  };

  CameraModel camera_;
  std::vector<LedVehicle> patterns_;
  LedTrackerOptions options_;
  FrameProvider provider_;
  std::vector<std::string> names_;
  std::vector<Pattern> prepared_;
  std::vector<Track> tracks_;
};

}  // namespace cubeplan::testbed
