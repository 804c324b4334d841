#pragma once

#include <QWidget>

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QGroupBox;
class QLabel;

namespace cubeplan::widgets {

class MissionDocument;
class Vector3Edit;

/// The mission's environment, constraints and cost: the dynamics model (HCW with its orbit
/// rate, a constant gravity vector, or none), the speed bound v_max and rate bound ω_max
/// (each optional), the obstacle clearance, the field-of-view cone (axis, half-angle,
/// sensor) and the sun keep-out cone, the cost model and its weight λ. Every change is an
/// undoable document edit.
///
/// Object names: "model", "orbitRate", "orbitPeriod", "gravity{X,Y,Z}", "limitSpeed",
/// "maxSpeed", "limitRate", "maxRate", "clearance", "fieldOfView" (checkable group),
/// "fovAxis{X,Y,Z}", "fovHalfAngle", "fovSensor{X,Y,Z}", "sunKeepOut" (checkable group),
/// "sunDirection{X,Y,Z}", "sunHalfAngle", "sunSensor{X,Y,Z}", "costModel", "lambda".
class EnvironmentPanel : public QWidget {
  Q_OBJECT

 public:
  explicit EnvironmentPanel(MissionDocument* document, QWidget* parent = nullptr);

 private:
  struct ConeFields {
    QGroupBox* group = nullptr;
    Vector3Edit* axis = nullptr;
    QDoubleSpinBox* halfAngle = nullptr;
    Vector3Edit* sensor = nullptr;
  };
  ConeFields makeCone(const QString& title, const QString& prefix, const QString& axisName,
                      const QString& axisTip, bool sun);
  void coneEdited(bool sun);
  void refresh();

  MissionDocument* doc_;
  QComboBox* model_ = nullptr;
  QDoubleSpinBox* orbitRate_ = nullptr;
  QLabel* orbitPeriod_ = nullptr;
  Vector3Edit* gravity_ = nullptr;
  QCheckBox* limitSpeed_ = nullptr;
  QDoubleSpinBox* maxSpeed_ = nullptr;
  QCheckBox* limitRate_ = nullptr;
  QDoubleSpinBox* maxRate_ = nullptr;
  QDoubleSpinBox* clearance_ = nullptr;
  ConeFields fov_;
  ConeFields sun_;
  QComboBox* cost_ = nullptr;
  QDoubleSpinBox* lambda_ = nullptr;
};

}  // namespace cubeplan::widgets
