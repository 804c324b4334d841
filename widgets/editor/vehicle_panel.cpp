#include "widgets/editor/vehicle_panel.hpp"

#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFile>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QMessageBox>
#include <QPushButton>
#include <QTableWidget>
#include <QVBoxLayout>
#include <cmath>
#include <nlohmann/json.hpp>

#include "planner/errors.hpp"
#include "widgets/editor/mission_document.hpp"
#include "widgets/editor/pose_fields.hpp"

namespace cubeplan::widgets {

namespace {

struct PresetInfo {
  const char* key;
  const char* label;
  const char* tip;
};
const PresetInfo kPresets[] = {
    {"acs+z", "ACS+Z", "Reaction wheels and one thruster along body +z"},
    {"acs-x", "ACS±X", "Reaction wheels and a thruster pair along body ±x"},
    {"vacco", "VACCO", "Five cold-gas valves on the bottom face, no wheels"},
    {"t10", "T10", "Ten thrusters, fully actuated, no wheels"},
    {"airtable", "Air table (6 fans)", "Six in-plane fans of the air-table model (air table only)"},
    {"custom", "Custom (JSON file)", "A layout of your own, loaded from a JSON file"}};
constexpr int kCustom = 5;

QString vec(const Eigen::Vector3d& v) {
  return QStringLiteral("(%1, %2, %3)")
      .arg(v.x(), 0, 'g', 4)
      .arg(v.y(), 0, 'g', 4)
      .arg(v.z(), 0, 'g', 4);
}

QString modeText(planner::ActuationMode mode) {
  switch (mode) {
    case planner::ActuationMode::SingleAxis:
      return QObject::tr(
          "single axis: wheels point the thrust axis, then it thrusts "
          "(differential flatness)");
    case planner::ActuationMode::FullyActuated:
      return QObject::tr("fully actuated: every small force and torque is producible");
    case planner::ActuationMode::Underactuated:
      return QObject::tr("underactuated: some forces or torques cannot be produced");
  }
  return {};
}

}  // namespace

CustomLayout loadCustomLayout(const QString& path) {
  const std::string file = QFileInfo(path).absoluteFilePath().toStdString();
  QFile f(path);
  if (!f.open(QIODevice::ReadOnly)) {
    throw DocumentError(file + ": cannot be read: " + f.errorString().toStdString());
  }
  const std::string text = f.readAll().toStdString();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw DocumentError(file + ": invalid JSON: " + e.what());
  }
  if (!j.is_object()) {
    throw DocumentError(file +
                        ": expected a custom_layout object {\"thrusters\": [...], \"acs\": ..., "
                        "\"max_rate\": ...} or a scenario file");
  }
  scene::VehicleSpec vehicle;
  try {
    if (j.contains("cubeplan_scenario")) {
      vehicle = scene::loadScenario(file).scenario.vehicle;
      if (vehicle.thrusters != "custom") {
        throw DocumentError(file + ": vehicle.thrusters: the scenario uses the preset \"" +
                            vehicle.thrusters + "\", not a custom layout");
      }
    } else {
      // Checked by the scenario loader, so the messages name the fields as in a scenario.
      nlohmann::json s = {{"cubeplan_scenario", scene::kScenarioVersion},
                          {"vehicle", {{"thrusters", "custom"}, {"custom_layout", j}}},
                          {"start", {{"position", {0.0, 0.0, 0.0}}}},
                          {"goal", {{"position", {1.0, 0.0, 0.0}}}}};
      vehicle = scene::parseScenario(s.dump(), file, QFileInfo(path).absolutePath().toStdString())
                    .scenario.vehicle;
    }
    vehicle.layout();  // the layout itself must be valid
  } catch (const scene::ScenarioError& e) {
    throw DocumentError(e.what());
  } catch (const planner::InvalidInput& e) {
    throw DocumentError(file + ": vehicle.custom_layout." + e.what());
  }
  return {vehicle.custom, vehicle.customAcs, vehicle.customMaxRate};
}

VehiclePanel::VehiclePanel(MissionDocument* document, QWidget* parent)
    : QWidget(parent), doc_(document) {
  setObjectName("vehiclePanel");
  auto* column = new QVBoxLayout(this);

  auto* layoutRow = new QHBoxLayout();
  layout_ = makeComboBox(this);
  layout_->setObjectName("layout");
  for (const PresetInfo& p : kPresets) {
    layout_->addItem(tr(p.label), QString::fromLatin1(p.key));
    layout_->setItemData(layout_->count() - 1, tr(p.tip), Qt::ToolTipRole);
  }
  layout_->setToolTip(
      tr("Thruster layout; the presets are designed for the 0.1 × 0.1 × 0.3 m "
         "body"));
  loadCustom_ = new QPushButton(tr("Load…"), this);
  loadCustom_->setObjectName("loadCustom");
  loadCustom_->setToolTip(
      tr("Load a custom layout (a custom_layout object, or a scenario with "
         "a custom vehicle) from a JSON file"));
  layoutRow->addWidget(layout_, 1);
  layoutRow->addWidget(loadCustom_);
  column->addLayout(layoutRow);

  mode_ = new QLabel(this);
  mode_->setObjectName("modeLabel");
  mode_->setWordWrap(true);
  rank_ = new QLabel(this);
  rank_->setObjectName("rankLabel");
  rate_ = new QLabel(this);
  rate_->setObjectName("rateLabel");
  rate_->setWordWrap(true);
  auto* info = new QFormLayout();
  info->addRow(tr("Actuation"), mode_);
  info->addRow(tr("Rank of B"), rank_);
  info->addRow(tr("Bounds"), rate_);
  column->addLayout(info);

  actuators_ = new QTableWidget(0, 5, this);
  actuators_->setObjectName("actuators");
  actuators_->setHorizontalHeaderLabels(
      {tr("Actuator"), tr("Command range"), tr("Min on"), tr("Position [m]"), tr("Direction")});
  actuators_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  actuators_->horizontalHeader()->setStretchLastSection(true);
  actuators_->verticalHeader()->hide();
  actuators_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  actuators_->setSelectionMode(QAbstractItemView::NoSelection);
  actuators_->setMinimumHeight(140);
  column->addWidget(actuators_, 1);

  auto* limitsBox = new QGroupBox(tr("What this layout cannot do"), this);
  auto* limitsColumn = new QVBoxLayout(limitsBox);
  limitations_ = new QLabel(limitsBox);
  limitations_->setObjectName("limitations");
  limitations_->setWordWrap(true);
  limitations_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  limitsColumn->addWidget(limitations_);
  column->addWidget(limitsBox);

  auto* bodyBox = new QGroupBox(tr("Body"), this);
  auto* body = new QFormLayout(bodyBox);
  body->setRowWrapPolicy(QFormLayout::WrapLongRows);
  mass_ = makeSpinBox(1e-3, 1e5, 3, QStringLiteral(" kg"), bodyBox);
  mass_->setObjectName("mass");
  mass_->setSingleStep(0.1);
  body->addRow(tr("Mass"), mass_);
  inertia_ = new Vector3Edit("inertia", 1e-7, 1e6, 5, QString(), bodyBox);
  inertia_->setSingleStep(0.001);
  inertia_->setToolTip(tr("Principal moments Jx, Jy, Jz (each at most the sum of the other two)"));
  body->addRow(tr("Inertia (kg·m²)"), inertia_);
  auto* inertiaNote = new QLabel(bodyBox);
  inertiaNote->setObjectName("inertiaNote");
  inertiaNote->setWordWrap(true);
  inertiaNote->hide();
  body->addRow(QString(), inertiaNote);
  size_ = new Vector3Edit("size", 1e-3, 1e3, 4, QString(), bodyBox);
  size_->setSingleStep(0.01);
  size_->setToolTip(tr("Full extents of the vehicle box (collision geometry)"));
  body->addRow(tr("Size (m)"), size_);
  column->addWidget(bodyBox);

  connect(layout_, &QComboBox::activated, this, &VehiclePanel::layoutChosen);
  connect(loadCustom_, &QPushButton::clicked, this, &VehiclePanel::chooseCustomFile);
  connect(mass_, &QDoubleSpinBox::valueChanged, this, [this](double m) {
    if (!doc_->setMass(m)) {
      refresh();
    }
  });
  connect(inertia_, &Vector3Edit::componentEdited, this, [this, inertiaNote](int k, double v) {
    Eigen::Vector3d J = doc_->scenario().vehicle.body.inertia;
    J[k] = v;
    const bool ok = doc_->setInertia(J);
    inertiaNote->setVisible(!ok && J != doc_->scenario().vehicle.body.inertia);
    inertiaNote->setText(
        tr("Not applied: no rigid body has these moments (each must be at "
           "most the sum of the other two)."));
    if (!ok) {
      refresh();
    }
  });
  connect(size_, &Vector3Edit::componentEdited, this, [this](int k, double v) {
    Eigen::Vector3d s = doc_->scenario().vehicle.body.size;
    s[k] = v;
    if (!doc_->setVehicleSize(s)) {
      refresh();
    }
  });
  auto endRun = [this] { doc_->endEditRun(); };
  connect(mass_, &QDoubleSpinBox::editingFinished, this, endRun);
  connect(inertia_, &Vector3Edit::editingFinished, this, endRun);
  connect(size_, &Vector3Edit::editingFinished, this, endRun);
  connect(doc_, &MissionDocument::changed, this, &VehiclePanel::refresh);
  refresh();
}

void VehiclePanel::layoutChosen(int index) {
  if (index == kCustom) {
    if (doc_->scenario().vehicle.thrusters != "custom") {
      chooseCustomFile();
    }
    refresh();
    return;
  }
  doc_->setThrusterPreset(kPresets[index].key);
  refresh();
}

void VehiclePanel::chooseCustomFile() {
  const QString path = QFileDialog::getOpenFileName(
      this, tr("Load custom thruster layout"), QString(), tr("JSON files (*.json);;All files (*)"));
  if (!path.isEmpty()) {
    loadCustomLayoutFile(path);
  }
  refresh();
}

bool VehiclePanel::loadCustomLayoutFile(const QString& path) {
  try {
    const CustomLayout c = loadCustomLayout(path);
    doc_->setCustomLayout(c.thrusters, c.acs, c.maxRate);
    return true;
  } catch (const DocumentError& e) {
    QMessageBox::warning(this, tr("Custom thruster layout"),
                         tr("The layout was not loaded:\n\n%1\n\nCorrect the field named above "
                            "in the file (see docs/scenario-format.md, vehicle.custom_layout).")
                             .arg(QString::fromStdString(e.what())));
    return false;
  }
}

void VehiclePanel::refresh() {
  const scene::VehicleSpec& v = doc_->scenario().vehicle;
  int index = kCustom;
  for (int i = 0; i < kCustom; ++i) {
    if (v.thrusters == kPresets[i].key) {
      index = i;
    }
  }
  layout_->setCurrentIndex(index);
  showValue(mass_, v.body.mass);
  inertia_->setValue(v.body.inertia);
  size_->setValue(v.body.size);

  std::optional<planner::ThrusterLayout> layout;
  try {
    layout = v.layout();
  } catch (const planner::InvalidInput& e) {
    mode_->setText(tr("invalid layout: %1").arg(QString::fromStdString(e.what())));
    rank_->clear();
    rate_->clear();
    limitations_->clear();
    actuators_->setRowCount(0);
    return;
  }
  mode_->setText(modeText(layout->mode()));
  rank_->setText(tr("%1 of 6 (%2 actuators)").arg(layout->rank()).arg(layout->actuatorCount()));
  QString bounds;
  if (layout->acs()) {
    bounds = tr("wheels: ±%1 N·m per axis, %2 rad/s")
                 .arg(layout->acs()->maxTorque, 0, 'g', 4)
                 .arg(layout->acs()->maxRate, 0, 'g', 4);
  } else if (std::isfinite(layout->maxRate())) {
    bounds = tr("no wheels; rate bound %1 rad/s").arg(layout->maxRate(), 0, 'g', 4);
  } else {
    bounds = tr("no wheels; no rate bound");
  }
  rate_->setText(bounds);

  const std::vector<std::string> names = layout->actuatorNames();
  const Eigen::VectorXd lo = layout->lowerBounds();
  const Eigen::VectorXd hi = layout->upperBounds();
  const int nThrusters = static_cast<int>(layout->thrusters().size());
  actuators_->setRowCount(static_cast<int>(names.size()));
  for (int i = 0; i < static_cast<int>(names.size()); ++i) {
    QStringList row;
    row << QString::fromStdString(names[i]);
    if (i < nThrusters) {
      const planner::Thruster& t = layout->thrusters()[i];
      // The command range first after the name: it stays in view in a narrow dock.
      row << tr("%1 … %2 N").arg(lo[i], 0, 'g', 4).arg(hi[i], 0, 'g', 4)
          << (t.minThrust > 0.0 ? tr("%1 N").arg(t.minThrust, 0, 'g', 4) : tr("—"))
          << vec(t.position) << vec(t.direction);
    } else {
      row << tr("%1 … %2 N·m").arg(lo[i], 0, 'g', 4).arg(hi[i], 0, 'g', 4) << tr("—") << tr("wheel")
          << tr("torque about body %1").arg(QChar('x' + (i - nThrusters)));
    }
    for (int c = 0; c < row.size(); ++c) {
      auto* item = actuators_->item(i, c);
      if (item == nullptr) {
        item = new QTableWidgetItem();
        actuators_->setItem(i, c, item);
      }
      item->setText(row[c]);
    }
  }

  const std::vector<std::string>& limits = layout->limitations();
  if (limits.empty()) {
    limitations_->setText(tr("Nothing: the actuators positively span all forces and torques."));
  } else {
    QStringList lines;
    for (const std::string& l : limits) {
      lines << QStringLiteral("• ") + QString::fromStdString(l);
    }
    limitations_->setText(lines.join('\n'));
  }
}

}  // namespace cubeplan::widgets
