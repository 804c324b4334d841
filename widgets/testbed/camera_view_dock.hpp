#pragma once

#include <Eigen/Geometry>
#include <QDockWidget>
#include <QImage>
#include <QPointer>
#include <QWidget>
#include <memory>

#include "testbed/camera_view_session.hpp"
#include "widgets/testbed/session_errors.hpp"
#include "widgets/view/scene_view.hpp"

class QCheckBox;
class QDoubleSpinBox;
class QLabel;
class QLineEdit;
class QPushButton;
class QSpinBox;
class QTextBrowser;

namespace cubeplan::widgets {

/// A camera frame with the LED tracking drawn over it: each detected spot's centroid (a
/// cyan cross), each vehicle's pattern reprojected at its estimated pose (magenta rings
/// joined to the spot each LED was matched to) and, optionally, the 1σ ellipse of each
/// reprojected LED magnified 20× (at true size it is a small fraction of a pixel).
class LedImageView : public QWidget {
  Q_OBJECT
 public:
  explicit LedImageView(QWidget* parent = nullptr);
  void setFrame(std::shared_ptr<const testbed::CameraViewSnapshot> snapshot);
  void setEllipses(bool shown);
  QSize sizeHint() const override { return {480, 360}; }

 protected:
  void paintEvent(QPaintEvent* event) override;

 private:
  std::shared_ptr<const testbed::CameraViewSnapshot> snapshot_;
  QImage image_;
  bool ellipses_ = true;
};

/// The camera view (Testbed ▸ Camera View), a dock: a camera file (either format) and an
/// LED pattern file (the built-in trial camera and patterns until they are chosen); the
/// image source (an image file, a folder stepped or played through, a live camera by
/// device index or path, or the synthetic renderer with a vehicle moving on a seeded
/// path); the frame with detections and the matched patterns reprojected; each vehicle's
/// estimated pose (x, y, z, roll/pitch/yaw, inliers, RMS) with its 1σ, or "no pose:
/// <reason>".
///
/// The estimated vehicles are drawn in the 3-D view (setSceneView) through the camera
/// placement: the camera's pose in the scene frame, position (m) and roll/pitch/yaw
/// (degrees, R = Rz(yaw) Ry(pitch) Rx(roll), camera axes x right, y down, z forward →
/// scene axes). The default, (0, 0, 1) m and roll 180°, looks straight down at the origin
/// from 1 m (the renderer's vehicle, 1 m in front of the camera, lands near the origin),
/// image right along scene x and image down along scene −y. A vehicle's scene
/// pose is T_scene←camera · T_camera←body.
///
/// All tracking runs on a testbed::CameraViewSession worker; the dock shows its latest
/// snapshot (latest-only) and never waits for it. Errors (a missing file, a bad camera or
/// pattern file, a camera that does not open) are shown in a message box (object name
/// "errorMessage") and change nothing else.
class CameraViewDock : public QDockWidget {
  Q_OBJECT

 public:
  explicit CameraViewDock(QWidget* parent = nullptr);
  ~CameraViewDock() override;

  /// The 3-D view to draw the estimated vehicles into (null: none).
  void setSceneView(SceneView* view);

  void loadCamera(const QString& path);
  void loadPatterns(const QString& path);
  void openImage(const QString& path);
  void openFolder(const QString& path);
  void openLive(const QString& source);
  void openRenderer(quint64 seed);
  void step(int delta);
  void setPlaying(bool playing);
  /// s between frames of the renderer or a played folder.
  void setFrameInterval(double seconds);
  void closeSource();

  /// The camera's pose in the scene frame (camera → scene), from the placement fields.
  Eigen::Isometry3d cameraPlacement() const;
  void setCameraPlacement(const Eigen::Vector3d& position, const Eigen::Vector3d& rpyDegrees);
  /// The found vehicles in the scene frame, as given to the 3-D view.
  std::vector<SceneView::EstimatedVehicle> sceneVehicles() const;

  /// The snapshot on show (null before the first one arrives).
  std::shared_ptr<const testbed::CameraViewSnapshot> shownSnapshot() const { return shown_; }
  /// The pose text on show (plain text), one block per vehicle.
  QString poseText() const { return poseText_; }

 signals:
  /// A new snapshot is on show.
  void updated();

 private:
  void refresh();
  void updateScene();

  LedImageView* image_;
  QLabel* cameraLabel_;
  QLabel* patternsLabel_;
  QLineEdit* liveSource_;
  QSpinBox* seed_;
  QPushButton* play_;
  QPushButton* back_;
  QPushButton* forward_;
  QCheckBox* ellipses_;
  QDoubleSpinBox* placement_[6];
  QTextBrowser* poses_;
  QLabel* status_;
  QString poseText_;
  QPointer<SceneView> scene_;

  std::shared_ptr<const testbed::CameraViewSnapshot> shown_;
  SessionErrors errors_;
  std::unique_ptr<testbed::CameraViewSession> session_;  // last: destroyed (joined) first
};

}  // namespace cubeplan::widgets
