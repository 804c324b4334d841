#pragma once

#include <Eigen/Core>
#include <QString>
#include <QWidget>
#include <string>

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QGroupBox;
class QFormLayout;
class QLabel;

namespace cubeplan::widgets {

class GravityFieldBuilder;
class MissionDocument;
class Vector3Edit;

/// The mission's environment, constraints and cost: the dynamics model (HCW with its orbit
/// rate, a constant gravity vector, the polyhedron gravity of a mesh obstacle with its
/// density or G M and spin, or none), the speed bound v_max and rate bound ω_max
/// (each optional), the obstacle clearance, the field-of-view cone (axis, half-angle,
/// sensor) and the sun keep-out cone, the cost model and its weight λ. Every change is an
/// undoable document edit.
///
/// The polyhedron's field is built on a worker thread (GravityFieldBuilder) to report in
/// "polyhedronStatus" what it is (facets, volume, G M) or, in plain words, why it cannot
/// be (no mesh obstacle of that name, not a mesh, a mesh that is not closed); choosing the
/// model without any mesh obstacle is refused there.
///
/// Object names: "model", "orbitRate", "orbitPeriod", "gravity{X,Y,Z}", "polyhedronBody",
/// "polyhedronMassGiven" (0 density, 1 G M), "density", "gm", "spin{X,Y,Z}",
/// "polyhedronStatus", "limitSpeed",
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
  void modelChosen(int index);
  void polyhedronEdited(const std::string& body, double density, double gm,
                        const Eigen::Vector3d& spin);
  void refresh();
  void showPolyhedronStatus();

  MissionDocument* doc_;
  QComboBox* model_ = nullptr;
  QDoubleSpinBox* orbitRate_ = nullptr;
  QLabel* orbitPeriod_ = nullptr;
  Vector3Edit* gravity_ = nullptr;
  QFormLayout* dynamicsForm_ = nullptr;
  QComboBox* body_ = nullptr;
  QComboBox* massGiven_ = nullptr;
  QDoubleSpinBox* density_ = nullptr;
  QDoubleSpinBox* gm_ = nullptr;
  Vector3Edit* spin_ = nullptr;
  QLabel* polyStatus_ = nullptr;
  QString notice_;  // a refused choice, shown until the next change
  GravityFieldBuilder* field_ = nullptr;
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
