#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "testbed/camera.hpp"
#include "testbed/image.hpp"
#include "testbed/led_pattern.hpp"
#include "testbed/led_renderer.hpp"
#include "testbed/led_tracker.hpp"
#include "testbed/worker_mailbox.hpp"

/// The camera view's worker: LED pose estimation of the frames of one source, on its own
/// thread, published as read-only snapshots (what the camera view dock shows).
///
/// Sources: an image file; a folder of images (its image files sorted by name, stepped
/// through or played); a live camera (VideoSource: a device index or what
/// cv::VideoCapture opens); or the synthetic renderer (renderLeds: the first vehicle of the
/// patterns moving on a smooth path chosen by a seed, about 1 m in front of the camera, so
/// the view is alive without hardware; its true pose is in the snapshot). The camera and
/// the LED patterns start as the trial set-up (trialCamera, trialPatterns(2)) until files
/// are loaded; a file that cannot be read is reported in errors and changes nothing.
///
/// Thread safety: every member function may be called from any thread and returns at
/// once (commands are queued and run in order on the worker). snapshot() returns the
/// latest snapshot; `onSnapshot`, called on the worker after each one is published, must
/// be cheap (posting an event to a GUI thread). The destructor stops the worker (a live
/// camera's read may take one frame time) and joins it; no callback runs after it returns.
namespace cubeplan::testbed {

enum class CameraViewSource { None, ImageFile, Folder, Live, Renderer };

/// One vehicle of a frame, ready to show.
struct CameraViewVehicle {
  PoseEstimate estimate;                     ///< status, reason, pose, covariance, fit
  std::vector<Eigen::Vector2d> reprojected;  ///< each LED at the pose, distorted px (found only)
  std::vector<int> spotOfLed;                ///< the LED's spot in the detection, or −1
  bool tracked = false;
  Eigen::Vector3d rollPitchYawDeg = Eigen::Vector3d::Zero();   ///< of R, z-y-x (R = Rz Ry Rx)
  Eigen::Vector3d sigmaPositionMm = Eigen::Vector3d::Zero();   ///< 1σ of x, y, z
  Eigen::Vector3d sigmaAttitudeDeg = Eigen::Vector3d::Zero();  ///< 1σ about the camera axes
  /// The 1σ ellipse of each reprojected LED (px, the pose covariance carried through the
  /// pinhole projection): semi-axes and the angle of the first from the image x axis.
  struct Ellipse {
    double a = 0, b = 0, angle = 0;
  };
  std::vector<Ellipse> ellipses;
  std::optional<CameraPose> truth;  ///< the renderer's pose of this vehicle, when rendered
};

struct CameraViewSnapshot {
  std::uint64_t serial = 0;  ///< increases with every snapshot
  CameraModel camera;
  std::string cameraLabel;  ///< the file read, or "trial camera (built in)"
  std::vector<LedVehicle> patterns;
  std::string patternsLabel;
  CameraViewSource source = CameraViewSource::None;
  std::string sourceLabel;  ///< the file, folder, camera or "renderer, seed N"
  bool playing = false;     ///< frames arrive by themselves (live, renderer, a played folder)
  int folderIndex = -1;     ///< the folder's image on show
  int folderCount = 0;
  std::shared_ptr<const Image> image;       ///< the frame on show (null: none)
  std::string frameLabel;                   ///< its file name or "frame N"
  double time = 0.0;                        ///< s, the frame's time given to the tracker
  long frames = 0;                          ///< frames processed since the source opened
  LedDetection detection;                   ///< the spots (centroids) of the frame
  std::vector<CameraViewVehicle> vehicles;  ///< one per pattern, in pattern order
  std::string status;                       ///< what the worker did last
  /// Every error so far, oldest first, each naming its file or source (append-only).
  std::vector<std::string> errors;
};

class CameraViewSession {
 public:
  explicit CameraViewSession(std::function<void()> onSnapshot = {});
  ~CameraViewSession();
  CameraViewSession(const CameraViewSession&) = delete;
  CameraViewSession& operator=(const CameraViewSession&) = delete;

  std::shared_ptr<const CameraViewSnapshot> snapshot() const;

  /// Reads a camera file (either format, readCameraFile) and uses it from the next frame.
  void loadCamera(const std::string& path);
  /// Reads an LED pattern file (loadLedPatterns) and uses it from the next frame.
  void loadPatterns(const std::string& path);
  void openImage(const std::string& path);
  void openFolder(const std::string& path);
  void openLive(const std::string& source);
  void openRenderer(std::uint64_t seed);
  /// Steps a folder by `delta` images (clamped); stops playing it.
  void step(int delta);
  /// Plays (or pauses) a folder or the renderer; a live camera always plays.
  void setPlaying(bool playing);
  /// s between frames of a played folder or the renderer (default 1/30 s).
  void setFrameInterval(double seconds);
  void closeSource();

 private:
  struct State;
  using Mailbox = WorkerMailbox<State, CameraViewSnapshot>;
  void post(Mailbox::Command command) { mailbox_.post(std::move(command)); }
  void run(std::stop_token stop);

  std::function<void()> onSnapshot_;
  Mailbox mailbox_{nullptr};
  std::unique_ptr<State> state_;  // the worker's own
  std::jthread worker_;           // last member: joined first
};

/// Roll, pitch, yaw (rad) of R = Rz(yaw) Ry(pitch) Rx(roll), pitch in [−π/2, π/2].
Eigen::Vector3d rollPitchYaw(const Eigen::Matrix3d& R);

/// The renderer source's pose of the vehicle at `time` (s) for `seed`: about 1 m along
/// the optical axis, within ±0.1 m across it, turning by up to about 25° (every LED of a
/// 10 cm pattern stays in a 640×480, f = 600 px view).
CameraPose rendererPose(std::uint64_t seed, double time);

}  // namespace cubeplan::testbed
