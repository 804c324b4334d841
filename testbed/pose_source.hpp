#pragma once

#include <Eigen/Core>
#include <optional>
#include <stop_token>
#include <string>
#include <vector>

/// Where the testbed's vehicle poses come from: the LED tracker (a camera looking at the
/// vehicles' LEDs) or, later, the air-table simulator. Every consumer (the monitor, the
/// re-planner, the GUI, the command line) reads poses through this one interface.
namespace cubeplan::testbed {

/// Why an estimate has no pose (Found when it has one).
enum class PoseStatus {
  Found,           ///< the pose, its covariance and its fit are valid
  NoVehicle,       ///< nothing in the frame matches the vehicle's pattern
  TooFewLeds,      ///< fewer LEDs seen or matched than a trustworthy pose needs
  PoorFit,         ///< LEDs matched, but the fit's residual fails the gate
  SaturatedImage,  ///< the frame is mostly saturated (over-exposed, camera blinded)
  BlackImage,      ///< the frame is black (nothing above the detection floor)
  WrongSize,       ///< the frame's size is not the calibrated camera's (or it is empty)
};

/// A short name of the status ("found", "no vehicle", "too few LEDs", ...).
const char* toString(PoseStatus status);

/// One vehicle's pose at one time. The pose maps body to camera coordinates (OpenCV axes:
/// x right, y down, z forward): p_cam = R p_body + t.
struct PoseEstimate {
  std::string vehicle;
  double time = 0.0;  ///< s, the frame's time
  PoseStatus status = PoseStatus::NoVehicle;
  std::string reason;  ///< without a pose: what went wrong, in words (names numbers)
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();  ///< m
  /// Covariance of [δθ; δt]: δθ (rad) a small rotation about the camera axes applied on
  /// the left (R_true = exp([δθ]×) R), δt (m) the translation error. Zero without a pose.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  int inliers = 0;     ///< LEDs that support the pose
  double rmsPx = 0.0;  ///< RMS reprojection residual of those LEDs, px

  bool found() const { return status == PoseStatus::Found; }
};

/// The estimates of one frame: one per vehicle of the source, in vehicles() order.
struct PoseFrame {
  double time = 0.0;  ///< s
  std::vector<PoseEstimate> poses;
};

/// A stream of pose frames.
///
/// Contract: vehicles() is fixed at construction and may be called from any thread.
/// next() is called by one thread at a time (a source keeps state between frames, e.g. a
/// tracker's prediction); a source may be handed from one thread to another between calls.
/// A stop requested on the token (from any thread) makes a blocking next() return
/// std::nullopt promptly. Errors of the underlying input (an unreadable file, a camera
/// that went away) are thrown from next() with a message naming the input; a frame
/// without a pose is not an error (see PoseStatus).
class PoseSource {
 public:
  virtual ~PoseSource() = default;

  /// The vehicles reported, in the order of PoseFrame::poses.
  virtual const std::vector<std::string>& vehicles() const = 0;

  /// The next frame's estimates, or std::nullopt when the source has ended or `stop`
  /// was requested.
  virtual std::optional<PoseFrame> next(std::stop_token stop) = 0;
};

}  // namespace cubeplan::testbed
