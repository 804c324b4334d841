#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "testbed/calibration.hpp"
#include "testbed/image.hpp"
#include "testbed/worker_mailbox.hpp"

/// An interactive calibration on a worker thread: views come from image files (or
/// folders) and from a live camera (cv::VideoCapture: a device index such as "0", or a
/// video file, stream URL or image sequence pattern such as "frames/%03d.png"); the
/// board is detected, the camera calibrated and the views judged there, and every step
/// ends with a new read-only snapshot.
///
/// Live capture adds a view by itself when the board is held still (its points move
/// less than StillRule::pixels on average between frames, for StillRule::frames frames
/// in a row) and the view is new by ROS's rule (L1 distance of X, Y, Size, Skew above 0.2
/// to every kept view). Files are all kept (the snapshot says which of them ROS's rule
/// would have kept). Live capture keeps at most maxLiveViews views (30, OpenCV
/// interactive-calibration's maxFramesNum): when a capture takes the count above it, the
/// session recalibrates with the new view and then drops the view interactive-calibration
/// drops (interactiveWorstView: the worst mix of reprojection error and coverage; it may
/// be the new one) and recalibrates without it; the status says which and
/// droppedViews lists every view dropped so.
///
/// Thread safety: every member function may be called from any thread and returns at
/// once (commands are queued and run in order on the worker). snapshot() returns the
/// latest snapshot; `onSnapshot`, called on the worker after each one is published, must
/// be cheap (posting an event to a GUI thread is the intended use). The destructor stops
/// the worker (between two images; a calibration under way finishes first, about a
/// second for 13 views) and joins it; no callback runs after it returns.
namespace cubeplan::testbed {

struct CalibrationView {
  std::string label;  ///< the file's name, or "camera frame N"
  std::shared_ptr<const Image> image;
  Detection detection;
  ViewMetrics metrics;
};

struct CalibrationSnapshot {
  std::uint64_t serial = 0;  ///< increases with every snapshot
  Board board;
  CalibrationFlags flags;
  std::vector<CalibrationView> views;
  /// Absent with fewer than 3 views or when the calibration failed (calibrationProblem).
  std::optional<CalibrationResult> result;
  std::string calibrationProblem;
  Coverage coverage;
  RosProgress ros;
  std::optional<Verdict> interactiveVerdict;  ///< needs a result
  Verdict rosVerdict;
  /// The image on show: the latest camera frame, or the selected (or last added) view.
  std::shared_ptr<const Image> current;
  std::shared_ptr<const Image> currentUndistorted;  ///< with a result
  Detection currentDetection;
  std::string currentLabel;
  int selectedView = -1;  ///< index into views, -1 for a camera frame or none
  bool cameraOpen = false;
  std::string cameraSource;
  bool busy = false;   ///< commands are waiting or running
  std::string status;  ///< what the worker did last, for a status line
  /// Every error so far, oldest first, each naming its file or source (append-only: a
  /// consumer shows those beyond the count it has shown).
  std::vector<std::string> errors;
  /// Labels of the live views dropped by the interactive-calibration cap, oldest first.
  std::vector<std::string> droppedViews;
};

class CalibrationSession {
 public:
  struct StillRule {
    double pixels = 1.5;  ///< mean point motion between frames, px
    int frames = 3;       ///< frames in a row
  };

  explicit CalibrationSession(std::function<void()> onSnapshot = {});
  ~CalibrationSession();
  CalibrationSession(const CalibrationSession&) = delete;
  CalibrationSession& operator=(const CalibrationSession&) = delete;

  std::shared_ptr<const CalibrationSnapshot> snapshot() const;

  /// Reads the files (a folder: its image files, sorted by name), detects the board and
  /// keeps every view that shows it; a missing or unreadable file, or one without the
  /// board, is reported in errors. Then recalibrates.
  void addFiles(std::vector<std::string> paths);
  /// Drops view `index` (of the latest snapshot) and recalibrates.
  void dropView(std::size_t index);
  /// Shows view `index` (with its undistorted preview) as the current image.
  void selectView(std::size_t index);
  /// Removes every view.
  void clear();
  /// Changes the board: every view is detected again (views without it are dropped and
  /// reported), then recalibrated.
  void setBoard(const Board& board);
  void setFlags(const CalibrationFlags& flags);
  void setStillRule(const StillRule& rule);
  /// The live-capture cap (at least 3; kInteractiveMaxFrames by default). Views added
  /// from files are not capped (nor dropped when the cap is lowered).
  void setMaxLiveViews(int views);
  /// Opens a live source (all digits: a device index) and starts automatic capture.
  void openCamera(const std::string& source);
  void closeCamera();

 private:
  struct State;
  using Mailbox = WorkerMailbox<State, CalibrationSnapshot>;
  void post(Mailbox::Command command) { mailbox_.post(std::move(command)); }
  void run(std::stop_token stop);

  std::function<void()> onSnapshot_;
  Mailbox mailbox_{nullptr};
  std::unique_ptr<State> state_;  // the worker's own
  std::jthread worker_;           // last member: joined first
};

}  // namespace cubeplan::testbed
