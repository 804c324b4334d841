#include "widgets/editor/object_inspector.hpp"

#include <QCheckBox>
#include <QDoubleSpinBox>
#include <QFileInfo>
#include <QFormLayout>
#include <QLabel>
#include <QLineEdit>
#include <QSignalBlocker>
#include <QVBoxLayout>

#include "widgets/editor/mission_document.hpp"
#include "widgets/editor/pose_fields.hpp"

namespace cubeplan::widgets {

namespace {

using Shape = scene::ObstacleSpec::Shape;

}  // namespace

ObjectInspector::ObjectInspector(MissionDocument* document, QWidget* parent)
    : QWidget(parent), doc_(document) {
  setObjectName("objectInspector");
  auto* column = new QVBoxLayout(this);
  title_ = new QLabel(this);
  title_->setObjectName("title");
  title_->setWordWrap(true);
  QFont bold = title_->font();
  bold.setBold(true);
  title_->setFont(bold);
  column->addWidget(title_);

  form_ = new QFormLayout();
  form_->setFieldGrowthPolicy(QFormLayout::AllNonFixedFieldsGrow);
  form_->setRowWrapPolicy(QFormLayout::WrapLongRows);
  column->addLayout(form_);
  column->addStretch(1);

  name_ = new QLineEdit(this);
  name_->setObjectName("name");
  name_->setToolTip(tr("A unique, non-empty obstacle name"));
  form_->addRow(tr("Name"), name_);

  position_ = new Vector3Edit("position", -1e7, 1e7, 4, QString(), this);
  position_->setSingleStep(0.01);
  position_->setToolTip(tr("Position in the frame, m"));
  form_->addRow(tr("Position (m)"), position_);

  attitudeFree_ = new QCheckBox(tr("Free (the planner chooses)"), this);
  attitudeFree_->setObjectName("goalAttitudeFree");
  attitudeFree_->setToolTip(
      tr("Leave the goal attitude to the planner: needed where the thrusters dictate it"));
  form_->addRow(tr("Goal attitude"), attitudeFree_);

  orientation_ = new OrientationEdit("orientation", this);
  form_->addRow(tr("Orientation"), orientation_);

  velocity_ = new Vector3Edit("velocity", -100.0, 100.0, 5, QString(), this);
  velocity_->setSingleStep(0.001);
  velocity_->setToolTip(tr("Velocity in the frame, m/s"));
  form_->addRow(tr("Velocity (m/s)"), velocity_);

  angularVelocity_ = new Vector3Edit("angularVelocity", -100.0, 100.0, 5, QString(), this);
  angularVelocity_->setSingleStep(0.001);
  angularVelocity_->setToolTip(tr("Angular velocity in body axes, rad/s"));
  form_->addRow(tr("Angular velocity (rad/s)"), angularVelocity_);

  positionTolerance_ = makeSpinBox(1e-6, 1e3, 6, QStringLiteral(" m"), this);
  positionTolerance_->setObjectName("positionTolerance");
  positionTolerance_->setSingleStep(0.001);
  form_->addRow(tr("Position tolerance"), positionTolerance_);
  velocityTolerance_ = makeSpinBox(1e-7, 1e2, 7, QStringLiteral(" m/s"), this);
  velocityTolerance_->setObjectName("velocityTolerance");
  velocityTolerance_->setSingleStep(0.0001);
  form_->addRow(tr("Velocity tolerance"), velocityTolerance_);

  size_ = new Vector3Edit("size", 1e-4, 1e7, 4, QString(), this);
  size_->setSingleStep(0.01);
  size_->setToolTip(tr("Full extents of the box along its own axes, m"));
  form_->addRow(tr("Size (m)"), size_);
  radius_ = makeSpinBox(1e-4, 1e7, 4, QStringLiteral(" m"), this);
  radius_->setObjectName("radius");
  radius_->setSingleStep(0.01);
  form_->addRow(tr("Radius"), radius_);
  mesh_ = new QLabel(this);
  mesh_->setObjectName("meshFile");
  mesh_->setWordWrap(true);
  mesh_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  form_->addRow(tr("Mesh file"), mesh_);
  scale_ = makeSpinBox(1e-9, 1e9, 6, QString(), this);
  scale_->setObjectName("scale");
  scale_->setToolTip(tr("Metres per mesh unit (1000 for a model in km, 0.001 in mm)"));
  form_->addRow(tr("Scale (m per unit)"), scale_);

  // Edits → document.
  connect(name_, &QLineEdit::editingFinished, this, [this] {
    const ObjectRef sel = doc_->selection();
    if (sel.kind == ObjectRef::Obstacle &&
        !doc_->renameObstacle(sel.index, name_->text().trimmed().toStdString())) {
      refresh();  // empty or taken: show the current name again
    }
  });
  connect(position_, &Vector3Edit::componentEdited, this, &ObjectInspector::positionEdited);
  connect(orientation_, &OrientationEdit::attitudeEdited, this, &ObjectInspector::attitudeEdited);
  connect(velocity_, &Vector3Edit::componentEdited, this, &ObjectInspector::velocityEdited);
  connect(angularVelocity_, &Vector3Edit::componentEdited, this,
          &ObjectInspector::angularVelocityEdited);
  connect(size_, &Vector3Edit::componentEdited, this, &ObjectInspector::sizeEdited);
  connect(attitudeFree_, &QCheckBox::toggled, this, [this](bool free) {
    if (free) {
      doc_->setGoalOrientation(std::nullopt);
    } else {
      doc_->setGoalOrientation(Eigen::Quaterniond(orientation_->attitude()));
    }
  });
  connect(positionTolerance_, &QDoubleSpinBox::valueChanged, this, [this](double v) {
    if (!doc_->setGoalPositionTolerance(v)) {
      refresh();
    }
  });
  connect(velocityTolerance_, &QDoubleSpinBox::valueChanged, this, [this](double v) {
    if (!doc_->setGoalVelocityTolerance(v)) {
      refresh();
    }
  });
  connect(radius_, &QDoubleSpinBox::valueChanged, this, [this](double v) {
    if (!doc_->setObstacleRadius(doc_->selection().index, v)) {
      refresh();
    }
  });
  connect(scale_, &QDoubleSpinBox::valueChanged, this, [this](double v) {
    if (!doc_->setObstacleScale(doc_->selection().index, v)) {
      refresh();
    }
  });
  // Leaving a field ends a run of merged edits.
  auto endRun = [this] { doc_->endEditRun(); };
  for (Vector3Edit* e : {position_, velocity_, angularVelocity_, size_}) {
    connect(e, &Vector3Edit::editingFinished, this, endRun);
  }
  connect(orientation_, &OrientationEdit::editingFinished, this, endRun);
  for (QDoubleSpinBox* b : {positionTolerance_, velocityTolerance_, radius_, scale_}) {
    connect(b, &QDoubleSpinBox::editingFinished, this, endRun);
  }

  // Document → fields.
  connect(doc_, &MissionDocument::changed, this, &ObjectInspector::refresh);
  connect(doc_, &MissionDocument::selectionChanged, this, &ObjectInspector::refresh);
  refresh();
}

void ObjectInspector::refresh() {
  const scene::Scenario& s = doc_->scenario();
  const ObjectRef sel = doc_->selection();
  const bool obstacle = sel.kind == ObjectRef::Obstacle;
  const bool start = sel.kind == ObjectRef::Start;
  const bool goal = sel.kind == ObjectRef::Goal;
  const scene::ObstacleSpec* o = obstacle ? &s.obstacles[sel.index] : nullptr;

  form_->setRowVisible(name_, obstacle);
  form_->setRowVisible(position_, sel.kind != ObjectRef::None);
  form_->setRowVisible(attitudeFree_, goal);
  form_->setRowVisible(orientation_, sel.kind != ObjectRef::None);
  form_->setRowVisible(velocity_, start || goal);
  form_->setRowVisible(angularVelocity_, start || goal);
  form_->setRowVisible(positionTolerance_, goal);
  form_->setRowVisible(velocityTolerance_, goal);
  form_->setRowVisible(size_, o && o->shape == Shape::Box);
  form_->setRowVisible(radius_, o && o->shape == Shape::Sphere);
  form_->setRowVisible(mesh_, o && o->shape == Shape::Mesh);
  form_->setRowVisible(scale_, o && o->shape == Shape::Mesh);

  switch (sel.kind) {
    case ObjectRef::None:
      title_->setText(
          tr("Nothing selected: pick the start, the goal or an obstacle in the "
             "view or the object list."));
      return;
    case ObjectRef::Start:
      title_->setText(tr("Start: the vehicle's pose and motion when the plan begins"));
      position_->setValue(s.start.x);
      orientation_->setAttitude(s.start.R);
      orientation_->setEnabled(true);
      velocity_->setValue(s.start.v);
      angularVelocity_->setValue(s.start.w);
      return;
    case ObjectRef::Goal: {
      title_->setText(tr("Goal: where the plan ends"));
      position_->setValue(s.goal.position);
      {
        const QSignalBlocker block(attitudeFree_);
        attitudeFree_->setChecked(!s.goal.orientation.has_value());
      }
      // A free attitude shows the identity, which unchecking "free" then sets.
      orientation_->setAttitude(s.goal.orientation ? s.goal.orientation->toRotationMatrix()
                                                   : Eigen::Matrix3d::Identity());
      orientation_->setEnabled(s.goal.orientation.has_value());
      velocity_->setValue(s.goal.velocity);
      angularVelocity_->setValue(s.goal.angularVelocity);
      showValue(positionTolerance_, s.goal.positionTolerance);
      showValue(velocityTolerance_, s.goal.velocityTolerance);
      return;
    }
    case ObjectRef::Obstacle:
      break;
  }
  title_->setText(
      tr("Obstacle %1 (%2)")
          .arg(QString::fromStdString(o->name), QLatin1String(scene::toString(o->shape))));
  if (!name_->hasFocus() || name_->text().trimmed().toStdString() == o->name) {
    name_->setText(QString::fromStdString(o->name));
  }
  position_->setValue(o->position);
  orientation_->setAttitude(o->orientation.toRotationMatrix());
  orientation_->setEnabled(true);
  switch (o->shape) {
    case Shape::Box:
      size_->setValue(o->size);
      break;
    case Shape::Sphere:
      showValue(radius_, o->radius);
      break;
    case Shape::Mesh:
      mesh_->setText(QString::fromStdString(o->meshResolved.empty() ? o->mesh : o->meshResolved));
      mesh_->setToolTip(mesh_->text());
      showValue(scale_, o->scale);
      break;
  }
}

void ObjectInspector::positionEdited(int axis, double value) {
  const scene::Scenario& s = doc_->scenario();
  const ObjectRef sel = doc_->selection();
  bool ok = false;
  switch (sel.kind) {
    case ObjectRef::Start: {
      Eigen::Vector3d p = s.start.x;
      p[axis] = value;
      ok = doc_->setStartPosition(p);
      break;
    }
    case ObjectRef::Goal: {
      Eigen::Vector3d p = s.goal.position;
      p[axis] = value;
      ok = doc_->setGoalPosition(p);
      break;
    }
    case ObjectRef::Obstacle: {
      Eigen::Vector3d p = s.obstacles[sel.index].position;
      p[axis] = value;
      ok = doc_->setObstaclePosition(sel.index, p);
      break;
    }
    case ObjectRef::None:
      break;
  }
  if (!ok) {
    refresh();
  }
}

void ObjectInspector::attitudeEdited(const Eigen::Matrix3d& R) {
  const ObjectRef sel = doc_->selection();
  bool ok = false;
  switch (sel.kind) {
    case ObjectRef::Start:
      ok = doc_->setStartAttitude(R);
      break;
    case ObjectRef::Goal:
      ok = doc_->setGoalOrientation(Eigen::Quaterniond(R));
      break;
    case ObjectRef::Obstacle:
      ok = doc_->setObstacleOrientation(sel.index, Eigen::Quaterniond(R));
      break;
    case ObjectRef::None:
      break;
  }
  if (!ok) {
    refresh();
  }
}

void ObjectInspector::velocityEdited(int axis, double value) {
  const scene::Scenario& s = doc_->scenario();
  const ObjectRef sel = doc_->selection();
  bool ok = false;
  if (sel.kind == ObjectRef::Start) {
    Eigen::Vector3d v = s.start.v;
    v[axis] = value;
    ok = doc_->setStartVelocity(v);
  } else if (sel.kind == ObjectRef::Goal) {
    Eigen::Vector3d v = s.goal.velocity;
    v[axis] = value;
    ok = doc_->setGoalVelocity(v);
  }
  if (!ok) {
    refresh();
  }
}

void ObjectInspector::angularVelocityEdited(int axis, double value) {
  const scene::Scenario& s = doc_->scenario();
  const ObjectRef sel = doc_->selection();
  bool ok = false;
  if (sel.kind == ObjectRef::Start) {
    Eigen::Vector3d w = s.start.w;
    w[axis] = value;
    ok = doc_->setStartAngularVelocity(w);
  } else if (sel.kind == ObjectRef::Goal) {
    Eigen::Vector3d w = s.goal.angularVelocity;
    w[axis] = value;
    ok = doc_->setGoalAngularVelocity(w);
  }
  if (!ok) {
    refresh();
  }
}

void ObjectInspector::sizeEdited(int axis, double value) {
  const ObjectRef sel = doc_->selection();
  if (sel.kind != ObjectRef::Obstacle) {
    return;
  }
  Eigen::Vector3d size = doc_->scenario().obstacles[sel.index].size;
  size[axis] = value;
  if (!doc_->setObstacleSize(sel.index, size)) {
    refresh();
  }
}

}  // namespace cubeplan::widgets
