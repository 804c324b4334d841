#pragma once

#include <QImage>
#include <QWidget>
#include <memory>

#include "testbed/calibration_session.hpp"
#include "widgets/testbed/session_errors.hpp"

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QLineEdit;
class QProgressBar;
class QPushButton;
class QSpinBox;
class QTableWidget;
class QTextBrowser;

namespace cubeplan::widgets {

/// An image with the detected board drawn over it (points joined in board order, the
/// first point ringed), scaled to fit and centred.
class BoardImageView : public QWidget {
  Q_OBJECT
 public:
  explicit BoardImageView(QWidget* parent = nullptr);
  void setImage(const QImage& image, const std::vector<QPointF>& points, bool found);
  QSize sizeHint() const override { return {480, 360}; }

 protected:
  void paintEvent(QPaintEvent* event) override;

 private:
  QImage image_;
  std::vector<QPointF> points_;
  bool found_ = false;
};

/// interactive-calibration's 10 × 10 grid of corner counts as a heat map, with every
/// kept point drawn over it.
class CoverageMap : public QWidget {
  Q_OBJECT
 public:
  explicit CoverageMap(QWidget* parent = nullptr);
  void setCoverage(const testbed::Coverage& coverage, const std::vector<QPointF>& points,
                   QSize imageSize);
  QSize sizeHint() const override { return {240, 180}; }

 protected:
  void paintEvent(QPaintEvent* event) override;

 private:
  testbed::Coverage coverage_;
  std::vector<QPointF> points_;
  QSize imageSize_;
};

/// The camera calibration panel (Testbed ▸ Camera Calibration…): the board and flags,
/// image files, folders or a live camera as sources, the current image with the detected
/// board (or its undistorted preview), the coverage map, ROS's four bars, the per-view
/// list (drop a view to recalibrate without it), K and D with 95 % intervals, the
/// verdicts by OpenCV interactive-calibration's and ROS camera_calibration's rules, and
/// saving camera.yml (OpenCV) and camera_info.yaml (ROS).
///
/// All detection and calibration runs on a testbed::CalibrationSession worker; the panel
/// shows its latest snapshot (latest-only: a slow GUI skips snapshots, never shows a stale
/// one) and never waits for it. Errors (a missing file, a camera that does not open) are
/// shown in a message box (object name "errorMessage") and lose nothing.
class CalibrationPanel : public QWidget {
  Q_OBJECT

 public:
  explicit CalibrationPanel(QWidget* parent = nullptr);
  ~CalibrationPanel() override;

  /// Queues image files or folders (what "Add Images…" and "Add Folder…" do).
  void addFiles(const QStringList& paths);
  /// Writes camera.yml and camera_info.yaml of the current calibration into `directory`
  /// atomically; false (after a dialog) when there is none or a file cannot be written.
  bool saveTo(const QString& directory);
  /// Drops the view in `row` of the list and recalibrates.
  void dropView(int row);

  /// The snapshot on show (null before the first one arrives).
  std::shared_ptr<const testbed::CalibrationSnapshot> shownSnapshot() const { return shown_; }
  QTableWidget* viewTable() const { return table_; }
  /// The texts on show (plain text) in the results pane: K and D with their intervals,
  /// and each tool's verdict.
  QString intrinsicsText() const { return intrinsicsText_; }
  QString interactiveVerdictText() const { return interactiveText_; }
  QString rosVerdictText() const { return rosText_; }

 signals:
  /// A new snapshot is on show.
  void updated();

 private:
  void applyBoard();
  void applyFlags();
  void toggleCamera();
  void refresh();
  void fillTable(const testbed::CalibrationSnapshot& s);
  void chooseFiles();
  void chooseFolder();
  void chooseSaveFolder();

  QComboBox* pattern_;
  QSpinBox* boardWidth_;
  QSpinBox* boardHeight_;
  QDoubleSpinBox* square_;
  QCheckBox* fixAspect_;
  QCheckBox* zeroTangential_;
  QCheckBox* fixK3_;
  QCheckBox* rational_;
  QLineEdit* cameraSource_;
  QPushButton* cameraButton_;
  QPushButton* saveButton_;
  QPushButton* dropButton_;
  QCheckBox* undistorted_;
  BoardImageView* image_;
  CoverageMap* coverage_;
  QProgressBar* bars_[4];
  QTableWidget* table_;
  QTextBrowser* results_;
  QString intrinsicsText_, interactiveText_, rosText_;
  QString tableKey_;
  QLabel* status_;

  std::shared_ptr<const testbed::CalibrationSnapshot> shown_;
  SessionErrors errors_;
  std::unique_ptr<testbed::CalibrationSession> session_;  // last: destroyed (joined) first
};

}  // namespace cubeplan::widgets
