#pragma once

#include <Eigen/Core>
#include <QWidget>

#include "widgets/view/object_ref.hpp"

class QCheckBox;
class QDoubleSpinBox;
class QFormLayout;
class QLabel;
class QLineEdit;

namespace cubeplan::widgets {

class MissionDocument;
class OrientationEdit;
class Vector3Edit;

/// Edits the selected object of a MissionDocument: for the start and the goal their
/// position, attitude (roll/pitch/yaw or axis–angle), velocity and angular velocity (and
/// the goal's tolerances and free attitude); for an obstacle its name, position,
/// orientation and size (box), radius (sphere) or scale (mesh). Every change is an undoable
/// document edit; the fields follow the document (undo, redo, the view's drags).
///
/// Object names of the fields: name, position{X,Y,Z}, orientation… (see OrientationEdit),
/// goalAttitudeFree, velocity{X,Y,Z}, angularVelocity{X,Y,Z}, positionTolerance,
/// velocityTolerance, size{X,Y,Z}, radius, scale.
class ObjectInspector : public QWidget {
  Q_OBJECT

 public:
  explicit ObjectInspector(MissionDocument* document, QWidget* parent = nullptr);

 private:
  void refresh();
  void positionEdited(int axis, double value);
  void attitudeEdited(const Eigen::Matrix3d& R);
  void velocityEdited(int axis, double value);
  void angularVelocityEdited(int axis, double value);
  void sizeEdited(int axis, double value);

  MissionDocument* doc_;
  QLabel* title_ = nullptr;
  QFormLayout* form_ = nullptr;
  QLineEdit* name_ = nullptr;
  Vector3Edit* position_ = nullptr;
  QCheckBox* attitudeFree_ = nullptr;
  OrientationEdit* orientation_ = nullptr;
  Vector3Edit* velocity_ = nullptr;
  Vector3Edit* angularVelocity_ = nullptr;
  QDoubleSpinBox* positionTolerance_ = nullptr;
  QDoubleSpinBox* velocityTolerance_ = nullptr;
  Vector3Edit* size_ = nullptr;
  QDoubleSpinBox* radius_ = nullptr;
  QDoubleSpinBox* scale_ = nullptr;
  QLabel* mesh_ = nullptr;
};

}  // namespace cubeplan::widgets
