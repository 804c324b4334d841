// The mission editor: the document and its undo stack, the panels that edit it, the mesh
// import dialog. Runs on the offscreen platform (no OpenGL needed).
#include <QApplication>
#include <QCheckBox>
#include <QComboBox>
#include <QDialogButtonBox>
#include <QDir>
#include <QDoubleSpinBox>
#include <QFile>
#include <QGroupBox>
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>
#include <QSignalSpy>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QTest>
#include <QTimer>
#include <QTreeWidget>
#include <QUndoStack>
#include <cmath>
#include <future>
#include <nlohmann/json.hpp>
#include <numbers>

#include "../held_importer.hpp"
#include "planner/thrusters.hpp"
#include "scene/mesh_repository.hpp"
#include "scene/problem.hpp"
#include "scene/scenario.hpp"
#include "widgets/editor/environment_panel.hpp"
#include "widgets/editor/mesh_import_dialog.hpp"
#include "widgets/editor/mission_document.hpp"
#include "widgets/editor/object_inspector.hpp"
#include "widgets/editor/object_list.hpp"
#include "widgets/editor/pose_fields.hpp"
#include "widgets/editor/vehicle_panel.hpp"
#include "widgets/view/mesh_loader.hpp"

using namespace cubeplan;
using widgets::MissionDocument;
using widgets::ObjectRef;

namespace {

const QString kData = QStringLiteral(CUBEPLAN_TEST_DATA);

// The scenario as a file would hold it, independent of where it was loaded from.
std::string fileForm(const scene::Scenario& s) {
  return scene::toJsonValue(s, "/").dump(2);
}

QString readAll(const QString& path) {
  QFile f(path);
  if (!f.open(QIODevice::ReadOnly)) {
    return {};
  }
  return QString::fromUtf8(f.readAll());
}

void writeText(const QString& path, const QByteArray& text) {
  QFile f(path);
  QVERIFY(f.open(QIODevice::WriteOnly));
  f.write(text);
}

template <class T>
T* child(QObject* parent, const char* name) {
  T* w = parent->findChild<T*>(QString::fromLatin1(name));
  if (w == nullptr) {
    qWarning("no child %s", name);
  }
  return w;
}

using cubeplan::testing::HeldImporter;

}  // namespace

class TestEditor : public QObject {
  Q_OBJECT

 private slots:
  void inspectorSpinBoxEditsUndoRedo();
  void typingAValueIsOneEdit();
  void inspectorOrientationInDegrees();
  void rollPitchYawRoundTrip();
  void startAndGoalFields();
  void invalidEditsAreRefused();
  void saveAndReloadGiveTheSameJson();
  void saveKeepsMeshPathsResolvable();
  void malformedFileLeavesTheDocument();
  void untitledSaveIsRefused();
  void objectListAddDeleteUndo();
  void truncatedMeshAddsNothing();
  void truncatedMeshThroughImportInto();
  void goodMeshPreviewAndUnits();
  void meshUpAxisTurnsTheModelUpright();
  void importDialogStaysResponsiveWhileReading();
  void cancellingTheImportDialogMidReadIsSafe();
  void aFailingReadShowsTheMessage();
  void vehiclePanelVacco();
  void vehiclePanelPresetByCombo();
  void customLayoutFiles();
  void environmentPanelEdits();
  void environmentPanelPolyhedron();
  void environmentPanelPolyhedronProblems();
  void plannerSettingsMerge();
};

void TestEditor::inspectorSpinBoxEditsUndoRedo() {
  MissionDocument doc;
  doc.openBuiltin("reconfiguration-acsz");
  QVERIFY(!doc.isModified());
  QVERIFY(doc.filePath().isEmpty());  // a built-in example is untitled
  widgets::ObjectInspector inspector(&doc);
  QSignalSpy modified(&doc, &MissionDocument::modifiedChanged);

  doc.setSelection(ObjectRef::obstacle(0));
  auto* x = child<QDoubleSpinBox>(&inspector, "positionX");
  QVERIFY(x != nullptr);
  QVERIFY(x->isVisibleTo(&inspector));
  const Eigen::Vector3d before = doc.scenario().obstacles[0].position;
  QCOMPARE(x->value(), before.x());

  x->setValue(0.7);
  QCOMPARE(doc.scenario().obstacles[0].position.x(), 0.7);
  QCOMPARE(doc.scenario().obstacles[0].position.y(), before.y());
  QVERIFY(doc.isModified());
  QCOMPARE(modified.count(), 1);
  // Dragging the spin box (three arrow steps) merges into the same undo step.
  x->stepBy(1);
  x->stepBy(1);
  x->stepBy(1);
  QCOMPARE(doc.undoStack()->count(), 1);
  QVERIFY(std::abs(doc.scenario().obstacles[0].position.x() - 0.73) < 1e-12);

  doc.undoStack()->undo();
  QVERIFY(doc.scenario().obstacles[0].position == before);
  QCOMPARE(x->value(), before.x());
  QVERIFY(!doc.isModified());
  QCOMPARE(modified.count(), 2);

  doc.undoStack()->redo();
  QVERIFY(std::abs(doc.scenario().obstacles[0].position.x() - 0.73) < 1e-12);
  QVERIFY(std::abs(x->value() - 0.73) < 1e-9);
  QVERIFY(doc.isModified());

  // Leaving the field ends the run: the next edit is its own step.
  emit x->editingFinished();
  x->setValue(0.8);
  QCOMPARE(doc.undoStack()->count(), 2);
  doc.undoStack()->undo();
  QVERIFY(std::abs(doc.scenario().obstacles[0].position.x() - 0.73) < 1e-12);
}

void TestEditor::typingAValueIsOneEdit() {
  MissionDocument doc;
  doc.openBuiltin("reconfiguration-acsz");
  widgets::ObjectInspector inspector(&doc);
  inspector.show();
  doc.setSelection(ObjectRef::goal());
  auto* z = child<QDoubleSpinBox>(&inspector, "positionZ");
  QVERIFY(z != nullptr);
  z->setFocus();
  QTest::keyClick(z, Qt::Key_A, Qt::ControlModifier);
  QTest::keyClicks(z, "0.25");
  // No keyboard tracking: nothing is applied while typing.
  QCOMPARE(doc.undoStack()->count(), 0);
  QTest::keyClick(z, Qt::Key_Return);
  QCOMPARE(doc.scenario().goal.position.z(), 0.25);
  QCOMPARE(doc.undoStack()->count(), 1);
}

void TestEditor::inspectorOrientationInDegrees() {
  MissionDocument doc;
  doc.openBuiltin("reconfiguration-acsz");
  widgets::ObjectInspector inspector(&doc);
  doc.setSelection(ObjectRef::obstacle(0));  // the servicer, identity orientation
  auto* yaw = child<QDoubleSpinBox>(&inspector, "orientationYaw");
  QVERIFY(yaw != nullptr);
  yaw->setValue(30.0);
  const Eigen::Quaterniond expected(
      Eigen::AngleAxisd(std::numbers::pi / 6, Eigen::Vector3d::UnitZ()));
  QVERIFY(doc.scenario().obstacles[0].orientation.angularDistance(expected) < 1e-12);

  // The axis–angle page shows the same rotation: 30° about z.
  auto* angle = child<QDoubleSpinBox>(&inspector, "orientationAngle");
  auto* axisZ = child<QDoubleSpinBox>(&inspector, "orientationAxisZ");
  QVERIFY(angle != nullptr && axisZ != nullptr);
  QVERIFY(std::abs(angle->value() - 30.0) < 1e-3);
  QVERIFY(std::abs(axisZ->value() - 1.0) < 1e-4);
  // Editing it there: 90° about z.
  angle->setValue(90.0);
  const Eigen::Quaterniond quarter(
      Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()));
  QVERIFY(doc.scenario().obstacles[0].orientation.angularDistance(quarter) < 1e-12);
  QVERIFY(std::abs(yaw->value() - 90.0) < 1e-3);

  doc.undoStack()->undo();
  doc.undoStack()->undo();
  QVERIFY(doc.scenario().obstacles[0].orientation.angularDistance(Eigen::Quaterniond::Identity()) <
          1e-15);
  QCOMPARE(yaw->value(), 0.0);
}

void TestEditor::rollPitchYawRoundTrip() {
  for (const Eigen::Vector3d& deg : {Eigen::Vector3d(10, -20, 30), Eigen::Vector3d(-170, 80, 5),
                                     Eigen::Vector3d(0, 0, 180), Eigen::Vector3d(45, -89.9, -45)}) {
    const Eigen::Vector3d rpy = deg * std::numbers::pi / 180.0;
    const Eigen::Matrix3d R = widgets::fromRollPitchYaw(rpy);
    const Eigen::Matrix3d back = widgets::fromRollPitchYaw(widgets::rollPitchYaw(R));
    QVERIFY((R - back).cwiseAbs().maxCoeff() < 1e-9);
  }
  // Gimbal lock: pitch 90°, the rotation is still reproduced.
  const Eigen::Matrix3d R = widgets::fromRollPitchYaw({0.3, std::numbers::pi / 2, 0.1});
  QVERIFY((R - widgets::fromRollPitchYaw(widgets::rollPitchYaw(R))).cwiseAbs().maxCoeff() < 1e-9);
}

void TestEditor::startAndGoalFields() {
  MissionDocument doc;
  doc.openBuiltin("reconfiguration-t10");
  widgets::ObjectInspector inspector(&doc);
  doc.setSelection(ObjectRef::start());
  auto* vx = child<QDoubleSpinBox>(&inspector, "velocityX");
  auto* wz = child<QDoubleSpinBox>(&inspector, "angularVelocityZ");
  QVERIFY(vx && wz && vx->isVisibleTo(&inspector));
  QVERIFY(!child<QDoubleSpinBox>(&inspector, "positionTolerance")->isVisibleTo(&inspector));
  vx->setValue(0.002);
  wz->setValue(0.01);
  QCOMPARE(doc.scenario().start.v.x(), 0.002);
  QCOMPARE(doc.scenario().start.w.z(), 0.01);

  doc.setSelection(ObjectRef::goal());
  auto* tol = child<QDoubleSpinBox>(&inspector, "positionTolerance");
  QVERIFY(tol->isVisibleTo(&inspector));
  tol->setValue(0.005);
  QCOMPARE(doc.scenario().goal.positionTolerance, 0.005);
  // The T10 goal has an attitude; freeing it removes it (undoably).
  auto* free = child<QCheckBox>(&inspector, "goalAttitudeFree");
  QVERIFY(doc.scenario().goal.orientation.has_value());
  QVERIFY(!free->isChecked());
  free->setChecked(true);
  QVERIFY(!doc.scenario().goal.orientation.has_value());
  doc.undoStack()->undo();
  QVERIFY(doc.scenario().goal.orientation.has_value());
  QVERIFY(!free->isChecked());
  QCOMPARE(doc.undoStack()->count(), 4);
}

void TestEditor::invalidEditsAreRefused() {
  MissionDocument doc;
  doc.openBuiltin("reconfiguration-acsz");
  QVERIFY(!doc.setObstacleSize(0, {0.5, 0.0, 0.4}));
  QVERIFY(!doc.setObstacleSize(7, {1, 1, 1}));
  QVERIFY(!doc.setObstacleRadius(0, 1.0));  // a box has no radius
  QVERIFY(!doc.setMass(-1.0));
  QVERIFY(!doc.setInertia({0.03, 0.03, 0.1}));  // 0.1 > 0.03 + 0.03: no rigid body
  QVERIFY(!doc.renameObstacle(1, "servicer"));  // taken
  QVERIFY(!doc.renameObstacle(1, ""));
  QVERIFY(!doc.setStartPosition({std::nan(""), 0, 0}));
  QVERIFY(!doc.setGoalPosition(doc.scenario().goal.position));  // unchanged: no command
  QVERIFY(!doc.setThrusterPreset("vacc0"));
  QCOMPARE(doc.undoStack()->count(), 0);
  QVERIFY(!doc.isModified());
}

void TestEditor::saveAndReloadGiveTheSameJson() {
  QTemporaryDir dir;
  QVERIFY(dir.isValid());
  MissionDocument doc;
  doc.openBuiltin("reconfiguration-acsz");
  QVERIFY(doc.setObstaclePosition(1, {0.4, -0.1, 0.8}));
  QVERIFY(doc.setCostModel(scene::CostModel::TimeFuel));
  QVERIFY(doc.setCostLambda(5.0));
  scene::ConeSpec cone;
  cone.axis = {1, 0, 0};
  cone.halfAngle = 0.5;
  cone.sensor = {0, 0, 1};
  QVERIFY(doc.setFieldOfView(cone));
  QVERIFY(doc.isModified());
  const QString a = dir.filePath("a.json");
  doc.saveAs(a);
  QVERIFY(!doc.isModified());
  QCOMPARE(doc.filePath(), a);

  MissionDocument again;
  again.open(a);
  QCOMPARE(again.filePath(), a);
  QVERIFY(again.loadWarnings().isEmpty());
  QCOMPARE(fileForm(again.scenario()), fileForm(doc.scenario()));
  const QString b = dir.filePath("b.json");
  again.saveAs(b);
  QCOMPARE(readAll(b), readAll(a));
  QVERIFY(readAll(a).contains("\"time_fuel\""));
}

void TestEditor::saveKeepsMeshPathsResolvable() {
  QTemporaryDir dir;
  MissionDocument doc;
  doc.openBuiltin("crater-t10");  // mesh "../meshes/crater.stl", relative to resources/scenarios
  const QString a = dir.filePath("crater.json");
  doc.saveAs(a);
  MissionDocument again;
  again.open(a);  // would throw if the mesh path did not resolve from the new directory
  QCOMPARE(QString::fromStdString(again.scenario().obstacles[0].meshResolved),
           QString::fromStdString(doc.scenario().obstacles[0].meshResolved));
  QCOMPARE(fileForm(again.scenario()), fileForm(doc.scenario()));
}

void TestEditor::malformedFileLeavesTheDocument() {
  MissionDocument doc;
  doc.openBuiltin("reconfiguration-acsz");
  QVERIFY(doc.setGoalPosition({1.2, 0.0, 0.1}));
  doc.setSelection(ObjectRef::goal());
  const std::string before = fileForm(doc.scenario());
  const QString pathBefore = doc.filePath();
  QSignalSpy changed(&doc, &MissionDocument::changed);

  QString message;
  try {
    doc.open(kData + "/scenarios/malformed.json");
    QFAIL("a malformed file was opened");
  } catch (const widgets::DocumentError& e) {
    message = QString::fromStdString(e.what());
  }
  QVERIFY2(message.contains("malformed.json:4:38: invalid JSON"), qPrintable(message));
  QCOMPARE(changed.count(), 0);
  QCOMPARE(fileForm(doc.scenario()), before);
  QCOMPARE(doc.filePath(), pathBefore);
  QVERIFY(doc.isModified());
  QCOMPARE(doc.undoStack()->count(), 1);
  QVERIFY(doc.selection() == ObjectRef::goal());

  // A file with a bad field names it.
  try {
    doc.open(kData + "/scenarios/nan-mass.json");
    QFAIL("an invalid file was opened");
  } catch (const widgets::DocumentError& e) {
    message = QString::fromStdString(e.what());
  }
  QVERIFY2(message.contains("vehicle.mass"), qPrintable(message));
  QCOMPARE(fileForm(doc.scenario()), before);
}

void TestEditor::untitledSaveIsRefused() {
  MissionDocument doc;
  doc.newDocument();
  QVERIFY(doc.filePath().isEmpty());
  QVERIFY_THROWS_EXCEPTION(widgets::DocumentError, doc.save());
  // A scenario that would not load back is not written.
  QTemporaryDir dir;
  QVERIFY(doc.setStartVelocity({0.01, 0, 0}));
  QVERIFY(doc.setGoalPosition(doc.scenario().start.x));  // goal at the start, moving: invalid
  // scene::validate's first issue, with the field path a file would get.
  QVERIFY2(doc.problem().startsWith("goal.position: "), qPrintable(doc.problem()));
  QVERIFY_THROWS_EXCEPTION(widgets::DocumentError, doc.saveAs(dir.filePath("x.json")));
  QVERIFY(!QFile::exists(dir.filePath("x.json")));
  QVERIFY(doc.isModified());
}

void TestEditor::objectListAddDeleteUndo() {
  MissionDocument doc;
  doc.openBuiltin("reconfiguration-acsz");
  widgets::ObjectList list(&doc);
  auto* tree = child<QTreeWidget>(&list, "objects");
  QVERIFY(tree != nullptr);
  QTreeWidgetItem* obstacles = tree->topLevelItem(2);
  QCOMPARE(obstacles->childCount(), 5);

  child<QPushButton>(&list, "addBox")->click();
  QCOMPARE(doc.scenario().obstacles.size(), std::size_t(6));
  QCOMPARE(obstacles->childCount(), 6);
  QVERIFY(doc.selection() == ObjectRef::obstacle(5));
  QCOMPARE(doc.scenario().obstacles[5].name, std::string("box"));
  child<QPushButton>(&list, "addSphere")->click();
  QCOMPARE(doc.scenario().obstacles[6].shape, scene::ObstacleSpec::Shape::Sphere);

  // Selecting in the tree selects in the document.
  tree->setCurrentItem(obstacles->child(0));
  QVERIFY(doc.selection() == ObjectRef::obstacle(0));
  auto* del = child<QPushButton>(&list, "deleteObstacle");
  QVERIFY(del->isEnabled());
  del->click();
  QCOMPARE(doc.scenario().obstacles.size(), std::size_t(6));
  QCOMPARE(doc.scenario().obstacles[0].name, std::string("cubesat-above"));
  QVERIFY(doc.selection().isNone());
  QVERIFY(!del->isEnabled());

  doc.undoStack()->undo();  // the servicer is back, and selected again
  QCOMPARE(doc.scenario().obstacles[0].name, std::string("servicer"));
  QVERIFY(doc.selection() == ObjectRef::obstacle(0));
  doc.undoStack()->undo();
  doc.undoStack()->undo();
  QCOMPARE(obstacles->childCount(), 5);
  QVERIFY(!doc.isModified());

  // Renaming in the tree.
  obstacles->child(1)->setText(0, "top-sat");
  QCOMPARE(doc.scenario().obstacles[1].name, std::string("top-sat"));
  obstacles->child(1)->setText(0, "servicer");  // taken: refused, the name stays
  QCOMPARE(doc.scenario().obstacles[1].name, std::string("top-sat"));
  QCOMPARE(obstacles->child(1)->text(0), QString("top-sat"));
}

void TestEditor::truncatedMeshAddsNothing() {
  widgets::MeshImportDialog dialog;
  QSignalSpy ready(&dialog, &widgets::MeshImportDialog::previewReady);
  dialog.setFile(kData + "/Spider_binary_truncated.stl");
  QVERIFY(ready.wait(60000));
  QVERIFY(dialog.preview().has_value());
  QVERIFY(!dialog.preview()->ok);
  auto* error = child<QLabel>(&dialog, "error");
  QVERIFY(!error->isHidden());
  QVERIFY2(error->text().contains("Spider_binary_truncated.stl"), qPrintable(error->text()));
  QVERIFY(error->text().startsWith(dialog.preview()->error));
  auto* buttons = child<QDialogButtonBox>(&dialog, "buttons");
  QVERIFY(!buttons->button(QDialogButtonBox::Ok)->isEnabled());
  dialog.accept();
  QCOMPARE(dialog.result(), int(QDialog::Rejected));
  QVERIFY(!dialog.obstacle().has_value());
}

void TestEditor::truncatedMeshThroughImportInto() {
  MissionDocument doc;
  doc.openBuiltin("reconfiguration-acsz");
  bool sawError = false;
  QTimer poll;
  poll.setInterval(20);
  connect(&poll, &QTimer::timeout, this, [&] {
    auto* d = qobject_cast<widgets::MeshImportDialog*>(QApplication::activeModalWidget());
    if (d == nullptr || !d->preview()) {
      return;
    }
    sawError = !d->preview()->ok && !child<QLabel>(d, "error")->isHidden();
    // Pressing the (disabled) OK button does nothing; then the user gives up.
    QTest::mouseClick(child<QDialogButtonBox>(d, "buttons")->button(QDialogButtonBox::Ok),
                      Qt::LeftButton);
    if (d->isVisible()) {
      d->reject();
    }
  });
  poll.start();
  const int index =
      widgets::MeshImportDialog::importInto(&doc, nullptr, kData + "/Spider_binary_truncated.stl");
  poll.stop();
  QCOMPARE(index, -1);
  QVERIFY(sawError);
  QCOMPARE(doc.scenario().obstacles.size(), std::size_t(5));
  QCOMPARE(doc.undoStack()->count(), 0);
}

void TestEditor::goodMeshPreviewAndUnits() {
  widgets::MeshImportDialog dialog;
  QSignalSpy ready(&dialog, &widgets::MeshImportDialog::previewReady);
  dialog.setFile(kData + "/Spider_binary.stl");
  QVERIFY(ready.wait(60000));
  QVERIFY(dialog.preview()->ok);
  QVERIFY(dialog.preview()->triangles > 0);
  auto* preview = child<QLabel>(&dialog, "preview");
  QVERIFY(preview->text().contains(QString::number(dialog.preview()->triangles) + " triangles"));
  auto* buttons = child<QDialogButtonBox>(&dialog, "buttons");
  QVERIFY(buttons->button(QDialogButtonBox::Ok)->isEnabled());

  // Millimetres: scale 0.001 and the extents shown in metres follow.
  auto* units = child<QComboBox>(&dialog, "units");
  units->setCurrentIndex(units->findText("mm"));
  QCOMPARE(dialog.scale(), 1e-3);
  const Eigen::Vector3d e = (dialog.preview()->max - dialog.preview()->min) * 1e-3;
  QVERIFY2(preview->text().contains(QString::number(e.x(), 'g', 4)), qPrintable(preview->text()));
  dialog.setPosition({0.0, 2.0, 0.0});

  const auto o = dialog.obstacle();
  QVERIFY(o.has_value());
  QCOMPARE(o->shape, scene::ObstacleSpec::Shape::Mesh);
  QCOMPARE(o->scale, 1e-3);
  QCOMPARE(o->position.y(), 2.0);
  MissionDocument doc;
  const int i = doc.addObstacle(*o);
  QCOMPARE(i, 0);
  QCOMPARE(doc.scenario().obstacles[0].name, std::string("Spider_binary"));
  QVERIFY(doc.problem().isEmpty());  // it is a valid scenario file entry
}

void TestEditor::meshUpAxisTurnsTheModelUpright() {
  widgets::MeshImportDialog dialog;
  QSignalSpy ready(&dialog, &widgets::MeshImportDialog::previewReady);
  dialog.setFile(kData + "/Spider_binary.stl");
  QVERIFY(ready.wait(60000));
  auto* up = child<QComboBox>(&dialog, "upAxis");
  QCOMPARE(up->count(), 6);
  QVERIFY(dialog.obstacle()->orientation.isApprox(Eigen::Quaterniond::Identity()));  // +Z
  // Each choice maps that file axis to the scene's +z (and keeps a proper rotation).
  const Eigen::Vector3d fileAxis[] = {Eigen::Vector3d::UnitZ(),  Eigen::Vector3d::UnitY(),
                                      -Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(),
                                      -Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitZ()};
  for (int i = 0; i < up->count(); ++i) {
    up->setCurrentIndex(i);
    const Eigen::Matrix3d R = dialog.obstacle()->orientation.toRotationMatrix();
    QVERIFY2((R * fileAxis[i] - Eigen::Vector3d::UnitZ()).norm() < 1e-12,
             qPrintable(up->itemText(i)));
    QVERIFY(std::abs(R.determinant() - 1.0) < 1e-12);
  }
  up->setCurrentIndex(up->findText("+Y up", Qt::MatchStartsWith));
  QVERIFY((dialog.obstacle()->orientation * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ())
              .norm() < 1e-12);
}

void TestEditor::vehiclePanelVacco() {
  MissionDocument doc;
  doc.openBuiltin("reconfiguration-vacco");
  widgets::VehiclePanel panel(&doc);
  const planner::ThrusterLayout vacco = planner::ThrusterLayout::vacco();
  QVERIFY(!vacco.limitations().empty());
  auto* rank = child<QLabel>(&panel, "rankLabel");
  QVERIFY2(rank->text().startsWith("4 of 6"), qPrintable(rank->text()));
  auto* limits = child<QLabel>(&panel, "limitations");
  for (const std::string& l : vacco.limitations()) {
    QVERIFY2(limits->text().contains(QString::fromStdString(l)), qPrintable(limits->text()));
  }
  QVERIFY(child<QLabel>(&panel, "modeLabel")->text().startsWith("underactuated"));
  auto* table = child<QTableWidget>(&panel, "actuators");
  QCOMPARE(table->rowCount(), 5);  // five valves, no wheels
  QCOMPARE(table->item(0, 0)->text(), QString::fromStdString(vacco.thrusters()[0].name));
  QVERIFY(table->item(0, 1)->text().contains("0.01 N"));  // the command range, second
  QVERIFY(child<QLabel>(&panel, "rateLabel")->text().contains("0.5 rad/s"));

  // T10 positively spans: rank 6 and nothing it cannot do.
  QVERIFY(doc.setThrusterPreset("t10"));
  QVERIFY(rank->text().startsWith("6 of 6"));
  QVERIFY(limits->text().startsWith("Nothing"));
  QCOMPARE(table->rowCount(), 10);
  doc.undoStack()->undo();
  QVERIFY(rank->text().startsWith("4 of 6"));
}

void TestEditor::vehiclePanelPresetByCombo() {
  MissionDocument doc;
  doc.openBuiltin("reconfiguration-acsz");
  widgets::VehiclePanel panel(&doc);
  auto* combo = child<QComboBox>(&panel, "layout");
  QCOMPARE(combo->currentIndex(), 0);
  QTest::keyClick(combo, Qt::Key_Down);  // ACS±X
  QCOMPARE(QString::fromStdString(doc.scenario().vehicle.thrusters), QString("acs-x"));
  QCOMPARE(child<QTableWidget>(&panel, "actuators")->rowCount(), 5);  // 2 thrusters + 3 wheels
  auto* mass = child<QDoubleSpinBox>(&panel, "mass");
  mass->setValue(4.5);
  QCOMPARE(doc.scenario().vehicle.body.mass, 4.5);
  auto* jz = child<QDoubleSpinBox>(&panel, "inertiaZ");
  jz->setValue(0.07);  // > Jx + Jy: refused, the box shows the current value again
  QCOMPARE(doc.scenario().vehicle.body.inertia.z(), 0.015);
  QCOMPARE(jz->value(), 0.015);
  QVERIFY(child<QLabel>(&panel, "inertiaNote")->isVisibleTo(&panel));
}

void TestEditor::customLayoutFiles() {
  QTemporaryDir dir;
  const QString good = dir.filePath("pair.json");
  writeText(good, R"({"thrusters": [
      {"name": "a", "position": [0, 0, -0.15], "direction": [0, 0, 1], "max_thrust": 0.05},
      {"name": "b", "position": [0, 0, 0.15], "direction": [0, 0, -1], "max_thrust": 0.05}],
    "acs": {"max_torque": 0.001, "max_rate": 0.5}})");
  const widgets::CustomLayout c = widgets::loadCustomLayout(good);
  QCOMPARE(int(c.thrusters.size()), 2);
  QVERIFY(c.acs.has_value());

  MissionDocument doc;
  doc.openBuiltin("reconfiguration-acsz");
  widgets::VehiclePanel panel(&doc);
  QVERIFY(panel.loadCustomLayoutFile(good));
  QCOMPARE(QString::fromStdString(doc.scenario().vehicle.thrusters), QString("custom"));
  QComboBox* layoutBox = child<QComboBox>(&panel, "layout");
  QCOMPARE(layoutBox->currentIndex(), layoutBox->count() - 1);  // "Custom", after the presets
  QCOMPARE(child<QTableWidget>(&panel, "actuators")->rowCount(), 5);
  QVERIFY(doc.problem().isEmpty());

  const QString bad = dir.filePath("bad.json");
  writeText(bad, R"({"thrusters": [{"position": [0, 0, 0], "direction": [0, 0, 0],
                                    "max_thrust": 0.05}]})");
  QString message;
  try {
    widgets::loadCustomLayout(bad);
    QFAIL("a zero direction was accepted");
  } catch (const widgets::DocumentError& e) {
    message = QString::fromStdString(e.what());
  }
  QVERIFY2(message.contains("bad.json") &&
               message.contains("vehicle.custom_layout.thrusters[0].direction"),
           qPrintable(message));
  const QString broken = dir.filePath("broken.json");
  writeText(broken, "{\"thrusters\": [");
  QVERIFY_THROWS_EXCEPTION(widgets::DocumentError, widgets::loadCustomLayout(broken));
}

void TestEditor::environmentPanelEdits() {
  MissionDocument doc;
  doc.openBuiltin("reconfiguration-acsz");
  widgets::EnvironmentPanel panel(&doc);
  auto* limitSpeed = child<QCheckBox>(&panel, "limitSpeed");
  QVERIFY(limitSpeed->isChecked());
  QCOMPARE(child<QDoubleSpinBox>(&panel, "maxSpeed")->value(), 0.05);
  limitSpeed->setChecked(false);
  QVERIFY(std::isinf(doc.scenario().constraints.maxSpeed));

  auto* fov = child<QGroupBox>(&panel, "fieldOfView");
  QVERIFY(!fov->isChecked());
  fov->setChecked(true);
  QVERIFY(doc.scenario().constraints.fieldOfView.has_value());
  child<QDoubleSpinBox>(&panel, "fovHalfAngle")->setValue(20.0);
  QVERIFY(std::abs(doc.scenario().constraints.fieldOfView->halfAngle -
                   20.0 * std::numbers::pi / 180.0) < 1e-12);
  child<QDoubleSpinBox>(&panel, "fovSensorZ")->setValue(1.0);  // sensor (1, 0, 1), normalised
  QVERIFY((doc.scenario().constraints.fieldOfView->sensor - Eigen::Vector3d(1, 0, 1).normalized())
              .norm() < 1e-12);

  auto* model = child<QComboBox>(&panel, "model");
  model->setCurrentIndex(1);
  QCOMPARE(doc.scenario().environment.model, planner::Environment::Model::Gravity);
  QVERIFY(child<QDoubleSpinBox>(&panel, "gravityZ")->isEnabled());
  QVERIFY(!child<QDoubleSpinBox>(&panel, "orbitRate")->isEnabled());
  auto* cost = child<QComboBox>(&panel, "costModel");
  cost->setCurrentIndex(2);
  QCOMPARE(doc.scenario().cost.model, scene::CostModel::TimeFuel);
  QVERIFY(child<QDoubleSpinBox>(&panel, "lambda")->isEnabled());
  QVERIFY(doc.problem().isEmpty());

  while (doc.undoStack()->canUndo()) {
    doc.undoStack()->undo();
  }
  QVERIFY(!doc.scenario().constraints.fieldOfView.has_value());
  QVERIFY(!fov->isChecked());
  QVERIFY(limitSpeed->isChecked());
  QCOMPARE(model->currentIndex(), 0);
  QVERIFY(!doc.isModified());
}

// Waits for the panel's field build (a worker thread) to report.
bool waitForStatus(QLabel* status, const QString& busyText) {
  for (int i = 0; i < 600 && status->text().contains(busyText); ++i) {
    QTest::qWait(50);
  }
  return !status->text().contains(busyText);
}

void TestEditor::environmentPanelPolyhedron() {
  MissionDocument doc;
  doc.openBuiltin("crater-acsz-polyhedron");
  const std::string original = fileForm(doc.scenario());
  widgets::EnvironmentPanel panel(&doc);
  auto* model = child<QComboBox>(&panel, "model");
  QCOMPARE(model->currentText(), QStringLiteral("Polyhedron (shape model)"));
  auto* body = child<QComboBox>(&panel, "polyhedronBody");
  QCOMPARE(body->count(), 1);
  QCOMPARE(body->currentText(), QStringLiteral("asteroid"));
  auto* given = child<QComboBox>(&panel, "polyhedronMassGiven");
  auto* density = child<QDoubleSpinBox>(&panel, "density");
  auto* gm = child<QDoubleSpinBox>(&panel, "gm");
  QCOMPARE(given->currentIndex(), 0);
  QCOMPARE(density->value(), 2000.0);
  QVERIFY(density->isEnabled() && !gm->isEnabled());
  QCOMPARE(child<QDoubleSpinBox>(&panel, "spinY")->value(), 0.0002909);
  auto* status = child<QLabel>(&panel, "polyhedronStatus");
  QVERIFY(waitForStatus(status, "Computing"));
  QVERIFY2(status->text().contains("11232 facets"), qPrintable(status->text()));

  // Density, then G M instead (the same body: G M = G ρ V), spin: each an undo step.
  density->setValue(2500.0);
  QCOMPARE(doc.scenario().environment.density, 2500.0);
  doc.endEditRun();
  QVERIFY(waitForStatus(status, "Computing"));
  given->setCurrentIndex(1);
  emit given->activated(1);
  const planner::Environment& e = doc.scenario().environment;
  QCOMPARE(e.density, 0.0);
  QVERIFY(e.gm > 0.0);
  QVERIFY(gm->isEnabled() && !density->isEnabled());
  auto field = scene::makePolyhedronGravity(doc.scenario());
  QVERIFY(std::abs(field->density() - 2500.0) < 1e-9 * 2500.0);
  QVERIFY(doc.problem().isEmpty());
  child<QDoubleSpinBox>(&panel, "spinZ")->setValue(1e-4);
  QCOMPARE(doc.scenario().environment.spin, Eigen::Vector3d(0.0, 0.0002909, 1e-4));
  QVERIFY(doc.problem().isEmpty());
  // The scenario as a file says the same.
  const nlohmann::json j = scene::toJsonValue(doc.scenario(), "/");
  QCOMPARE(j["environment"]["model"].get<std::string>(), std::string("polyhedron"));
  QVERIFY(!j["environment"].contains("density"));
  QCOMPARE(j["environment"]["gm"].get<double>(), doc.scenario().environment.gm);

  // Obstacles: the body list follows additions and renames (the body with it).
  scene::ObstacleSpec rock = doc.scenario().obstacles[0];
  rock.name = "rock";
  rock.position += Eigen::Vector3d(400.0, 0.0, 0.0);
  QCOMPARE(doc.addObstacle(rock), 1);
  QCOMPARE(body->count(), 2);
  QVERIFY(doc.renameObstacle(0, "ceres"));
  QCOMPARE(doc.scenario().environment.body, std::string("ceres"));
  QCOMPARE(body->currentText(), QStringLiteral("ceres"));
  body->setCurrentIndex(1);
  emit body->activated(1);
  QCOMPARE(doc.scenario().environment.body, std::string("rock"));
  // The body deleted: named as missing, reported, the scene otherwise intact.
  QVERIFY(doc.removeObstacle(1));
  QCOMPARE(body->currentText(), QStringLiteral("rock (not a mesh obstacle)"));
  QVERIFY(waitForStatus(status, "Computing"));
  QVERIFY2(status->text().contains("No obstacle is named 'rock'"), qPrintable(status->text()));

  while (doc.undoStack()->canUndo()) {
    doc.undoStack()->undo();
  }
  QCOMPARE(fileForm(doc.scenario()), original);
  QCOMPARE(body->currentText(), QStringLiteral("asteroid"));
  QCOMPARE(density->value(), 2000.0);
  QVERIFY(!doc.isModified());

  // Leaving the model drops its fields; undo brings them back.
  model->setCurrentIndex(1);
  QCOMPARE(doc.scenario().environment.model, planner::Environment::Model::Gravity);
  QVERIFY(doc.scenario().environment.body.empty());
  QVERIFY(!body->isVisibleTo(&panel));
  model->setCurrentIndex(2);  // back: the first mesh obstacle, the density shown
  QCOMPARE(doc.scenario().environment.model, planner::Environment::Model::Polyhedron);
  QCOMPARE(doc.scenario().environment.body, std::string("asteroid"));
  QCOMPARE(doc.scenario().environment.density, 2000.0);
  doc.undoStack()->undo();
  doc.undoStack()->undo();
  QCOMPARE(fileForm(doc.scenario()), original);
}

void TestEditor::environmentPanelPolyhedronProblems() {
  // No mesh obstacle: the choice is refused and said why; the scene is unchanged.
  MissionDocument doc;
  widgets::EnvironmentPanel panel(&doc);
  auto* model = child<QComboBox>(&panel, "model");
  auto* status = child<QLabel>(&panel, "polyhedronStatus");
  model->setCurrentIndex(2);
  QCOMPARE(doc.scenario().environment.model, planner::Environment::Model::Hcw);
  QCOMPARE(model->currentIndex(), 0);
  QVERIFY(!doc.isModified());
  QVERIFY(status->isVisibleTo(&panel));
  QVERIFY(status->text().contains("needs the body's shape model as a mesh obstacle"));

  // The crater's open surface: accepted as a scenario, reported as no gravity field.
  doc.openBuiltin("crater-acsz");
  QVERIFY(status->text().isEmpty());
  model->setCurrentIndex(2);
  QCOMPARE(doc.scenario().environment.model, planner::Environment::Model::Polyhedron);
  QCOMPARE(doc.scenario().environment.body, std::string("crater"));
  QVERIFY(waitForStatus(status, "Computing"));
  QVERIFY2(status->text().contains("cannot be computed") &&
               status->text().contains("not a closed surface"),
           qPrintable(status->text()));
  QVERIFY(doc.problem().isEmpty());  // a valid file: the planner says the rest
  doc.undoStack()->undo();
  QCOMPARE(doc.scenario().environment.model, planner::Environment::Model::Gravity);
  QVERIFY(status->text().isEmpty());

  // A box for the body.
  QVERIFY(!doc.setPolyhedron("", 2000.0, 0.0, Eigen::Vector3d::Zero()));
  QVERIFY(!doc.setPolyhedron("crater", 2000.0, 1.0, Eigen::Vector3d::Zero()));  // both
  QVERIFY(!doc.setPolyhedron("crater", 0.0, 0.0, Eigen::Vector3d::Zero()));     // neither
  doc.addBox();
  QVERIFY(doc.setPolyhedron("box", 2000.0, 0.0, Eigen::Vector3d::Zero()));
  QVERIFY(waitForStatus(status, "Computing"));
  QVERIFY2(status->text().contains("'box' is a box, not a mesh"), qPrintable(status->text()));
}

void TestEditor::plannerSettingsMerge() {
  MissionDocument doc;
  scene::PlannerSpec p = doc.scenario().planner;
  const scene::HorizonSpec h = doc.scenario().horizon;
  p.samples = 500;
  QVERIFY(doc.setPlannerSettings(p, h));
  p.samples = 250;
  QVERIFY(doc.setPlannerSettings(p, h));
  QCOMPARE(doc.undoStack()->count(), 1);
  QCOMPARE(doc.scenario().planner.samples, 250);
  QVERIFY(!doc.setPlannerSettings(p, h));  // unchanged
  doc.undoStack()->undo();
  QCOMPARE(doc.scenario().planner.samples, 1000);
  p = doc.scenario().planner;
  p.controlStep = 0.25;  // any field counts (PlannerSpec's operator==)
  QVERIFY(doc.setPlannerSettings(p, h));
  QCOMPARE(doc.scenario().planner.controlStep, 0.25);
  QVERIFY(!doc.setPlannerSettings(p, h));
}

QTEST_MAIN(TestEditor)
#include "test_editor.moc"

// While a slow importer reads the file, the dialog says so with a busy bar, its fields can
// be edited, and the counts replace the message when the read is done.
void TestEditor::importDialogStaysResponsiveWhileReading() {
  HeldImporter importer;
  widgets::MeshImportDialog dialog;
  dialog.show();
  QVERIFY(QTest::qWaitForWindowExposed(&dialog));
  QSignalSpy ready(&dialog, &widgets::MeshImportDialog::previewReady);
  dialog.setFile(kData + "/fels.3ds");  // returns while the importer is held
  QVERIFY(dialog.reading());
  auto* preview = child<QLabel>(&dialog, "preview");
  QCOMPARE(preview->text(), QString("Reading fels.3ds…"));
  QVERIFY(child<QProgressBar>(&dialog, "reading")->isVisible());
  auto* buttons = child<QDialogButtonBox>(&dialog, "buttons");
  QVERIFY(!buttons->button(QDialogButtonBox::Ok)->isEnabled());
  QVERIFY(buttons->button(QDialogButtonBox::Cancel)->isEnabled());
  QPixmap shot = dialog.grab();
  shot.save(QDir::temp().filePath("cubeplan-import-dialog-reading.png"));

  // Events are processed and the fields take input meanwhile.
  bool ran = false;
  QTimer::singleShot(0, &dialog, [&ran] { ran = true; });
  QTRY_VERIFY(ran);
  auto* units = child<QComboBox>(&dialog, "units");
  units->setCurrentIndex(units->findText("mm"));
  QCOMPARE(dialog.scale(), 1e-3);
  QVERIFY(dialog.reading());
  QCOMPARE(ready.count(), 0);

  importer.release();
  QVERIFY(ready.wait(60000));
  QVERIFY(!dialog.reading());
  QVERIFY(dialog.preview()->ok);
  QVERIFY(!child<QProgressBar>(&dialog, "reading")->isVisible());
  QVERIFY2(preview->text().contains(QString::number(dialog.preview()->triangles) + " triangles"),
           qPrintable(preview->text()));
  QVERIFY(buttons->button(QDialogButtonBox::Ok)->isEnabled());
  dialog.grab().save(QDir::temp().filePath("cubeplan-import-dialog-read.png"));
}

// Cancel while the importer is held: importInto returns at once (the read is not waited
// for), nothing is added, and the read's result, arriving after the dialog is gone, is
// dropped.
void TestEditor::cancellingTheImportDialogMidReadIsSafe() {
  // The threads of earlier loads end just after posting their results: wait for them.
  QVERIFY(QTest::qWaitFor([] { return widgets::MeshLoader::threadsRunning() == 0; }, 60000));
  const int before = 0;
  HeldImporter importer;
  MissionDocument doc;
  doc.openBuiltin("reconfiguration-acsz");
  bool sawReading = false;
  QTimer poll;
  poll.setInterval(20);
  connect(&poll, &QTimer::timeout, this, [&] {
    auto* d = qobject_cast<widgets::MeshImportDialog*>(QApplication::activeModalWidget());
    if (d == nullptr || !d->reading()) {
      return;
    }
    sawReading = child<QLabel>(d, "preview")->text().startsWith("Reading fels.3ds");
    QTest::mouseClick(child<QDialogButtonBox>(d, "buttons")->button(QDialogButtonBox::Cancel),
                      Qt::LeftButton);
  });
  poll.start();
  const int index = widgets::MeshImportDialog::importInto(&doc, nullptr, kData + "/fels.3ds");
  poll.stop();
  QCOMPARE(index, -1);
  QVERIFY(sawReading);
  QCOMPARE(widgets::MeshLoader::threadsRunning(), before + 1);  // still held: not waited for
  QCOMPARE(doc.scenario().obstacles.size(), std::size_t(5));
  importer.release();
  QVERIFY(QTest::qWaitFor([&] { return widgets::MeshLoader::threadsRunning() == before; }, 60000));
  QCoreApplication::processEvents();

  // Choosing another file while one is read: only the last one's preview arrives.
  HeldImporter again;
  widgets::MeshImportDialog dialog;
  QSignalSpy ready(&dialog, &widgets::MeshImportDialog::previewReady);
  dialog.setFile(kData + "/fels.3ds");
  dialog.setFile(kData + "/eight.off");
  again.release();
  QVERIFY(ready.wait(60000));
  QVERIFY(QTest::qWaitFor([&] { return widgets::MeshLoader::threadsRunning() == before; }, 60000));
  QCoreApplication::processEvents();
  QCOMPARE(ready.count(), 1);
  QVERIFY(dialog.preview()->path.endsWith("eight.off"));
}

void TestEditor::aFailingReadShowsTheMessage() {
  HeldImporter importer(true);
  widgets::MeshImportDialog dialog;
  QSignalSpy ready(&dialog, &widgets::MeshImportDialog::previewReady);
  dialog.setFile(kData + "/fels.3ds");
  QVERIFY(dialog.reading());
  importer.release();
  QVERIFY(ready.wait(60000));
  QVERIFY(!dialog.preview()->ok);
  auto* error = child<QLabel>(&dialog, "error");
  QVERIFY(!error->isHidden());
  QVERIFY2(error->text().contains("fels.3ds: the test importer refuses it"),
           qPrintable(error->text()));
  QVERIFY(!child<QDialogButtonBox>(&dialog, "buttons")->button(QDialogButtonBox::Ok)->isEnabled());
  QVERIFY(!dialog.obstacle().has_value());
}
