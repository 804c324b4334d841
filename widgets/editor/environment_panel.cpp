#include "widgets/editor/environment_panel.hpp"

#include <QBoxLayout>
#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QSignalBlocker>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "widgets/editor/mission_document.hpp"
#include "widgets/editor/pose_fields.hpp"
#include "widgets/view/local_gravity.hpp"

namespace cubeplan::widgets {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

using Model = planner::Environment::Model;
const Model kModels[] = {Model::Hcw, Model::Gravity, Model::Polyhedron, Model::None};
constexpr double kDefaultDensity = 2000.0;  // kg/m³, a rocky small body
const scene::CostModel kCosts[] = {scene::CostModel::ThrustTorque, scene::CostModel::Fuel,
                                   scene::CostModel::TimeFuel};

void check(QCheckBox* box, bool on) {
  const QSignalBlocker block(box);
  box->setChecked(on);
}

void check(QGroupBox* box, bool on) {
  const QSignalBlocker block(box);
  box->setChecked(on);
}

void select(QComboBox* box, int index) {
  const QSignalBlocker block(box);
  box->setCurrentIndex(index);
}

}  // namespace

EnvironmentPanel::EnvironmentPanel(MissionDocument* document, QWidget* parent)
    : QWidget(parent), doc_(document) {
  setObjectName("environmentPanel");
  auto* column = new QVBoxLayout(this);

  // Dynamics.
  auto* dynamics = new QGroupBox(tr("Dynamics"), this);
  auto* df = new QFormLayout(dynamics);
  df->setRowWrapPolicy(QFormLayout::WrapLongRows);  // fields below long labels in a narrow dock
  model_ = makeComboBox(dynamics);
  model_->setObjectName("model");
  model_->addItem(tr("Orbit (HCW)"));
  model_->addItem(tr("Constant gravity"));
  model_->addItem(tr("Polyhedron (shape model)"));
  model_->addItem(tr("None"));
  model_->setItemData(0,
                      tr("Hill–Clohessy–Wiltshire relative motion with gravity-gradient "
                         "torque, about a target in a circular orbit"),
                      Qt::ToolTipRole);
  model_->setItemData(1, tr("A constant gravity field, e.g. near an asteroid's surface"),
                      Qt::ToolTipRole);
  model_->setItemData(2,
                      tr("The exact gravity of a mesh obstacle as a solid of constant density "
                         "(Werner–Scheeres), optionally spinning: near a small body"),
                      Qt::ToolTipRole);
  model_->setItemData(3, tr("No external force: deep space, an air table"), Qt::ToolTipRole);
  df->addRow(tr("Model"), model_);
  auto* rateRow = new QHBoxLayout();
  orbitRate_ = makeSpinBox(1e-9, 1.0, 9, QStringLiteral(" rad/s"), dynamics);
  orbitRate_->setObjectName("orbitRate");
  orbitRate_->setSingleStep(1e-5);
  orbitRate_->setToolTip(
      tr("Mean motion ω_c of the target's circular orbit (0.00107154 rad/s "
         "at 650 km)"));
  orbitPeriod_ = new QLabel(dynamics);
  orbitPeriod_->setObjectName("orbitPeriod");
  rateRow->addWidget(orbitRate_, 1);
  rateRow->addWidget(orbitPeriod_);
  df->addRow(tr("Orbit rate"), rateRow);
  gravity_ = new Vector3Edit("gravity", -1e3, 1e3, 7, QString(), dynamics);
  gravity_->setSingleStep(1e-5);
  gravity_->setToolTip(tr("Gravity vector in the frame (used by the constant-gravity model)"));
  // One component per row: three fields of seven decimals do not fit side by side in the
  // dock (they were cut to "-0.000…").
  if (auto* row = qobject_cast<QBoxLayout*>(gravity_->layout())) {
    row->setDirection(QBoxLayout::TopToBottom);
  }
  df->addRow(tr("Gravity (m/s²)"), gravity_);

  // Polyhedron: the body, its density or G M, its spin; what the field is, or why not.
  body_ = makeComboBox(dynamics);
  body_->setObjectName("polyhedronBody");
  body_->setToolTip(tr("The mesh obstacle whose gravity acts: a closed shape model"));
  df->addRow(tr("Body"), body_);
  massGiven_ = makeComboBox(dynamics);
  massGiven_->setObjectName("polyhedronMassGiven");
  massGiven_->addItem(tr("Density (kg/m³)"));
  massGiven_->addItem(tr("G M (m³/s²)"));
  massGiven_->setToolTip(tr("Which of the two is given; the other follows from the volume"));
  df->addRow(tr("Mass given by"), massGiven_);
  density_ = makeSpinBox(1e-3, 1e6, 3, QStringLiteral(" kg/m³"), dynamics);
  density_->setObjectName("density");
  density_->setSingleStep(100.0);
  density_->setValue(kDefaultDensity);
  density_->setToolTip(tr("Bulk density of the body (constant throughout)"));
  df->addRow(tr("Density"), density_);
  gm_ = makeSpinBox(1e-9, 1e15, 9, QStringLiteral(" m³/s²"), dynamics);
  gm_->setObjectName("gm");
  gm_->setStepType(QAbstractSpinBox::AdaptiveDecimalStepType);
  gm_->setToolTip(tr("Gravitational parameter G M of the body"));
  df->addRow(tr("G M"), gm_);
  spin_ = new Vector3Edit("spin", -1.0, 1.0, 8, QString(), dynamics);
  spin_->setSingleStep(1e-5);
  spin_->setToolTip(
      tr("The body's angular velocity in frame axes, rad/s (zero: not spinning); the frame "
         "turns with the body about its centre of mass"));
  if (auto* row = qobject_cast<QBoxLayout*>(spin_->layout())) {
    row->setDirection(QBoxLayout::TopToBottom);
  }
  df->addRow(tr("Spin (rad/s)"), spin_);
  polyStatus_ = new QLabel(dynamics);
  polyStatus_->setObjectName("polyhedronStatus");
  polyStatus_->setWordWrap(true);
  polyStatus_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  df->addRow(polyStatus_);
  dynamicsForm_ = df;
  field_ = new GravityFieldBuilder(this);
  connect(field_, &GravityFieldBuilder::finished, this, &EnvironmentPanel::showPolyhedronStatus);
  column->addWidget(dynamics);

  // Constraints.
  auto* limits = new QGroupBox(tr("Constraints"), this);
  auto* lf = new QFormLayout(limits);
  lf->setRowWrapPolicy(QFormLayout::WrapLongRows);  // fields below long labels in a narrow dock
  auto* speedRow = new QHBoxLayout();
  limitSpeed_ = new QCheckBox(tr("at most"), limits);
  limitSpeed_->setObjectName("limitSpeed");
  maxSpeed_ = makeSpinBox(1e-6, 1e3, 5, QStringLiteral(" m/s"), limits);
  maxSpeed_->setObjectName("maxSpeed");
  maxSpeed_->setSingleStep(0.005);
  maxSpeed_->setValue(0.05);
  speedRow->addWidget(limitSpeed_);
  speedRow->addWidget(maxSpeed_, 1);
  lf->addRow(tr("Speed v_max"), speedRow);
  auto* rateLimitRow = new QHBoxLayout();
  limitRate_ = new QCheckBox(tr("at most"), limits);
  limitRate_->setObjectName("limitRate");
  limitRate_->setToolTip(tr("Unchecked: the thruster layout's own rate bound"));
  maxRate_ = makeSpinBox(1e-6, 1e2, 5, QStringLiteral(" rad/s"), limits);
  maxRate_->setObjectName("maxRate");
  maxRate_->setSingleStep(0.01);
  maxRate_->setValue(0.1);
  rateLimitRow->addWidget(limitRate_);
  rateLimitRow->addWidget(maxRate_, 1);
  lf->addRow(tr("Rate ω_max"), rateLimitRow);
  clearance_ = makeSpinBox(0.0, 1e3, 4, QStringLiteral(" m"), limits);
  clearance_->setObjectName("clearance");
  clearance_->setSingleStep(0.005);
  clearance_->setToolTip(tr("Extra distance kept from every obstacle"));
  lf->addRow(tr("Clearance"), clearance_);
  column->addWidget(limits);

  fov_ = makeCone(tr("Field-of-view cone"), "fov", "fovAxis",
                  tr("Cone axis c in the frame (e.g. towards the target)"), false);
  column->addWidget(fov_.group);
  sun_ = makeCone(tr("Sun keep-out cone"), "sun", "sunDirection", tr("Sun direction in the frame"),
                  true);
  column->addWidget(sun_.group);

  // Cost.
  auto* costBox = new QGroupBox(tr("Cost"), this);
  auto* cf = new QFormLayout(costBox);
  cf->setRowWrapPolicy(QFormLayout::WrapLongRows);  // fields below long labels in a narrow dock
  cost_ = makeComboBox(costBox);
  cost_->setObjectName("costModel");
  cost_->addItem(tr("Thrust + torque"));
  cost_->addItem(tr("Fuel"));
  cost_->addItem(tr("Time + fuel"));
  cost_->setItemData(0, tr("∫ |u₄| + ‖τ‖ dt, the paper's (39)"), Qt::ToolTipRole);
  cost_->setItemData(1, tr("∫ ‖u‖₁ dt over the thrusters: total impulse, N·s"), Qt::ToolTipRole);
  cost_->setItemData(2, tr("∫ 1 + λ‖u‖₁ dt = T + λ · fuel"), Qt::ToolTipRole);
  cf->addRow(tr("Model"), cost_);
  lambda_ = makeSpinBox(1e-9, 1e9, 6, QString(), costBox);
  lambda_->setObjectName("lambda");
  lambda_->setSingleStep(0.1);
  lambda_->setToolTip(tr("Weight λ of fuel against time (time + fuel cost)"));
  cf->addRow(tr("Weight λ"), lambda_);
  column->addWidget(costBox);
  column->addStretch(1);

  // Edits → document.
  connect(model_, &QComboBox::currentIndexChanged, this, &EnvironmentPanel::modelChosen);
  connect(body_, &QComboBox::activated, this, [this](int i) {
    const planner::Environment& e = doc_->scenario().environment;
    polyhedronEdited(body_->itemData(i).toString().toStdString(), e.density, e.gm, e.spin);
  });
  connect(massGiven_, &QComboBox::activated, this, [this](int i) {
    const planner::Environment& e = doc_->scenario().environment;
    // The same body: the value the other one has now (from the field when it is built).
    if (i == 0 && e.gm > 0.0) {
      const double rho = field_->field() ? field_->field()->density() : density_->value();
      polyhedronEdited(e.body, rho, 0.0, e.spin);
    } else if (i == 1 && e.density > 0.0) {
      const double gm = field_->field() ? field_->field()->gm() : gm_->value();
      polyhedronEdited(e.body, 0.0, gm, e.spin);
    }
  });
  connect(density_, &QDoubleSpinBox::valueChanged, this, [this](double v) {
    const planner::Environment& e = doc_->scenario().environment;
    if (e.model == Model::Polyhedron && massGiven_->currentIndex() == 0) {
      polyhedronEdited(e.body, v, 0.0, e.spin);
    }
  });
  connect(gm_, &QDoubleSpinBox::valueChanged, this, [this](double v) {
    const planner::Environment& e = doc_->scenario().environment;
    if (e.model == Model::Polyhedron && massGiven_->currentIndex() == 1) {
      polyhedronEdited(e.body, 0.0, v, e.spin);
    }
  });
  connect(spin_, &Vector3Edit::componentEdited, this, [this](int k, double v) {
    const planner::Environment& e = doc_->scenario().environment;
    Eigen::Vector3d w = e.spin;
    w[k] = v;
    polyhedronEdited(e.body, e.density, e.gm, w);
  });
  connect(orbitRate_, &QDoubleSpinBox::valueChanged, this, [this](double w) {
    if (!doc_->setOrbitRate(w)) {
      refresh();
    }
  });
  connect(gravity_, &Vector3Edit::componentEdited, this, [this](int k, double v) {
    Eigen::Vector3d g = doc_->scenario().environment.gravity;
    g[k] = v;
    if (!doc_->setGravity(g)) {
      refresh();
    }
  });
  connect(limitSpeed_, &QCheckBox::toggled, this, [this](bool on) {
    doc_->setMaxSpeed(on ? maxSpeed_->value() : std::numeric_limits<double>::infinity());
  });
  connect(maxSpeed_, &QDoubleSpinBox::valueChanged, this, [this](double v) {
    if (limitSpeed_->isChecked() && !doc_->setMaxSpeed(v)) {
      refresh();
    }
  });
  connect(limitRate_, &QCheckBox::toggled, this, [this](bool on) {
    doc_->setMaxRate(on ? std::optional<double>(maxRate_->value()) : std::nullopt);
  });
  connect(maxRate_, &QDoubleSpinBox::valueChanged, this, [this](double v) {
    if (limitRate_->isChecked() && !doc_->setMaxRate(v)) {
      refresh();
    }
  });
  connect(clearance_, &QDoubleSpinBox::valueChanged, this, [this](double v) {
    if (!doc_->setClearance(v)) {
      refresh();
    }
  });
  connect(cost_, &QComboBox::currentIndexChanged, this,
          [this](int i) { doc_->setCostModel(kCosts[i]); });
  connect(lambda_, &QDoubleSpinBox::valueChanged, this, [this](double v) {
    if (!doc_->setCostLambda(v)) {
      refresh();
    }
  });
  auto endRun = [this] { doc_->endEditRun(); };
  for (QDoubleSpinBox* b : {orbitRate_, density_, gm_, maxSpeed_, maxRate_, clearance_, lambda_,
                            fov_.halfAngle, sun_.halfAngle}) {
    connect(b, &QDoubleSpinBox::editingFinished, this, endRun);
  }
  for (Vector3Edit* e : {gravity_, spin_, fov_.axis, fov_.sensor, sun_.axis, sun_.sensor}) {
    connect(e, &Vector3Edit::editingFinished, this, endRun);
  }
  connect(doc_, &MissionDocument::changed, this, [this] {
    notice_.clear();
    refresh();
  });
  refresh();
}

void EnvironmentPanel::modelChosen(int index) {
  const scene::Scenario& s = doc_->scenario();
  if (kModels[index] != Model::Polyhedron) {
    doc_->setEnvironmentModel(kModels[index]);
    return;
  }
  if (s.environment.model == Model::Polyhedron) {
    return;
  }
  // The polyhedron needs a body: the first mesh obstacle, at the density shown.
  for (const scene::ObstacleSpec& o : s.obstacles) {
    if (o.shape == scene::ObstacleSpec::Shape::Mesh) {
      doc_->setPolyhedron(o.name, density_->value(), 0.0, Eigen::Vector3d::Zero());
      return;
    }
  }
  notice_ =
      tr("The polyhedron model needs the body's shape model as a mesh obstacle, and "
         "this scenario has none: import it first (Edit ▸ Import Mesh), then choose "
         "the model again.");
  refresh();  // back to the current model
}

void EnvironmentPanel::polyhedronEdited(const std::string& body, double density, double gm,
                                        const Eigen::Vector3d& spin) {
  if (!doc_->setPolyhedron(body, density, gm, spin)) {
    refresh();  // refused: show the scenario's values again
  }
}

void EnvironmentPanel::showPolyhedronStatus() {
  const scene::Scenario& s = doc_->scenario();
  const planner::Environment& e = s.environment;
  const bool poly = e.model == Model::Polyhedron;
  auto show = [this](const QString& text, bool warning) {
    polyStatus_->setText(text);
    polyStatus_->setStyleSheet(warning ? QStringLiteral("color: #d9482b;") : QString());
    dynamicsForm_->setRowVisible(polyStatus_, !text.isEmpty());
  };
  if (!notice_.isEmpty()) {
    show(notice_, true);
    return;
  }
  if (!poly) {
    show(QString(), false);
    return;
  }
  const QString body = QString::fromStdString(e.body);
  if (field_->busy()) {
    show(tr("Computing the gravity of '%1'…").arg(body), false);
    return;
  }
  if (const auto& f = field_->field()) {
    if (e.gm > 0.0) {
      showValue(density_, f->density());
    } else {
      showValue(gm_, f->gm());
    }
    show(tr("'%1': %2 facets, volume %3 m³, G M %4 m³/s², density %5 kg/m³; centre of mass "
            "(%6, %7, %8) m.")
             .arg(body)
             .arg(f->faceCount())
             .arg(f->volume(), 0, 'g', 4)
             .arg(f->gm(), 0, 'g', 4)
             .arg(f->density(), 0, 'g', 5)
             .arg(f->centerOfMass().x(), 0, 'f', 1)
             .arg(f->centerOfMass().y(), 0, 'f', 1)
             .arg(f->centerOfMass().z(), 0, 'f', 1),
         false);
    return;
  }
  // Why there is no field, in the user's words; planning refuses the scene until fixed.
  const QString problem = QString::fromStdString(field_->problem());
  const auto it = std::find_if(s.obstacles.begin(), s.obstacles.end(),
                               [&](const scene::ObstacleSpec& o) { return o.name == e.body; });
  const bool anyMesh = std::any_of(
      s.obstacles.begin(), s.obstacles.end(),
      [](const scene::ObstacleSpec& o) { return o.shape == scene::ObstacleSpec::Shape::Mesh; });
  QString text;
  if (it == s.obstacles.end()) {
    text = anyMesh ? tr("No obstacle is named '%1' any more: choose the body above.").arg(body)
                   : tr("No obstacle is named '%1', and the scenario has no mesh obstacle: "
                        "import the body's shape model (Edit ▸ Import Mesh) or choose another "
                        "model.")
                         .arg(body);
  } else if (it->shape != scene::ObstacleSpec::Shape::Mesh) {
    text = tr("'%1' is a %2, not a mesh: the gravity needs the body's closed shape model. "
              "Choose a mesh obstacle above.")
               .arg(body, QString::fromStdString(scene::toString(it->shape)));
  } else if (field_->problemField() == "environment.body") {
    text = tr("The gravity of '%1' cannot be computed: its mesh must be one closed, "
              "consistently oriented surface, and %2. Repair the mesh or choose another body.")
               .arg(body, problem);
  } else if (field_->problemField().rfind("obstacles[", 0) == 0) {
    text = tr("The mesh of '%1' cannot be read: %2").arg(body, problem);
  } else {
    text = QString::fromStdString(field_->problemField()) + ": " + problem;
  }
  show(text + tr(" Planning refuses the scene until then."), true);
}

EnvironmentPanel::ConeFields EnvironmentPanel::makeCone(const QString& title, const QString& prefix,
                                                        const QString& axisName,
                                                        const QString& axisTip, bool sun) {
  ConeFields c;
  c.group = new QGroupBox(title, this);
  c.group->setObjectName(sun ? "sunKeepOut" : "fieldOfView");
  c.group->setCheckable(true);
  c.group->setToolTip(sun ? tr("Keep the body sensor axis out of the cone around the sun "
                               "direction: cᵀ R e_c ≤ cos β")
                          : tr("Keep the body sensor axis within the cone around the axis: "
                               "cᵀ R e_c ≥ cos β"));
  auto* f = new QFormLayout(c.group);
  f->setRowWrapPolicy(QFormLayout::WrapLongRows);  // fields below long labels in a narrow dock
  c.axis = new Vector3Edit(axisName, -1e3, 1e3, 4, QString(), c.group);
  c.axis->setSingleStep(0.1);
  c.axis->setToolTip(axisTip + tr(" (normalised)"));
  f->addRow(sun ? tr("Sun direction") : tr("Axis"), c.axis);
  c.halfAngle = makeSpinBox(0.001, 179.999, 3, QStringLiteral("°"), c.group);
  c.halfAngle->setObjectName(prefix + "HalfAngle");
  c.halfAngle->setSingleStep(1.0);
  f->addRow(tr("Half-angle"), c.halfAngle);
  c.sensor = new Vector3Edit(prefix + "Sensor", -1e3, 1e3, 4, QString(), c.group);
  c.sensor->setSingleStep(0.1);
  c.sensor->setToolTip(tr("Sensor axis in body axes (normalised)"));
  f->addRow(tr("Sensor (body)"), c.sensor);

  connect(c.group, &QGroupBox::toggled, this, [this, sun](bool on) {
    if (!on) {
      if (sun) {
        doc_->setSunKeepOut(std::nullopt);
      } else {
        doc_->setFieldOfView(std::nullopt);
      }
      return;
    }
    coneEdited(sun);
  });
  connect(c.halfAngle, &QDoubleSpinBox::valueChanged, this, [this, sun] { coneEdited(sun); });
  auto component = [this, sun](Eigen::Vector3d scene::ConeSpec::*member) {
    return [this, sun, member](int k, double v) {
      const auto& current =
          sun ? doc_->scenario().constraints.sunKeepOut : doc_->scenario().constraints.fieldOfView;
      const ConeFields& fields = sun ? sun_ : fov_;
      scene::ConeSpec cone = current.value_or(scene::ConeSpec{});
      if (!current) {
        cone.axis = fields.axis->value();
        cone.sensor = fields.sensor->value();
        cone.halfAngle = fields.halfAngle->value() * kDeg;
      }
      (cone.*member)[k] = v;
      const bool ok = sun ? doc_->setSunKeepOut(cone) : doc_->setFieldOfView(cone);
      if (!ok) {
        refresh();  // a zero axis: back to the current one
      }
    };
  };
  connect(c.axis, &Vector3Edit::componentEdited, this, component(&scene::ConeSpec::axis));
  connect(c.sensor, &Vector3Edit::componentEdited, this, component(&scene::ConeSpec::sensor));
  return c;
}

void EnvironmentPanel::coneEdited(bool sun) {
  const ConeFields& c = sun ? sun_ : fov_;
  const auto& current =
      sun ? doc_->scenario().constraints.sunKeepOut : doc_->scenario().constraints.fieldOfView;
  scene::ConeSpec cone;
  if (current) {
    cone = *current;
  } else {
    cone.axis = c.axis->value();
    cone.sensor = c.sensor->value();
  }
  cone.halfAngle = c.halfAngle->value() * kDeg;
  if (current && std::abs(current->halfAngle / kDeg - c.halfAngle->value()) <
                     0.5 * std::pow(10.0, -c.halfAngle->decimals())) {
    cone.halfAngle = current->halfAngle;  // the box shows the stored angle, rounded
  }
  const bool ok = sun ? doc_->setSunKeepOut(cone) : doc_->setFieldOfView(cone);
  if (!ok) {
    refresh();
  }
}

void EnvironmentPanel::refresh() {
  const scene::Scenario& s = doc_->scenario();
  for (int i = 0; i < 4; ++i) {
    if (kModels[i] == s.environment.model) {
      select(model_, i);
    }
  }
  for (int i = 0; i < 3; ++i) {
    if (kCosts[i] == s.cost.model) {
      select(cost_, i);
    }
  }
  showValue(orbitRate_, s.environment.orbitRate);
  orbitPeriod_->setText(
      tr("period %1 min").arg(2.0 * std::numbers::pi / s.environment.orbitRate / 60.0, 0, 'f', 1));
  gravity_->setValue(s.environment.gravity);
  orbitRate_->setEnabled(s.environment.model == Model::Hcw);
  gravity_->setEnabled(s.environment.model == Model::Gravity);

  // Polyhedron: the mesh obstacles to choose from (and the body named, if it is none).
  const planner::Environment& e = s.environment;
  const bool poly = e.model == Model::Polyhedron;
  {
    const QSignalBlocker block(body_);
    body_->clear();
    int current = -1;
    for (const scene::ObstacleSpec& o : s.obstacles) {
      if (o.shape == scene::ObstacleSpec::Shape::Mesh) {
        if (o.name == e.body) {
          current = body_->count();
        }
        body_->addItem(QString::fromStdString(o.name), QString::fromStdString(o.name));
      }
    }
    if (poly && current < 0) {
      current = body_->count();
      body_->addItem(tr("%1 (not a mesh obstacle)").arg(QString::fromStdString(e.body)),
                     QString::fromStdString(e.body));
    }
    body_->setCurrentIndex(current);
  }
  select(massGiven_, poly && e.gm > 0.0 ? 1 : 0);
  if (poly && e.gm > 0.0) {
    showValue(gm_, e.gm);
  } else if (poly) {
    showValue(density_, e.density);
  }
  density_->setEnabled(poly && e.gm == 0.0);
  gm_->setEnabled(poly && e.gm > 0.0);
  spin_->setValue(e.spin);
  for (QWidget* w : {static_cast<QWidget*>(body_), static_cast<QWidget*>(massGiven_),
                     static_cast<QWidget*>(density_), static_cast<QWidget*>(gm_),
                     static_cast<QWidget*>(spin_)}) {
    dynamicsForm_->setRowVisible(w, poly);
  }
  field_->request(s);
  showPolyhedronStatus();

  const bool speed = std::isfinite(s.constraints.maxSpeed);
  check(limitSpeed_, speed);
  if (speed) {
    showValue(maxSpeed_, s.constraints.maxSpeed);
  }
  maxSpeed_->setEnabled(speed);
  check(limitRate_, s.constraints.maxRate.has_value());
  if (s.constraints.maxRate) {
    showValue(maxRate_, *s.constraints.maxRate);
  }
  maxRate_->setEnabled(s.constraints.maxRate.has_value());
  showValue(clearance_, s.constraints.clearance);

  auto showCone = [](const ConeFields& c, const std::optional<scene::ConeSpec>& cone) {
    check(c.group, cone.has_value());
    const scene::ConeSpec shown = cone.value_or(scene::ConeSpec{});
    c.axis->setValue(shown.axis);
    c.sensor->setValue(shown.sensor);
    showValue(c.halfAngle, shown.halfAngle / kDeg);
  };
  showCone(fov_, s.constraints.fieldOfView);
  showCone(sun_, s.constraints.sunKeepOut);

  showValue(lambda_, s.cost.lambda);
  lambda_->setEnabled(s.cost.model == scene::CostModel::TimeFuel);
}

}  // namespace cubeplan::widgets
