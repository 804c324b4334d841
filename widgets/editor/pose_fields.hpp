#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <QString>
#include <QWidget>
#include <array>

class QComboBox;
class QDoubleSpinBox;
class QStackedWidget;

namespace cubeplan::widgets {

/// Roll, pitch, yaw (rad) of R = Rz(yaw) Ry(pitch) Rx(roll): the aerospace z-y-x sequence,
/// body → frame. Pitch ∈ [−π/2, π/2], roll and yaw ∈ (−π, π]; at pitch ±90° roll is 0.
Eigen::Vector3d rollPitchYaw(const Eigen::Matrix3d& R);
Eigen::Matrix3d fromRollPitchYaw(const Eigen::Vector3d& rpy);

/// A double spin box set up for editing a value: no keyboard tracking (typing changes the
/// value on Enter or when the box loses focus; arrows and the wheel change it at once).
QDoubleSpinBox* makeSpinBox(double min, double max, int decimals, const QString& suffix,
                            QWidget* parent = nullptr);

/// A combo box that does not widen its panel to its longest item (it elides instead).
QComboBox* makeComboBox(QWidget* parent = nullptr);

/// Sets a spin box without emitting its signals, and without touching the text when it
/// already shows the value (so a refresh does not disturb the user's typing).
void showValue(QDoubleSpinBox* box, double value);

/// Three spin boxes for a vector (object names <name>X, <name>Y, <name>Z).
class Vector3Edit : public QWidget {
  Q_OBJECT

 public:
  Vector3Edit(const QString& name, double min, double max, int decimals, const QString& suffix,
              QWidget* parent = nullptr);

  void setValue(const Eigen::Vector3d& v);  ///< no signals
  Eigen::Vector3d value() const;
  void setSingleStep(double step);
  QDoubleSpinBox* box(int axis) const { return boxes_[axis]; }

 signals:
  /// The user changed one component.
  void componentEdited(int axis, double value);
  /// A box lost focus or Enter was pressed (ends a run of merged edits).
  void editingFinished();

 private:
  std::array<QDoubleSpinBox*, 3> boxes_{};
};

/// An attitude editor: roll/pitch/yaw in degrees or axis–angle (a switch). Object names:
/// <name>Mode (the switch), <name>Roll, <name>Pitch, <name>Yaw, <name>AxisX/Y/Z,
/// <name>Angle. Values entered are kept exactly while they describe the attitude shown, so
/// editing one angle never moves the others (also near pitch ±90°).
class OrientationEdit : public QWidget {
  Q_OBJECT

 public:
  enum class Mode { RollPitchYaw, AxisAngle };

  explicit OrientationEdit(const QString& name, QWidget* parent = nullptr);

  void setAttitude(const Eigen::Matrix3d& R);  ///< no signals
  Eigen::Matrix3d attitude() const;
  void setMode(Mode mode);
  Mode mode() const;

 signals:
  void attitudeEdited(const Eigen::Matrix3d& R);
  void editingFinished();
  void modeChanged(cubeplan::widgets::OrientationEdit::Mode mode);

 private:
  void display();
  void rpyEdited(int k, double degrees);
  void axisAngleEdited();

  QComboBox* mode_ = nullptr;
  QStackedWidget* pages_ = nullptr;
  std::array<QDoubleSpinBox*, 3> rpy_{};
  std::array<QDoubleSpinBox*, 3> axis_{};
  QDoubleSpinBox* angle_ = nullptr;
  Eigen::Matrix3d R_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d rpyValue_ = Eigen::Vector3d::Zero();    // degrees
  Eigen::Vector3d axisValue_ = Eigen::Vector3d::UnitZ();  // as entered (not normalised)
  double angleValue_ = 0.0;                               // degrees
};

}  // namespace cubeplan::widgets
