// The CubePlan main window under Xvfb: menus and actions, the editor ↔ view wiring, a
// short plan through the GUI path (runner → view, convergence chart, results, playback),
// export, autosave and its restore offer, error dialogs, the unsaved-changes prompt.
#include <QAction>
#include <QApplication>
#include <QDialogButtonBox>
#include <QDir>
#include <QDockWidget>
#include <QDoubleSpinBox>
#include <QFile>
#include <QFileDialog>
#include <QLabel>
#include <QLegend>
#include <QLegendMarker>
#include <QLineEdit>
#include <QMessageBox>
#include <QMimeData>
#include <QPushButton>
#include <QSignalSpy>
#include <QStandardPaths>
#include <QStatusBar>
#include <QSurfaceFormat>
#include <QTemporaryDir>
#include <QTest>
#include <QTimer>
#include <QUndoStack>
#include <QWindow>
#include <QtCharts/QChart>
#include <functional>
#include <future>
#include <nlohmann/json.hpp>

#include "../held_importer.hpp"
#include "app/gui/autosave.hpp"
#include "app/gui/main_window.hpp"
#include "planner/export.hpp"
#include "scene/atomic_file.hpp"
#include "scene/mesh_repository.hpp"
#include "widgets/editor/mesh_import_dialog.hpp"
#include "widgets/editor/mission_document.hpp"
#include "widgets/planning/convergence_chart.hpp"
#include "widgets/planning/planner_runner.hpp"
#include "widgets/planning/playback_bar.hpp"
#include "widgets/planning/results_panel.hpp"
#include "widgets/testbed/camera_view_dock.hpp"
#include "widgets/testbed/testbed_dock.hpp"
#include "widgets/view/mesh_loader.hpp"
#include "widgets/view/scene_view.hpp"

using namespace cubeplan;
using app::MainWindow;
using widgets::ObjectRef;

namespace {

const QString kData = QStringLiteral(CUBEPLAN_TEST_DATA);

QAction* action(QWidget* w, const char* name) {
  auto* a = w->findChild<QAction*>(QString::fromLatin1(name));
  if (a == nullptr) {
    qWarning("no action %s", name);
  }
  return a;
}

QString readAll(const QString& path) {
  QFile f(path);
  return f.open(QIODevice::ReadOnly) ? QString::fromUtf8(f.readAll()) : QString();
}

// Answers the next modal message box (the prompt of a blocking call) by clicking the
// button whose text is `button`; records the box's text.
void answerNextBox(const QString& button, QString* text = nullptr) {
  auto* timer = new QTimer(qApp);
  timer->setInterval(20);
  QObject::connect(timer, &QTimer::timeout, [timer, button, text] {
    auto* box = qobject_cast<QMessageBox*>(QApplication::activeModalWidget());
    if (box == nullptr) {
      return;
    }
    for (QAbstractButton* b : box->buttons()) {
      if (b->text().remove('&') == button) {
        if (text != nullptr) {
          *text = box->text();
        }
        timer->stop();
        timer->deleteLater();
        b->click();
        return;
      }
    }
  });
  timer->start();
}

bool planWith(MainWindow& w, int samples, int iterations, std::uint64_t seed);

using cubeplan::testing::HeldImporter;

void closeErrorBoxes(QWidget* w) {
  for (QMessageBox* box : w->findChildren<QMessageBox*>("errorMessage")) {
    box->close();
  }
}

}  // namespace

class TestMainWindow : public QObject {
  Q_OBJECT

 private slots:
  void initTestCase();
  void opensWithDocksAndMenus();
  void examplesViaTheMenu();
  void undoRedoViaActions();
  void undoRedoByKeyboard();
  void aPlanGoesStaleWhenTheSceneChanges();
  void aFailedPlanLooksFailed();
  void planFolderCanBeANewFolder();
  void aGoalInsideAnObstacleIsReportedWhileEditing();
  void docksAreReadableAtTheDefaultSize();
  void viewPickingAndDragsAreEdits();
  void failedOpenShowsAMessageAndKeepsTheScene();
  void aSlowOrBrokenMeshDoesNotHoldTheWindow();
  void unsavedChangesPrompt();
  void planThroughTheGui();
  void screenshotWithAPlan();
  void localDownFromTheViewMenu();
  void stopKeepsTheBestPlanSoFar();
  void aPlanThatCannotStartSaysWhatToChange();
  void autosaveAndRestore();
  void dropOfAScenarioOpensIt();
};

void TestMainWindow::initTestCase() {
  // Keep the user's settings and autosaves out of the test.
  QStandardPaths::setTestModeEnabled(true);
  QDir(app::Autosave::directory()).removeRecursively();
}

void TestMainWindow::opensWithDocksAndMenus() {
  MainWindow w;
  w.show();
  QVERIFY(QTest::qWaitForWindowExposed(&w));
  QCOMPARE(w.objectName(), QString("CubePlan"));
  QVERIFY(w.windowTitle().startsWith("CubePlan"));
  QCOMPARE(w.centralWidget(), static_cast<QWidget*>(w.sceneView()));
  for (const char* dock : {"objectsDock", "inspectorDock", "vehicleDock", "environmentDock",
                           "plannerDock", "resultsDock", "playbackDock"}) {
    QVERIFY2(w.findChild<QDockWidget*>(dock) != nullptr, dock);
  }
  QCOMPARE(action(&w, "actionNew")->shortcut(), QKeySequence(QKeySequence::New));
  QCOMPARE(action(&w, "actionSaveAs")->shortcut(), QKeySequence(QKeySequence::SaveAs));
  QCOMPARE(action(&w, "actionPlan")->shortcut(), QKeySequence(Qt::Key_F5));
  QCOMPARE(action(&w, "actionStop")->shortcut(), QKeySequence(Qt::Key_Escape));
  QCOMPARE(action(&w, "actionFit")->shortcut(), QKeySequence("F"));
  QVERIFY(action(&w, "actionRedo")->shortcuts().contains(QKeySequence("Ctrl+Shift+Z")));
  QVERIFY(!action(&w, "actionStop")->isEnabled());
  QVERIFY(!action(&w, "actionExportCommands")->isEnabled());  // no plan yet
  QVERIFY(w.sceneView()->renderError().isEmpty());
  // Testbed > Camera Calibration… opens the calibration panel as a window of its own.
  action(&w, "actionCameraCalibration")->trigger();
  auto* calibration = w.findChild<QWidget*>("calibrationPanel");
  QVERIFY(calibration != nullptr && calibration->isWindow() && calibration->isVisible());
  // Testbed > Show Testbed Dock docks the live-monitoring panel (no plan to fly yet).
  action(&w, "actionShowTestbedDock")->trigger();
  auto* testbedDock = w.findChild<QDockWidget*>("testbedDock");
  QVERIFY(testbedDock != nullptr && testbedDock->isVisible());
  auto* testbedPanel = w.findChild<widgets::TestbedDock*>("testbedPanel");
  QVERIFY(testbedPanel != nullptr && !testbedPanel->plan());
  // Testbed > Camera View opens the camera view dock; on the renderer its vehicle appears
  // in the 3-D view.
  action(&w, "actionCameraView")->trigger();
  auto* camera = w.findChild<cubeplan::widgets::CameraViewDock*>("cameraViewDock");
  QVERIFY(camera != nullptr && camera->isVisible());
  camera->setFrameInterval(0.01);
  camera->openRenderer(2);
  QTRY_VERIFY_WITH_TIMEOUT(w.sceneView()->estimatedVehicles().size() == 1, 60000);
  QCOMPARE(w.sceneView()->estimatedVehicles().front().name, QString("chaser"));
  camera->closeSource();
}

void TestMainWindow::examplesViaTheMenu() {
  MainWindow w;
  w.show();
  QVERIFY(QTest::qWaitForWindowExposed(&w));
  for (const std::string& n : scene::builtinScenarioNames()) {
    QVERIFY2(action(&w, ("actionExample_" + n).c_str()) != nullptr, n.c_str());
  }
  action(&w, "actionExample_crater-t10")->trigger();
  QCOMPARE(QString::fromStdString(w.document()->scenario().name), QString("crater-t10"));
  QCOMPARE(w.sceneView()->scenario().obstacles.size(), std::size_t(1));
  QVERIFY(w.windowTitle().contains("crater-t10"));
  QVERIFY(!w.isWindowModified());
  action(&w, "actionExample_reconfiguration-acsz")->trigger();
  QCOMPARE(w.sceneView()->scenario().obstacles.size(), std::size_t(5));
  QVERIFY(w.document()->filePath().isEmpty());  // Save will ask for a file
}

void TestMainWindow::undoRedoViaActions() {
  MainWindow w;
  w.show();
  QVERIFY(QTest::qWaitForWindowExposed(&w));
  action(&w, "actionExample_reconfiguration-acsz")->trigger();
  QAction* undo = action(&w, "actionUndo");
  QAction* redo = action(&w, "actionRedo");
  QVERIFY(!undo->isEnabled());

  w.document()->setSelection(ObjectRef::obstacle(0));
  QCOMPARE(w.sceneView()->selection(), ObjectRef::obstacle(0));
  auto* y = w.findChild<QDoubleSpinBox*>("positionY");
  QVERIFY(y != nullptr);
  y->setValue(0.25);
  QCOMPARE(w.document()->scenario().obstacles[0].position.y(), 0.25);
  QCOMPARE(w.sceneView()->scenario().obstacles[0].position.y(), 0.25);  // the view follows
  QVERIFY(w.isWindowModified());
  QVERIFY(undo->isEnabled());

  undo->trigger();
  QCOMPARE(w.document()->scenario().obstacles[0].position.y(), 0.0);
  QCOMPARE(w.sceneView()->scenario().obstacles[0].position.y(), 0.0);
  QCOMPARE(y->value(), 0.0);
  QVERIFY(!w.isWindowModified());
  QVERIFY(redo->isEnabled());
  redo->trigger();
  QCOMPARE(w.sceneView()->scenario().obstacles[0].position.y(), 0.25);

  action(&w, "actionAddBox")->trigger();
  QCOMPARE(w.sceneView()->scenario().obstacles.size(), std::size_t(6));
  QVERIFY(action(&w, "actionDelete")->isEnabled());
  action(&w, "actionDelete")->trigger();
  QCOMPARE(w.sceneView()->scenario().obstacles.size(), std::size_t(5));
  undo->trigger();
  undo->trigger();
  undo->trigger();
  QVERIFY(!w.document()->isModified());
}

namespace {

int gAmbiguous = 0;
QtMessageHandler gPreviousHandler = nullptr;
void countAmbiguous(QtMsgType type, const QMessageLogContext& context, const QString& message) {
  if (message.contains("Ambiguous shortcut")) {
    ++gAmbiguous;
  }
  gPreviousHandler(type, context, message);
}

}  // namespace

void TestMainWindow::undoRedoByKeyboard() {
  gAmbiguous = 0;
  gPreviousHandler = qInstallMessageHandler(countAmbiguous);
  {
    MainWindow w;
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    action(&w, "actionNew")->trigger();
    // No key sequence is bound twice (within one action or across actions).
    QSet<QString> bound;
    for (QAction* a : w.findChildren<QAction*>()) {
      for (const QKeySequence& k : a->shortcuts()) {
        if (!k.isEmpty()) {
          QVERIFY2(!bound.contains(k.toString()), qPrintable(k.toString() + " " + a->objectName()));
          bound.insert(k.toString());
        }
      }
    }
    QVERIFY(bound.contains("Ctrl+Shift+Z"));
    QVERIFY(bound.contains("Ctrl+Y"));
    w.activateWindow();
    QVERIFY(QTest::qWaitForWindowActive(&w));
    w.sceneView()->setFocus();
    QWindow* window = w.windowHandle();
    const std::size_t before = w.document()->scenario().obstacles.size();
    action(&w, "actionAddBox")->trigger();
    QCOMPARE(w.document()->scenario().obstacles.size(), before + 1);
    QTest::keyClick(window, Qt::Key_Z, Qt::ControlModifier);  // undo
    QCOMPARE(w.document()->scenario().obstacles.size(), before);
    QTest::keyClick(window, Qt::Key_Z, Qt::ControlModifier | Qt::ShiftModifier);  // redo
    QCOMPARE(w.document()->scenario().obstacles.size(), before + 1);
    QTest::keyClick(window, Qt::Key_Z, Qt::ControlModifier);
    QCOMPARE(w.document()->scenario().obstacles.size(), before);
    QTest::keyClick(window, Qt::Key_Y, Qt::ControlModifier);  // redo, the other way
    QCOMPARE(w.document()->scenario().obstacles.size(), before + 1);
    QTest::keyClick(window, Qt::Key_Z, Qt::ControlModifier);
    QVERIFY(!w.document()->isModified());
  }
  qInstallMessageHandler(gPreviousHandler);
  QCOMPARE(gAmbiguous, 0);
}

void TestMainWindow::aPlanGoesStaleWhenTheSceneChanges() {
  MainWindow w;
  w.show();
  QVERIFY(QTest::qWaitForWindowExposed(&w));
  action(&w, "actionNew")->trigger();
  QVERIFY(planWith(w, 60, 2, 1));
  QVERIFY(w.sceneView()->hasPlan());
  QVERIFY(!w.sceneView()->planStale());
  auto* banner = w.resultsPanel()->findChild<QLabel*>("banner");
  QVERIFY(banner != nullptr && banner->isHidden());

  // Moving the goal: the plan no longer ends there.
  QVERIFY(w.document()->setGoalPosition({1.2, 0.3, 0.0}));
  QVERIFY(w.sceneView()->hasPlan());  // still shown, but marked
  QVERIFY(w.sceneView()->planStale());
  QVERIFY(w.resultsPanel()->isStale());
  QVERIFY(!banner->isHidden());
  QVERIFY2(w.statusBar()->currentMessage().contains("out of date"),
           qPrintable(w.statusBar()->currentMessage()));
  const QImage stale = w.sceneView()->renderImage(QSize(480, 320));
  stale.save("/tmp/cubeplan-stale.png");
  // Undo back to the planned scene: current again; redo: stale again.
  w.document()->undoStack()->undo();
  QVERIFY(!w.sceneView()->planStale());
  QVERIFY(!w.resultsPanel()->isStale());
  QVERIFY(banner->isHidden());
  w.document()->undoStack()->redo();
  QVERIFY(w.sceneView()->planStale());
  // The vehicle, an obstacle: stale too; the optimizer's settings are not the scene.
  w.document()->undoStack()->undo();
  scene::PlannerSpec p = w.document()->scenario().planner;
  p.samples = 500;
  QVERIFY(w.document()->setPlannerSettings(p, w.document()->scenario().horizon));
  QVERIFY(!w.sceneView()->planStale());
  action(&w, "actionAddBox")->trigger();
  QVERIFY(w.sceneView()->planStale());
  w.document()->undoStack()->setClean();
}

void TestMainWindow::aFailedPlanLooksFailed() {
  MainWindow w;
  w.show();
  QVERIFY(QTest::qWaitForWindowExposed(&w));
  QVERIFY(w.openFile(QStringLiteral(CUBEPLAN_TEST_DATA) + "/../widgets/app/wall.json"));
  QVERIFY(planWith(w, 30, 1, 1));
  const auto result = w.planResult();
  QVERIFY(result != nullptr);
  QCOMPARE(result->plan.status, planner::PlanStatus::NoFeasiblePlan);
  QVERIFY(!result->feasible());
  QVERIFY(result->plan.minClearance < 0.0);  // through the wall
  // The colliding points are known, drawn marked, and the words say what happened.
  QCOMPARE(result->colliding.size(), result->plan.trajectory.points.size());
  QVERIFY(std::count(result->colliding.begin(), result->colliding.end(), 1) > 0);
  QVERIFY(std::count(result->colliding.begin(), result->colliding.end(), 0) > 0);
  QVERIFY(w.sceneView()->hasPlan());
  QVERIFY(!w.sceneView()->planFeasible());
  const QString status = w.statusBar()->currentMessage();
  QVERIFY2(status.startsWith("No feasible plan after 1 iteration"), qPrintable(status));
  QVERIFY2(status.contains("collides"), qPrintable(status));
  QVERIFY(!status.contains("no_feasible_plan"));
  auto* banner = w.resultsPanel()->findChild<QLabel*>("banner");
  QVERIFY(banner != nullptr && !banner->isHidden());
  QVERIFY2(banner->text().contains("collides"), qPrintable(banner->text()));
  QVERIFY(!action(&w, "actionExportPlanFolder")->isEnabled());  // not a plan to export
  const QImage shot = w.windowImage();
  shot.save("/tmp/cubeplan-failed.png");
  // The path is drawn in the failed and the colliding colours, not the planned one.
  const QImage view = w.sceneView()->renderImage(QSize(640, 400));
  int failed = 0, colliding = 0;
  for (int y = 0; y < view.height(); ++y) {
    for (int x = 0; x < view.width(); ++x) {
      const QColor c = view.pixelColor(x, y);
      failed +=
          (std::abs(c.red() - 255) + std::abs(c.green() - 170) + std::abs(c.blue() - 40)) < 30;
      colliding +=
          (std::abs(c.red() - 255) + std::abs(c.green() - 40) + std::abs(c.blue() - 40)) < 30;
    }
  }
  QVERIFY2(failed > 20 && colliding > 20, qPrintable(QString("%1 %2").arg(failed).arg(colliding)));
}

void TestMainWindow::planFolderCanBeANewFolder() {
  QTemporaryDir dir;
  MainWindow w;
  w.show();
  QVERIFY(QTest::qWaitForWindowExposed(&w));
  action(&w, "actionNew")->trigger();
  QVERIFY(planWith(w, 60, 2, 1));
  QVERIFY(action(&w, "actionExportPlanFolder")->isEnabled());
  QString proposedDirectory, proposedName;
  QTimer::singleShot(50, [&] {
    auto* d = qobject_cast<QFileDialog*>(QApplication::activeModalWidget());
    if (d == nullptr) {
      return;
    }
    proposedDirectory = d->directory().absolutePath();
    if (auto* name = d->findChild<QLineEdit*>("fileNameEdit")) {
      proposedName = name->text();
    }
    d->setDirectory(dir.path());
    d->selectFile("new-plan");           // does not exist yet
    static_cast<QDialog*>(d)->accept();  // the dialog's own accept(), public in QDialog
  });
  action(&w, "actionExportPlanFolder")->trigger();
  QVERIFY2(QFileInfo(proposedDirectory).isDir(), qPrintable(proposedDirectory));
  QVERIFY2(proposedName.endsWith("-plan"), qPrintable(proposedName));
  QVERIFY2(QFileInfo::exists(dir.filePath("new-plan/plan.json")),
           qPrintable(w.statusBar()->currentMessage()));
  QVERIFY(QFileInfo::exists(dir.filePath("new-plan/commands.csv")));
}

void TestMainWindow::aGoalInsideAnObstacleIsReportedWhileEditing() {
  MainWindow w;
  w.show();
  QVERIFY(QTest::qWaitForWindowExposed(&w));
  QVERIFY(w.openFile(kData + "/scenarios/goal-inside.json"));
  // Reported without planning, naming the obstacle and the depth.
  QTRY_VERIFY_WITH_TIMEOUT(!w.poseProblems().isEmpty(), 20000);
  QVERIFY2(w.poseProblems().front().startsWith(
               "goal.position: the vehicle at the goal intersects obstacle 'ball' by"),
           qPrintable(w.poseProblems().front()));
  QCOMPARE(w.sceneView()->sceneProblems(), w.poseProblems());
  w.sceneView()->renderImage(QSize(640, 400)).save("/tmp/cubeplan-goal-inside.png");
  // Moving the goal out of the ball clears it; moving it back reports it again.
  QVERIFY(w.document()->setGoalPosition({1.0, 0.6, 0.0}));
  QTRY_VERIFY_WITH_TIMEOUT(w.poseProblems().isEmpty() && !w.poseCheckRunning(), 20000);
  QVERIFY(w.sceneView()->sceneProblems().isEmpty());
  QVERIFY(w.document()->setStartPosition({0.9, 0.0, 0.0}));
  QTRY_VERIFY_WITH_TIMEOUT(!w.poseProblems().isEmpty(), 20000);
  QVERIFY(w.poseProblems().front().startsWith("start.position:"));
  w.document()->undoStack()->setClean();
}

// Pictures of the window at its default size with each dock shown, for a person to look
// at (CUBEPLAN_GUI_SCREENSHOTS names a directory), and the checks a test can make: the
// thrust legend names every thruster, the chart titles and the gravity fields fit.
void TestMainWindow::docksAreReadableAtTheDefaultSize() {
  const QString shots = qEnvironmentVariable("CUBEPLAN_GUI_SCREENSHOTS");
  MainWindow w;
  w.show();
  QVERIFY(QTest::qWaitForWindowExposed(&w));
  QTest::qWait(50);
  for (const char* example : {"reconfiguration-t10", "reconfiguration-vacco"}) {
    w.document()->undoStack()->setClean();  // no unsaved-changes prompt
    action(&w, (std::string("actionExample_") + example).c_str())->trigger();
    QVERIFY(planWith(w, 40, 1, 1));
    QVERIFY(w.planResult() != nullptr);
    auto* resultsDock = w.findChild<QDockWidget*>("resultsDock");
    resultsDock->raise();
    QTest::qWait(100);
    const std::vector<QChart*> charts = w.resultsPanel()->charts();
    QVERIFY(!charts.empty());
    QChart* thrust = charts.front();
    // Every thruster has a legend entry whose name is drawn in full (not elided).
    int named = 0;
    for (QLegendMarker* m : thrust->legend()->markers()) {
      if (m->isVisible()) {
        ++named;
        QVERIFY2(!m->label().contains(QChar(0x2026)), qPrintable(m->label()));
      }
    }
    if (!shots.isEmpty()) {
      QDir().mkpath(shots);
      w.windowImage().save(shots + "/" + example + "-results.png");
    }
    QCOMPARE(named, static_cast<int>(w.planResult()->layout.thrusters().size()));
    QVERIFY(thrust->legend()->alignment() == Qt::AlignRight || named <= 4);
    QVERIFY(QFontMetrics(thrust->titleFont()).horizontalAdvance(thrust->title()) <
            thrust->size().width());
    if (!shots.isEmpty()) {
      QDir().mkpath(shots);
      w.windowImage().save(shots + "/" + example + "-results.png");
      w.findChild<QDockWidget*>("plannerDock")->raise();
      QTest::qWait(100);
      w.windowImage().save(shots + "/" + example + "-planner.png");
      w.findChild<QDockWidget*>("vehicleDock")->raise();
      QTest::qWait(100);
      w.windowImage().save(shots + "/" + example + "-vehicle.png");
    }
  }
  w.document()->undoStack()->setClean();
  action(&w, "actionExample_crater-acsz")->trigger();
  w.findChild<QDockWidget*>("environmentDock")->raise();
  QTest::qWait(100);
  // The gravity components are shown whole: each field is as wide as its text needs and
  // not clipped by the dock.
  for (const char* name : {"gravityX", "gravityY", "gravityZ"}) {
    auto* box = w.findChild<QDoubleSpinBox*>(name);
    QVERIFY2(box != nullptr, name);
    QVERIFY2(box->width() >= box->minimumSizeHint().width(),
             qPrintable(QString("%1: %2 < %3")
                            .arg(name)
                            .arg(box->width())
                            .arg(box->minimumSizeHint().width())));
    QVERIFY2(box->visibleRegion().boundingRect() == box->rect(), name);
  }
  if (!shots.isEmpty()) {
    w.windowImage().save(shots + "/crater-environment.png");
  }
}

void TestMainWindow::viewPickingAndDragsAreEdits() {
  MainWindow w;
  w.show();
  QVERIFY(QTest::qWaitForWindowExposed(&w));
  action(&w, "actionExample_reconfiguration-t10")->trigger();
  // A pick in the view selects in the document (and so in the inspector).
  emit w.sceneView()->objectPicked(ObjectRef::goal());
  QCOMPARE(w.document()->selection(), ObjectRef::goal());
  // The end of a handle drag is one undoable edit each.
  emit w.sceneView()->objectMoved(ObjectRef::goal(), Eigen::Vector3d(1.1, 0.05, 0.0));
  emit w.sceneView()->objectMoved(ObjectRef::goal(), Eigen::Vector3d(1.2, 0.05, 0.0));
  QCOMPARE(w.document()->scenario().goal.position, Eigen::Vector3d(1.2, 0.05, 0.0));
  QCOMPARE(w.document()->undoStack()->count(), 2);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
  emit w.sceneView()->objectRotated(ObjectRef::obstacle(2), R);
  QVERIFY(w.document()->scenario().obstacles[2].orientation.toRotationMatrix().isApprox(R, 1e-12));
  emit w.sceneView()->objectRotated(ObjectRef::start(), R);
  QVERIFY(w.document()->scenario().start.R.isApprox(R, 1e-12));
  QCOMPARE(w.document()->undoStack()->count(), 4);
  while (w.document()->undoStack()->canUndo()) {
    action(&w, "actionUndo")->trigger();
  }
  QVERIFY(!w.document()->isModified());
}

void TestMainWindow::failedOpenShowsAMessageAndKeepsTheScene() {
  MainWindow w;
  w.show();
  QVERIFY(QTest::qWaitForWindowExposed(&w));
  action(&w, "actionExample_reconfiguration-acsz")->trigger();
  const std::string before = scene::toJson(w.document()->scenario());
  QVERIFY(!w.openFile(kData + "/scenarios/malformed.json"));
  auto* box = w.findChild<QMessageBox*>("errorMessage");
  QVERIFY(box != nullptr);
  QVERIFY2(box->text().contains("malformed.json:4:38: invalid JSON"), qPrintable(box->text()));
  QVERIFY(box->text().contains("unchanged"));
  QCOMPARE(scene::toJson(w.document()->scenario()), before);
  QCOMPARE(w.sceneView()->scenario().obstacles.size(), std::size_t(5));
  closeErrorBoxes(&w);
}

// Opening a scenario whose meshes are slow to read returns at once: the window says what
// is loading and takes edits meanwhile; a mesh that cannot be read then gets a dialog
// naming the file, and the scenario (with that obstacle, and the edit) is kept.
void TestMainWindow::aSlowOrBrokenMeshDoesNotHoldTheWindow() {
  HeldImporter importer;
  QTemporaryDir dir;
  const QString file = dir.filePath("rocks.json");
  QVERIFY(QFile::copy(kData + "/Spider_binary_truncated.stl", dir.filePath("broken-rock.stl")));
  {
    QFile f(file);
    QVERIFY(f.open(QIODevice::WriteOnly));
    f.write(QStringLiteral(R"({
  "cubeplan_scenario": 1,
  "name": "rocks",
  "start": {"position": [0.0, 0.0, 0.0]},
  "goal": {"position": [1.0, 0.0, 0.0]},
  "obstacles": [
    {"name": "rock", "shape": "mesh", "mesh": "%1", "scale": 0.1,
     "position": [0.5, 1.0, 0.0]},
    {"name": "broken", "shape": "mesh", "mesh": "broken-rock.stl", "position": [0.5, -1.0, 0.0]}
  ]
})")
                .arg(kData + "/fels.3ds")
                .toUtf8());
  }
  MainWindow w;
  w.show();
  QVERIFY(QTest::qWaitForWindowExposed(&w));
  QVERIFY(w.openFile(file));  // returns while both reads are held
  QCOMPARE(w.sceneView()->meshesLoading(), 2);
  auto* status = w.findChild<QLabel*>("meshStatus");
  QVERIFY(status->isVisible());
  QCOMPARE(status->text(), QString("Loading mesh fels.3ds, broken-rock.stl…"));
  bool ran = false;
  QTimer::singleShot(0, &w, [&ran] { ran = true; });
  QTRY_VERIFY(ran);
  QVERIFY(w.document()->addSphere() >= 0);  // an edit meanwhile
  QCOMPARE(w.sceneView()->meshesLoading(), 2);
  QVERIFY(w.findChild<QMessageBox*>("meshErrorMessage") == nullptr);

  importer.release();
  QTRY_VERIFY_WITH_TIMEOUT(w.sceneView()->meshesLoading() == 0, 60000);
  QVERIFY(!status->isVisible());
  QTRY_VERIFY_WITH_TIMEOUT(w.findChild<QMessageBox*>("meshErrorMessage") != nullptr, 10000);
  auto* box = w.findChild<QMessageBox*>("meshErrorMessage");
  QVERIFY2(box->text().contains("obstacles[1].mesh: ") && box->text().contains("broken-rock.stl"),
           qPrintable(box->text()));
  QCOMPARE(w.document()->scenario().obstacles.size(), std::size_t(3));
  QCOMPARE(w.sceneView()->problems().size(), 1);
  QVERIFY(w.sceneView()->problems().at(0).startsWith("obstacles[1].mesh: "));
  // The rock arrived; the broken file's failure is kept (an edit does not read it again).
  QCOMPARE(w.sceneView()->meshCache().size(), std::size_t(2));
  QCOMPARE(w.sceneView()->meshCache().importCount(), 2);
  box->close();

  // Closing a window while its meshes are read (by the view and the start/goal check)
  // does not wait for them: with the importer held, a window that waited would never close.
  HeldImporter again;
  {
    MainWindow other;
    QVERIFY(other.openFile(file));
    QCOMPARE(other.sceneView()->meshesLoading(), 2);
  }
  again.release();
  QVERIFY(QTest::qWaitFor([] { return widgets::MeshLoader::threadsRunning() == 0; }, 60000));
}

void TestMainWindow::unsavedChangesPrompt() {
  MainWindow w;
  w.show();
  QVERIFY(QTest::qWaitForWindowExposed(&w));
  action(&w, "actionExample_reconfiguration-acsz")->trigger();
  QVERIFY(w.document()->addSphere() >= 0);
  QString text;
  answerNextBox("Cancel", &text);
  action(&w, "actionNew")->trigger();  // prompts; Cancel keeps everything
  QVERIFY(text.contains("unsaved changes"));
  QCOMPARE(w.document()->scenario().obstacles.size(), std::size_t(6));
  answerNextBox("Discard");
  action(&w, "actionNew")->trigger();
  QVERIFY(w.document()->scenario().obstacles.empty());
  QVERIFY(!w.document()->isModified());

  // Save from the prompt writes the file (a titled document: no file dialog).
  QTemporaryDir dir;
  QVERIFY(w.saveTo(dir.filePath("mission.json")));
  QVERIFY(w.recentFiles().contains(dir.filePath("mission.json")));
  QVERIFY(w.document()->addBox() >= 0);
  answerNextBox("Save");
  QVERIFY(w.close());
  QVERIFY(!w.document()->isModified());
  QVERIFY(readAll(dir.filePath("mission.json")).contains("\"box\""));
}

namespace {

// Plans the window's document with `samples` and `iterations` through the Plan action and
// waits for the runner to finish.
bool planWith(MainWindow& w, int samples, int iterations, std::uint64_t seed) {
  scene::PlannerSpec p = w.document()->scenario().planner;
  p.samples = samples;
  p.iterations = iterations;
  p.seed = seed;
  w.document()->setPlannerSettings(p, w.document()->scenario().horizon);
  QSignalSpy finished(w.runner(), &widgets::PlannerRunner::finished);
  action(&w, "actionPlan")->trigger();
  if (!w.runner()->isRunning() || !action(&w, "actionStop")->isEnabled() ||
      action(&w, "actionPlan")->isEnabled()) {
    return false;
  }
  return finished.wait(600000);
}

}  // namespace

void TestMainWindow::planThroughTheGui() {
  QTemporaryDir dir;
  MainWindow w;
  w.show();
  QVERIFY(QTest::qWaitForWindowExposed(&w));
  action(&w, "actionNew")->trigger();  // 1 m along x, no obstacles, T = 300 s
  QSignalSpy progress(w.runner(), &widgets::PlannerRunner::progress);
  QSignalSpy iterations(w.runner(), &widgets::PlannerRunner::iteration);
  QVERIFY(planWith(w, 60, 2, 1));
  QCOMPARE(progress.count(), 2);
  QVERIFY(iterations.count() >= 1);  // throttled: at least the latest one

  // The plan reached the view, the convergence chart, the results and playback.
  const auto result = w.planResult();
  QVERIFY(result != nullptr);
  QCOMPARE(result->plan.status, planner::PlanStatus::Planned);
  QVERIFY(w.sceneView()->hasPlan());
  QCOMPARE(w.convergenceChart()->iterations().size(), std::size_t(2));
  QCOMPARE(w.resultsPanel()->result(), result);
  // The whole motion: the thrust phase's 300 s and the attitude slews at both ends.
  QCOMPARE(w.playbackBar()->duration(), result->plan.timeline->duration());
  QVERIFY(w.playbackBar()->duration() > 300.0);
  w.playbackBar()->setTime(150.0);
  QCOMPARE(w.sceneView()->playbackTime(), 150.0);
  QCOMPARE(w.resultsPanel()->cursorTime(), 150.0);
  QVERIFY(action(&w, "actionPlan")->isEnabled());
  QVERIFY(!action(&w, "actionStop")->isEnabled());

  // Export as the command line writes it; the commands parse back.
  QVERIFY(action(&w, "actionExportCommands")->isEnabled());
  const QString commands = dir.filePath("commands.csv");
  QVERIFY(w.exportCommands(commands));
  const planner::CommandSequence seq = planner::parseCommandsCsv(readAll(commands).toStdString());
  // 10 Hz over the whole motion (368 s: 300 s of thrust and a 34 s slew at each end),
  // both ends.
  const double T = result->plan.timeline->duration();
  QCOMPARE(seq.t.size(), static_cast<std::size_t>(std::lround(10.0 * T)) + 1);
  QCOMPARE(seq.t.back(), T);
  QVERIFY(readAll(commands).startsWith("t,force_x,force_y,force_z,torque_x,torque_y,torque_z,"));
  QVERIFY(w.exportTrajectory(dir.filePath("trajectory.csv")));
  QVERIFY(readAll(dir.filePath("trajectory.csv")).startsWith("t,x,y,z,vx,vy,vz,qw,qx,qy,qz"));
  QVERIFY(w.exportViewImage(dir.filePath("view.png"), QSize(640, 400)));
  QCOMPARE(QImage(dir.filePath("view.png")).size(), QSize(640, 400));
  // The whole plan folder, as cubeplan-cli plan writes it: the same commands, the CCSDS
  // files and the plots.
  const QString folder = dir.filePath("plan");
  QVERIFY(action(&w, "actionExportPlanFolder")->isEnabled());
  QVERIFY(w.exportPlanFolder(folder));
  QCOMPARE(readAll(folder + "/commands.csv"), readAll(commands));
  QVERIFY(readAll(folder + "/trajectory.oem").contains("CCSDS_OEM_VERS"));
  QVERIFY(readAll(folder + "/attitude.aem").contains("CCSDS_AEM_VERS"));
  QVERIFY(readAll(folder + "/plan.json").contains("\"metrics\""));
  QVERIFY(!QImage(folder + "/path.png").isNull());
  QVERIFY(!QImage(folder + "/thrust.png").isNull());
  // The plots as shown, as SVG: one file per chart, the convergence chart among them.
  QVERIFY(action(&w, "actionExportPlots")->isEnabled());
  const QString svgs = dir.filePath("svg");
  QVERIFY(w.exportPlots(svgs, "svg"));
  const QStringList files = QDir(svgs).entryList({"*.svg"}, QDir::Files);
  QCOMPARE(files.size(), static_cast<qsizetype>(w.resultsPanel()->charts().size() + 1));
  for (const QString& f : files) {
    QVERIFY2(readAll(svgs + "/" + f).contains("<svg"), qPrintable(f));
  }

  // Editing after planning keeps the plan shown (marked out of date) until the next run.
  QVERIFY(w.document()->setClearance(0.03));
  QVERIFY(w.sceneView()->hasPlan());
  QVERIFY(w.sceneView()->planStale());
  w.document()->undoStack()->setClean();
  // Another scenario: the plan of the old one goes.
  action(&w, "actionExample_reconfiguration-t10")->trigger();
  QVERIFY(!w.sceneView()->hasPlan());
  QVERIFY(w.planResult() == nullptr);
  QVERIFY(w.resultsPanel()->result() == nullptr);
  QCOMPARE(w.playbackBar()->duration(), 0.0);
  QVERIFY(!action(&w, "actionExportCommands")->isEnabled());
}

void TestMainWindow::screenshotWithAPlan() {
  QTemporaryDir dir;
  MainWindow w;
  w.resize(1600, 960);
  w.show();
  QVERIFY(QTest::qWaitForWindowExposed(&w));
  action(&w, "actionExample_reconfiguration-acsz")->trigger();
  QVERIFY(planWith(w, 300, 6, 3));  // as the command line's test plans it
  QCOMPARE(w.planResult()->plan.status, planner::PlanStatus::Planned);
  w.playbackBar()->setTime(120.0);
  w.document()->setSelection(ObjectRef::obstacle(0));
  const QImage shot = w.windowImage();
  QVERIFY(!shot.isNull());
  QVERIFY(shot.save("/tmp/cubeplan-main.png"));
  // The view's area is a rendered scene, not a blank rectangle.
  const QRect area(w.sceneView()->mapTo(&w, QPoint(0, 0)), w.sceneView()->size());
  const QImage viewPart = shot.copy(area);
  QSet<QRgb> colours;
  for (int y = 0; y < viewPart.height(); y += 7) {
    for (int x = 0; x < viewPart.width(); x += 7) {
      colours.insert(viewPart.pixel(x, y));
    }
  }
  QVERIFY2(colours.size() > 50, qPrintable(QString::number(colours.size())));
  QVERIFY(w.exportWindowImage(dir.filePath("window.png")));
  QCOMPARE(QImage(dir.filePath("window.png")).size(), shot.size());
}

// View ▸ Local Down: only for the models with gravity; it shows the arrow in the view
// (its direction is tested in the view's suite). The window at its default size with the
// arrow is left in the temporary directory (docs/polyhedron-gravity.png is that image).
void TestMainWindow::localDownFromTheViewMenu() {
  MainWindow w;
  w.show();
  QVERIFY(QTest::qWaitForWindowExposed(&w));
  QAction* down = action(&w, "actionShowLocalDown");
  QVERIFY(down->isCheckable());
  action(&w, "actionExample_reconfiguration-acsz")->trigger();  // HCW: no down
  QVERIFY(!down->isEnabled());
  action(&w, "actionExample_crater-acsz-polyhedron")->trigger();
  QVERIFY(down->isEnabled());
  down->setChecked(true);
  QVERIFY(w.sceneView()->localDownShown());
  QTRY_VERIFY_WITH_TIMEOUT(w.sceneView()->localGravity().has_value(), 60000);
  QVERIFY(w.sceneView()->localGravity()->normalized().z() < -0.99);
  w.findChild<QDockWidget*>("environmentDock")->raise();  // the polyhedron's fields
  QTest::qWait(300);
  const QImage shot = w.windowImage();
  QVERIFY(!shot.isNull());
  QVERIFY(shot.save(QDir::temp().filePath("cubeplan-local-down-window.png")));
  down->setChecked(false);
  QVERIFY(!w.sceneView()->localDownShown());
}

void TestMainWindow::stopKeepsTheBestPlanSoFar() {
  MainWindow w;
  w.show();
  QVERIFY(QTest::qWaitForWindowExposed(&w));
  action(&w, "actionNew")->trigger();
  scene::PlannerSpec p = w.document()->scenario().planner;
  p.samples = 200;
  p.iterations = 500;
  p.klTolerance = 0.0;  // would run all 500 iterations
  QVERIFY(w.document()->setPlannerSettings(p, w.document()->scenario().horizon));
  QSignalSpy progress(w.runner(), &widgets::PlannerRunner::progress);
  QSignalSpy finished(w.runner(), &widgets::PlannerRunner::finished);
  action(&w, "actionPlan")->trigger();
  QVERIFY(progress.wait(300000));
  action(&w, "actionStop")->trigger();
  QVERIFY(finished.count() == 1 || finished.wait(300000));
  const auto result = finished.front().front().value<std::shared_ptr<const widgets::PlanResult>>();
  QVERIFY(result != nullptr);
  QCOMPARE(result->plan.status, planner::PlanStatus::Cancelled);
  QVERIFY(result->plan.iterations.size() < 500);
  QVERIFY(!w.runner()->isRunning());
  QVERIFY(action(&w, "actionPlan")->isEnabled());
  w.document()->undoStack()->setClean();
}

void TestMainWindow::aPlanThatCannotStartSaysWhatToChange() {
  MainWindow w;
  w.show();
  QVERIFY(QTest::qWaitForWindowExposed(&w));
  QVERIFY(w.openFile(kData + "/scenarios/start-inside.json"));
  const std::string before = scene::toJson(w.document()->scenario());
  QSignalSpy failed(w.runner(), &widgets::PlannerRunner::failed);
  action(&w, "actionPlan")->trigger();
  QVERIFY(failed.wait(120000));
  const QString message = failed.front().front().toString();
  QVERIFY2(message.contains("start.position"), qPrintable(message));
  auto* box = w.findChild<QMessageBox*>("planningError");
  QVERIFY(box != nullptr && box->isVisible());
  QVERIFY(box->text().contains("start.position"));
  QCOMPARE(scene::toJson(w.document()->scenario()), before);  // the scene is unchanged
  QVERIFY(!w.document()->isModified());
  QVERIFY(w.planResult() == nullptr);
  box->close();
}

void TestMainWindow::autosaveAndRestore() {
  QDir(app::Autosave::directory()).removeRecursively();
  {
    MainWindow w;
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    action(&w, "actionExample_reconfiguration-acsz")->trigger();
    QVERIFY(!w.autosave()->saveNow());  // unmodified: nothing to autosave
    QVERIFY(w.document()->setObstacleRadius(0, 1.0) == false);
    QVERIFY(w.document()->renameObstacle(0, "big-servicer"));
    QVERIFY(w.autosave()->saveNow());
    QVERIFY(QFile::exists(w.autosave()->file()));
    QVERIFY(w.autosave()->lastError().isEmpty());
    // This instance is alive: its autosave is not an orphan.
    QVERIFY(app::Autosave::orphans().empty());
    // A crash leaves the file behind; simulate it with a copy that has no live owner.
    QVERIFY(QFile::copy(w.autosave()->file(),
                        QDir(app::Autosave::directory()).filePath("crashed.json")));
    // Saving the document removes its own autosave (nothing left to recover).
    w.document()->undoStack()->setClean();
    QVERIFY(!QFile::exists(w.autosave()->file()));
    w.close();
  }
  const auto orphans = app::Autosave::orphans();
  QCOMPARE(orphans.size(), std::size_t(1));
  QCOMPARE(orphans[0].name, QString("reconfiguration-acsz"));

  MainWindow w;
  w.show();
  QVERIFY(QTest::qWaitForWindowExposed(&w));
  QString question;
  answerNextBox("Restore", &question);
  QVERIFY(w.offerRestore());
  QVERIFY(question.contains("did not exit cleanly"));
  QCOMPARE(w.document()->scenario().obstacles[0].name, std::string("big-servicer"));
  QVERIFY(w.document()->isModified());
  QVERIFY(w.isWindowModified());
  QVERIFY(app::Autosave::orphans().empty());
  QVERIFY(!w.offerRestore());  // offered once
  w.document()->undoStack()->setClean();
}

void TestMainWindow::dropOfAScenarioOpensIt() {
  QTemporaryDir dir;
  scene::saveScenario(scene::loadBuiltinScenario("crater-acsz").scenario,
                      dir.filePath("dropped.json").toStdString());
  MainWindow w;
  w.show();
  QVERIFY(QTest::qWaitForWindowExposed(&w));
  QMimeData data;
  data.setUrls({QUrl::fromLocalFile(dir.filePath("dropped.json"))});
  QDragEnterEvent enter(QPoint(400, 300), Qt::CopyAction, &data, Qt::LeftButton, Qt::NoModifier);
  QApplication::sendEvent(&w, &enter);
  QVERIFY(enter.isAccepted());
  QDropEvent drop(QPointF(400, 300), Qt::CopyAction, &data, Qt::LeftButton, Qt::NoModifier);
  QApplication::sendEvent(&w, &drop);
  QTRY_COMPARE(w.document()->filePath(), dir.filePath("dropped.json"));
  QCOMPARE(QString::fromStdString(w.document()->scenario().name), QString("crater-acsz"));

  // A mesh file opens the import dialog; adding it is one more obstacle.
  bool accepted = false;
  QTimer poll;
  poll.setInterval(20);
  connect(&poll, &QTimer::timeout, this, [&] {
    auto* d = qobject_cast<widgets::MeshImportDialog*>(QApplication::activeModalWidget());
    if (d != nullptr && d->preview() && d->preview()->ok) {
      d->setPosition({4.0, 4.0, 1.0});
      d->accept();
      accepted = true;
    }
  });
  poll.start();
  QMimeData mesh;
  mesh.setUrls({QUrl::fromLocalFile(kData + "/eight.off")});
  QDragEnterEvent enterMesh(QPoint(400, 300), Qt::CopyAction, &mesh, Qt::LeftButton,
                            Qt::NoModifier);
  QApplication::sendEvent(&w, &enterMesh);
  QVERIFY(enterMesh.isAccepted());
  QDropEvent dropMesh(QPointF(400, 300), Qt::CopyAction, &mesh, Qt::LeftButton, Qt::NoModifier);
  QApplication::sendEvent(&w, &dropMesh);
  QTRY_COMPARE_WITH_TIMEOUT(w.document()->scenario().obstacles.size(), std::size_t(2), 60000);
  poll.stop();
  QVERIFY(accepted);
  QCOMPARE(w.document()->scenario().obstacles[1].name, std::string("eight"));
  QCOMPARE(w.document()->scenario().obstacles[1].position, Eigen::Vector3d(4.0, 4.0, 1.0));
  QCOMPARE(w.sceneView()->scenario().obstacles.size(), std::size_t(2));
  // Other files are not taken.
  QMimeData text;
  text.setUrls({QUrl::fromLocalFile(kData + "/README.md")});
  QDragEnterEvent enterText(QPoint(400, 300), Qt::CopyAction, &text, Qt::LeftButton,
                            Qt::NoModifier);
  enterText.ignore();
  QApplication::sendEvent(&w, &enterText);
  QVERIFY(!enterText.isAccepted());
  w.document()->undoStack()->setClean();
}

int main(int argc, char** argv) {
  QSurfaceFormat::setDefaultFormat(widgets::SceneView::defaultFormat());
  QApplication app(argc, argv);
  QApplication::setOrganizationName("CubePlanTest");
  QApplication::setApplicationName("CubePlanTest");
  Q_INIT_RESOURCE(cubeplan);
  TestMainWindow t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_main_window.moc"
