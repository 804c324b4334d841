#include "app/gui/main_window.hpp"

#include <QAction>
#include <QApplication>
#include <QBuffer>
#include <QCloseEvent>
#include <QDir>
#include <QDockWidget>
#include <QDragEnterEvent>
#include <QDropEvent>
#include <QFileDialog>
#include <QFileInfo>
#include <QInputDialog>
#include <QKeySequence>
#include <QLabel>
#include <QLocale>
#include <QMenu>
#include <QMenuBar>
#include <QMessageBox>
#include <QMimeData>
#include <QPainter>
#include <QPushButton>
#include <QRegularExpression>
#include <QScrollArea>
#include <QSettings>
#include <QSplitter>
#include <QStandardPaths>
#include <QStatusBar>
#include <QStyle>
#include <QTimer>
#include <QToolBar>
#include <QToolButton>
#include <QUndoStack>
#include <QUrl>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

#include "app/gui/autosave.hpp"
#include "app/plan_command.hpp"
#include "planner/errors.hpp"
#include "planner/export.hpp"
#include "scene/atomic_file.hpp"
#include "scene/problem.hpp"
#include "widgets/editor/environment_panel.hpp"
#include "widgets/editor/mesh_import_dialog.hpp"
#include "widgets/editor/mission_document.hpp"
#include "widgets/editor/object_inspector.hpp"
#include "widgets/editor/object_list.hpp"
#include "widgets/editor/vehicle_panel.hpp"
#include "widgets/planning/convergence_chart.hpp"
#include "widgets/planning/planner_panel.hpp"
#include "widgets/planning/planner_runner.hpp"
#include "widgets/planning/playback_bar.hpp"
#include "widgets/planning/results_panel.hpp"
#include "widgets/plots/chart_render.hpp"
#include "widgets/testbed/calibration_panel.hpp"
#include "widgets/testbed/camera_view_dock.hpp"
#include "widgets/testbed/testbed_dock.hpp"
#include "widgets/view/scene_view.hpp"

namespace cubeplan::app {

namespace {

constexpr int kMaxRecentFiles = 8;
constexpr double kExportRate = 10.0;  // Hz, as cubeplan-cli's default --rate
const char* const kRecentKey = "recentFiles";

QString withSuffix(QString path, const QString& suffix) {
  if (!path.isEmpty() && QFileInfo(path).suffix().isEmpty()) {
    path += "." + suffix;
  }
  return path;
}

}  // namespace

/// The window a pose check posts its result to, null once the window is gone. The check
/// posts under the lock, so the window cannot go between the test and the post; a result
/// posted before is discarded with the window's pending events.
struct MainWindow::PoseCheckChannel {
  std::mutex mutex;
  MainWindow* window = nullptr;
};

MainWindow::MainWindow(QWidget* parent)
    : QMainWindow(parent), poseChannel_(std::make_shared<PoseCheckChannel>()) {
  poseChannel_->window = this;
  setObjectName("CubePlan");
  setWindowIcon(QIcon(":/icons/cubeplan.svg"));
  setAcceptDrops(true);
  setDockNestingEnabled(true);

  doc_ = new widgets::MissionDocument(this);
  runner_ = new widgets::PlannerRunner(this);
  view_ = new widgets::SceneView(this);
  view_->setObjectName("sceneView");
  setCentralWidget(view_);

  createActions();
  createDocks();
  createMenus();
  connectDocument();
  connectPlanning();
  autosave_ = new Autosave(doc_, 60000, this);

  view_->setScenario(doc_->scenario());
  plannerPanel_->setSettings({doc_->scenario().planner, doc_->scenario().horizon});
  checkPoses();
  readSettings();
  updateTitle();
  updateActions();
  statusBar()->showMessage(tr("Ready"), 3000);
}

MainWindow::~MainWindow() {
  std::lock_guard lock(poseChannel_->mutex);
  poseChannel_->window = nullptr;
}

// ---- construction ---------------------------------------------------------------------------

void MainWindow::createActions() {
  auto make = [this](const QString& text, const QString& name, const QKeySequence& key,
                     const QString& tip, QStyle::StandardPixmap icon = QStyle::SP_CustomBase) {
    auto* a = new QAction(text, this);
    a->setObjectName(name);
    if (!key.isEmpty()) {
      a->setShortcut(key);
    }
    a->setStatusTip(tip);
    a->setToolTip(key.isEmpty()
                      ? tip
                      : tip + QStringLiteral(" (%1)").arg(key.toString(QKeySequence::NativeText)));
    if (icon != QStyle::SP_CustomBase) {
      a->setIcon(style()->standardIcon(icon));
    }
    return a;
  };
  newAction_ = make(tr("&New"), "actionNew", QKeySequence::New, tr("Start a new scenario"),
                    QStyle::SP_FileIcon);
  openAction_ = make(tr("&Open…"), "actionOpen", QKeySequence::Open, tr("Open a scenario file"),
                     QStyle::SP_DialogOpenButton);
  saveAction_ = make(tr("&Save"), "actionSave", QKeySequence::Save, tr("Save the scenario"),
                     QStyle::SP_DialogSaveButton);
  saveAsAction_ = make(tr("Save &As…"), "actionSaveAs", QKeySequence::SaveAs,
                       tr("Save the scenario to another file"));
  importMeshAction_ = make(tr("&Import Mesh…"), "actionImportMesh", QKeySequence(tr("Ctrl+I")),
                           tr("Add an obstacle from a mesh file"), QStyle::SP_DirOpenIcon);
  exportPlanFolderAction_ =
      make(tr("&Plan Folder (as cubeplan-cli plan)…"), "actionExportPlanFolder", {},
           tr("Write plan.json, trajectory.csv, commands.csv, the CCSDS OEM/AEM files and the "
              "PNG plots into a folder, exactly as cubeplan-cli plan does"));
  exportPlotsAction_ = make(tr("P&lots as SVG or PNG…"), "actionExportPlots", {},
                            tr("Save the result plots and the convergence chart, one file each"));
  exportCommandsAction_ =
      make(tr("&Commands (commands.csv)…"), "actionExportCommands", {},
           tr("Write the plan's body force, torque and actuator commands at 10 Hz"));
  exportTrajectoryAction_ =
      make(tr("&Trajectory (trajectory.csv)…"), "actionExportTrajectory", {},
           tr("Write the plan's positions, velocities, attitudes and rates at 10 Hz"));
  exportViewAction_ = make(tr("Screenshot of the &View…"), "actionExportView", {},
                           tr("Save the 3-D view as a PNG image"));
  exportWindowAction_ = make(tr("Screenshot of the &Window…"), "actionExportWindow", {},
                             tr("Save the whole window as a PNG image"));
  quitAction_ = make(tr("&Quit"), "actionQuit", QKeySequence::Quit, tr("Quit CubePlan"));

  undoAction_ = doc_->undoStack()->createUndoAction(this, tr("&Undo"));
  undoAction_->setObjectName("actionUndo");
  undoAction_->setShortcut(QKeySequence::Undo);
  undoAction_->setIcon(style()->standardIcon(QStyle::SP_ArrowBack));
  redoAction_ = doc_->undoStack()->createRedoAction(this, tr("&Redo"));
  redoAction_->setObjectName("actionRedo");
  {
    // The platform's Redo keys plus Ctrl+Shift+Z and Ctrl+Y, each once: a sequence listed
    // twice (QKeySequence::Redo is Ctrl+Shift+Z on Linux) makes the shortcut ambiguous and
    // the key does nothing.
    QList<QKeySequence> keys = QKeySequence::keyBindings(QKeySequence::Redo);
    for (const QKeySequence& k : {QKeySequence(tr("Ctrl+Shift+Z")), QKeySequence(tr("Ctrl+Y"))}) {
      if (!keys.contains(k)) {
        keys.append(k);
      }
    }
    redoAction_->setShortcuts(keys);
  }
  redoAction_->setIcon(style()->standardIcon(QStyle::SP_ArrowForward));
  addBoxAction_ = make(tr("Add &Box"), "actionAddBox", QKeySequence(tr("Ctrl+B")),
                       tr("Add a box obstacle beside the start–goal line"));
  addSphereAction_ = make(tr("Add S&phere"), "actionAddSphere", QKeySequence(tr("Ctrl+E")),
                          tr("Add a sphere obstacle beside the start–goal line"));
  deleteAction_ = make(tr("&Delete"), "actionDelete", QKeySequence::Delete,
                       tr("Delete the selected obstacle"), QStyle::SP_TrashIcon);

  fitAction_ = make(tr("&Fit to Scene"), "actionFit", QKeySequence(tr("F")),
                    tr("Fit the whole scene into the view"));
  topAction_ = make(tr("&Top"), "actionViewTop", QKeySequence(tr("Ctrl+1")),
                    tr("Look down the frame's −z axis"));
  frontAction_ = make(tr("F&ront"), "actionViewFront", QKeySequence(tr("Ctrl+2")),
                      tr("Look along the frame's +y axis"));
  sideAction_ = make(tr("&Side"), "actionViewSide", QKeySequence(tr("Ctrl+3")),
                     tr("Look along the frame's −x axis"));
  isoAction_ =
      make(tr("&Isometric"), "actionViewIso", QKeySequence(tr("Ctrl+4")), tr("An isometric view"));

  localDownAction_ =
      make(tr("Local &Down at the Vehicle"), "actionShowLocalDown", QKeySequence(tr("Ctrl+G")),
           tr("Show the direction of gravity (with the body's centrifugal term) "
              "at the vehicle; constant-gravity and polyhedron models only"));
  localDownAction_->setCheckable(true);

  planAction_ = make(tr("&Plan"), "actionPlan", QKeySequence(Qt::Key_F5),
                     tr("Plan the scenario (on a worker thread)"), QStyle::SP_MediaPlay);
  stopAction_ = make(tr("&Stop"), "actionStop", QKeySequence(Qt::Key_Escape),
                     tr("Stop planning and keep the best plan so far"), QStyle::SP_MediaStop);
  aboutAction_ = make(tr("&About CubePlan"), "actionAbout", {}, tr("About CubePlan"));

  connect(newAction_, &QAction::triggered, this, &MainWindow::newDocument);
  connect(openAction_, &QAction::triggered, this, &MainWindow::open);
  connect(saveAction_, &QAction::triggered, this, &MainWindow::save);
  connect(saveAsAction_, &QAction::triggered, this, &MainWindow::saveAs);
  connect(importMeshAction_, &QAction::triggered, this, [this] { importMesh(); });
  connect(exportPlanFolderAction_, &QAction::triggered, this, &MainWindow::exportPlanFolderDialog);
  connect(exportPlotsAction_, &QAction::triggered, this, &MainWindow::exportPlotsDialog);
  connect(exportCommandsAction_, &QAction::triggered, this, &MainWindow::exportCommandsDialog);
  connect(exportTrajectoryAction_, &QAction::triggered, this, &MainWindow::exportTrajectoryDialog);
  connect(exportViewAction_, &QAction::triggered, this, &MainWindow::exportViewDialog);
  connect(exportWindowAction_, &QAction::triggered, this, &MainWindow::exportWindowDialog);
  connect(quitAction_, &QAction::triggered, this, &QWidget::close);
  connect(addBoxAction_, &QAction::triggered, this, [this] { doc_->addBox(); });
  connect(addSphereAction_, &QAction::triggered, this, [this] { doc_->addSphere(); });
  connect(deleteAction_, &QAction::triggered, this, [this] {
    const widgets::ObjectRef sel = doc_->selection();
    if (sel.kind == widgets::ObjectRef::Obstacle) {
      doc_->removeObstacle(sel.index);
    }
  });
  connect(fitAction_, &QAction::triggered, view_, &widgets::SceneView::fitToScene);
  connect(topAction_, &QAction::triggered, this,
          [this] { view_->setStandardView(widgets::StandardView::Top); });
  connect(frontAction_, &QAction::triggered, this,
          [this] { view_->setStandardView(widgets::StandardView::Front); });
  connect(sideAction_, &QAction::triggered, this,
          [this] { view_->setStandardView(widgets::StandardView::Side); });
  connect(isoAction_, &QAction::triggered, this,
          [this] { view_->setStandardView(widgets::StandardView::Iso); });
  connect(localDownAction_, &QAction::toggled, view_, &widgets::SceneView::setLocalDownShown);
  connect(planAction_, &QAction::triggered, this, &MainWindow::startPlan);
  connect(stopAction_, &QAction::triggered, this, &MainWindow::stopPlan);
  connect(aboutAction_, &QAction::triggered, this, &MainWindow::about);
}

QDockWidget* MainWindow::addDock(const QString& title, const QString& name, QWidget* widget,
                                 Qt::DockWidgetArea area, bool scroll) {
  auto* dock = new QDockWidget(title, this);
  dock->setObjectName(name);
  if (scroll) {
    auto* scrollArea = new QScrollArea(dock);
    scrollArea->setWidgetResizable(true);
    scrollArea->setFrameShape(QFrame::NoFrame);
    scrollArea->setWidget(widget);
    dock->setWidget(scrollArea);
  } else {
    dock->setWidget(widget);
  }
  addDockWidget(area, dock);
  docks_ << dock;
  return dock;
}

void MainWindow::createDocks() {
  objects_ = new widgets::ObjectList(doc_);
  inspector_ = new widgets::ObjectInspector(doc_);
  vehicle_ = new widgets::VehiclePanel(doc_);
  environment_ = new widgets::EnvironmentPanel(doc_);
  plannerPanel_ = new widgets::PlannerPanel();
  convergence_ = new widgets::ConvergenceChart();
  convergence_->setMinimumHeight(220);
  results_ = new widgets::ResultsPanel();
  playback_ = new widgets::PlaybackBar();

  QDockWidget* objects =
      addDock(tr("Objects"), "objectsDock", objects_, Qt::LeftDockWidgetArea, false);
  QDockWidget* inspector =
      addDock(tr("Inspector"), "inspectorDock", inspector_, Qt::LeftDockWidgetArea, true);
  splitDockWidget(objects, inspector, Qt::Vertical);
  QDockWidget* vehicle =
      addDock(tr("Vehicle"), "vehicleDock", vehicle_, Qt::LeftDockWidgetArea, true);
  QDockWidget* environment =
      addDock(tr("Environment"), "environmentDock", environment_, Qt::LeftDockWidgetArea, true);
  tabifyDockWidget(inspector, vehicle);
  tabifyDockWidget(vehicle, environment);
  inspector->raise();

  auto* planner = new QSplitter(Qt::Vertical);
  planner->setObjectName("plannerSplitter");
  auto* settings = new QScrollArea(planner);
  settings->setWidgetResizable(true);
  settings->setFrameShape(QFrame::NoFrame);
  settings->setWidget(plannerPanel_);
  planner->addWidget(settings);
  planner->addWidget(convergence_);
  planner->setStretchFactor(0, 3);
  planner->setStretchFactor(1, 2);
  QDockWidget* plannerDock =
      addDock(tr("Planner"), "plannerDock", planner, Qt::RightDockWidgetArea, false);
  QDockWidget* resultsDock =
      addDock(tr("Results"), "resultsDock", results_, Qt::RightDockWidgetArea, false);
  tabifyDockWidget(plannerDock, resultsDock);
  plannerDock->raise();
  addDock(tr("Playback"), "playbackDock", playback_, Qt::BottomDockWidgetArea, false);
}

void MainWindow::createMenus() {
  QMenu* file = menuBar()->addMenu(tr("&File"));
  file->addAction(newAction_);
  file->addAction(openAction_);
  recentMenu_ = file->addMenu(tr("Open &Recent"));
  recentMenu_->setObjectName("menuRecent");
  connect(recentMenu_, &QMenu::aboutToShow, this, &MainWindow::fillRecentMenu);
  QMenu* examples = file->addMenu(tr("E&xamples"));
  examples->setObjectName("menuExamples");
  try {
    for (const std::string& n : scene::builtinScenarioNames()) {
      const QString name = QString::fromStdString(n);
      QAction* a = examples->addAction(name);
      a->setObjectName("actionExample_" + name);
      a->setStatusTip(tr("Open the built-in scenario %1 (Save asks for a file)").arg(name));
      connect(a, &QAction::triggered, this, [this, name] {
        if (maybeSave(tr("opening %1").arg(name))) {
          openExample(name);
        }
      });
      exampleActions_ << a;
    }
  } catch (const scene::ScenarioError& e) {
    QAction* a = examples->addAction(tr("(no built-in scenarios: %1)").arg(e.what()));
    a->setEnabled(false);
  }
  file->addSeparator();
  file->addAction(saveAction_);
  file->addAction(saveAsAction_);
  file->addSeparator();
  file->addAction(importMeshAction_);
  QMenu* exportMenu = file->addMenu(tr("&Export"));
  exportMenu->setObjectName("menuExport");
  exportMenu->addAction(exportPlanFolderAction_);
  exportMenu->addAction(exportPlotsAction_);
  exportMenu->addAction(exportCommandsAction_);
  exportMenu->addAction(exportTrajectoryAction_);
  exportMenu->addSeparator();
  exportMenu->addAction(exportViewAction_);
  exportMenu->addAction(exportWindowAction_);
  file->addSeparator();
  file->addAction(quitAction_);

  QMenu* edit = menuBar()->addMenu(tr("&Edit"));
  edit->addAction(undoAction_);
  edit->addAction(redoAction_);
  edit->addSeparator();
  edit->addAction(addBoxAction_);
  edit->addAction(addSphereAction_);
  edit->addAction(importMeshAction_);
  edit->addAction(deleteAction_);

  viewMenu_ = menuBar()->addMenu(tr("&View"));
  viewMenu_->addAction(fitAction_);
  viewMenu_->addSeparator();
  viewMenu_->addAction(topAction_);
  viewMenu_->addAction(frontAction_);
  viewMenu_->addAction(sideAction_);
  viewMenu_->addAction(isoAction_);
  viewMenu_->addSeparator();
  viewMenu_->addAction(localDownAction_);
  viewMenu_->addSeparator();
  for (QDockWidget* d : docks_) {
    viewMenu_->addAction(d->toggleViewAction());
  }

  QMenu* plan = menuBar()->addMenu(tr("&Plan"));
  plan->addAction(planAction_);
  plan->addAction(stopAction_);

  // Testbed: the camera calibration window, made on first use (its worker starts then).
  QMenu* testbed = menuBar()->addMenu(tr("&Testbed"));
  testbed->setObjectName("menuTestbed");
  QAction* calibration = testbed->addAction(tr("Camera &Calibration…"));
  calibration->setObjectName("actionCameraCalibration");
  calibration->setStatusTip(
      tr("Calibrate a camera from chessboard or circles-grid views (files or a live camera)"));
  connect(calibration, &QAction::triggered, this, [this] {
    auto* panel = findChild<widgets::CalibrationPanel*>("calibrationPanel");
    if (!panel) {
      panel = new widgets::CalibrationPanel(this);
      panel->setObjectName("calibrationPanel");
      panel->setWindowFlag(Qt::Window);
      panel->resize(1200, 900);
    }
    panel->show();
    panel->raise();
    panel->activateWindow();
  });

  // The Testbed dock (live monitoring over the vehicle link), made on first use.
  QAction* showDock = testbed->addAction(tr("Show Testbed &Dock"));
  showDock->setObjectName("actionShowTestbedDock");
  showDock->setStatusTip(
      tr("Connect to a vehicle or cubeplan-testbed-sim, fly the plan and watch "
         "it (ESTOP: Space while connected)"));
  connect(showDock, &QAction::triggered, this, [this] {
    auto* dock = findChild<QDockWidget*>("testbedDock");
    if (!dock) {
      auto* panel = new widgets::TestbedDock;
      panel->setObjectName("testbedPanel");
      dock = new QDockWidget(tr("Testbed"), this);
      dock->setObjectName("testbedDock");
      auto* scroll = new QScrollArea(dock);
      scroll->setWidgetResizable(true);
      scroll->setFrameShape(QFrame::NoFrame);
      scroll->setWidget(panel);
      dock->setWidget(scroll);
      addDockWidget(Qt::RightDockWidgetArea, dock);
      // A tab beside Planner and Results: the whole height for the link, fans and chart.
      if (auto* results = findChild<QDockWidget*>("resultsDock")) {
        tabifyDockWidget(results, dock);
      }
      viewMenu_->addAction(dock->toggleViewAction());
      connect(panel, &widgets::TestbedDock::linkVehicleChanged, view_,
              [this](bool present, double x, double y, double theta) {
                view_->setLinkVehicle(
                    present ? std::optional(widgets::SceneView::LinkVehicle{x, y, theta})
                            : std::nullopt);
              });
      connect(panel, &widgets::TestbedDock::ghostTimeChanged, view_,
              [this](bool present, double t) {
                view_->setLinkGhostTime(present ? std::optional(t) : std::nullopt);
              });
      connect(panel, &widgets::TestbedDock::message, this,
              [this](const QString& text) { statusBar()->showMessage(text, 8000); });
      updateTestbedPlan();
    }
    dock->show();
    dock->raise();
  });

  // The camera view: a dock made on first use (its worker starts then), drawing the
  // vehicles it estimates into the 3-D view.
  QAction* cameraView = testbed->addAction(tr("Camera &View"));
  cameraView->setObjectName("actionCameraView");
  cameraView->setStatusTip(
      tr("Track the vehicles' LEDs in images, a folder, a live camera or the renderer"));
  connect(cameraView, &QAction::triggered, this, [this] {
    auto* dock = findChild<widgets::CameraViewDock*>("cameraViewDock");
    if (!dock) {
      dock = new widgets::CameraViewDock(this);
      dock->setObjectName("cameraViewDock");
      dock->setSceneView(view_);
      addDockWidget(Qt::RightDockWidgetArea, dock);
      resizeDocks({dock}, {560}, Qt::Horizontal);
      resizeDocks({dock}, {std::max(400, height() * 2 / 3)}, Qt::Vertical);
    }
    dock->show();
    dock->raise();
  });

  QMenu* help = menuBar()->addMenu(tr("&Help"));
  help->addAction(aboutAction_);

  QToolBar* bar = addToolBar(tr("Main"));
  bar->setObjectName("mainToolBar");
  bar->setToolButtonStyle(Qt::ToolButtonTextBesideIcon);
  bar->addAction(newAction_);
  bar->addAction(openAction_);
  bar->addAction(saveAction_);
  bar->addSeparator();
  bar->addAction(undoAction_);
  bar->addAction(redoAction_);
  bar->addSeparator();
  bar->addAction(addBoxAction_);
  bar->addAction(addSphereAction_);
  bar->addAction(importMeshAction_);
  bar->addAction(deleteAction_);
  bar->addSeparator();
  bar->addAction(fitAction_);
  bar->addSeparator();
  bar->addAction(planAction_);
  bar->addAction(stopAction_);
  // Undo/redo name their command ("Undo Move servicer"): icons only, the text in the tip.
  for (QAction* a : {undoAction_, redoAction_}) {
    if (auto* button = qobject_cast<QToolButton*>(bar->widgetForAction(a))) {
      button->setToolButtonStyle(Qt::ToolButtonIconOnly);
    }
  }
  viewMenu_->addAction(bar->toggleViewAction());
}

void MainWindow::connectDocument() {
  connect(doc_, &widgets::MissionDocument::replaced, this, &MainWindow::forgetPlan);
  connect(doc_, &widgets::MissionDocument::changed, this, [this] {
    view_->setScenario(doc_->scenario());
    plannerPanel_->setSettings({doc_->scenario().planner, doc_->scenario().horizon});
    updateTitle();
    updatePlanStale();
    updateActions();
    checkPoses();
  });
  connect(doc_, &widgets::MissionDocument::selectionChanged, this, [this](widgets::ObjectRef ref) {
    view_->setSelection(ref);
    updateActions();
  });
  connect(doc_, &widgets::MissionDocument::modifiedChanged, this, &MainWindow::updateTitle);
  connect(doc_, &widgets::MissionDocument::filePathChanged, this, &MainWindow::updateTitle);

  // The view picks and drags; the document holds the edit.
  connect(view_, &widgets::SceneView::objectPicked, doc_, &widgets::MissionDocument::setSelection);
  connect(view_, &widgets::SceneView::objectMoved, this,
          [this](widgets::ObjectRef ref, const Eigen::Vector3d& p) {
            doc_->endEditRun();  // each drag is its own undo step
            switch (ref.kind) {
              case widgets::ObjectRef::Start:
                doc_->setStartPosition(p);
                break;
              case widgets::ObjectRef::Goal:
                doc_->setGoalPosition(p);
                break;
              case widgets::ObjectRef::Obstacle:
                doc_->setObstaclePosition(ref.index, p);
                break;
              case widgets::ObjectRef::None:
                break;
            }
            doc_->endEditRun();
          });
  connect(view_, &widgets::SceneView::objectRotated, this,
          [this](widgets::ObjectRef ref, const Eigen::Matrix3d& R) {
            doc_->endEditRun();
            switch (ref.kind) {
              case widgets::ObjectRef::Start:
                doc_->setStartAttitude(R);
                break;
              case widgets::ObjectRef::Goal:
                doc_->setGoalOrientation(Eigen::Quaterniond(R));
                break;
              case widgets::ObjectRef::Obstacle:
                doc_->setObstacleOrientation(ref.index, Eigen::Quaterniond(R));
                break;
              case widgets::ObjectRef::None:
                break;
            }
            doc_->endEditRun();
          });
  // Meshes are read off the GUI thread (widgets::MeshLoader): the window stays usable, the
  // status bar says what is loading, and a file that cannot be read gets a dialog naming
  // it; the scenario keeps the obstacle (it is not drawn, and Plan names it).
  meshStatus_ = new QLabel(this);
  meshStatus_->setObjectName("meshStatus");
  meshStatus_->hide();
  statusBar()->addPermanentWidget(meshStatus_);
  connect(view_, &widgets::SceneView::meshesLoadingChanged, this, [this](int loading) {
    meshStatus_->setText(tr("Loading mesh %1…").arg(view_->loadingFiles().join(", ")));
    meshStatus_->setVisible(loading > 0);
  });
  connect(view_, &widgets::SceneView::meshLoadFailed, this,
          [this](int, const QString& message) { showMeshError(message); });
  connect(plannerPanel_, &widgets::PlannerPanel::settingsEdited, this,
          [this](const widgets::PlannerSettings& s) {
            doc_->setPlannerSettings(s.planner, s.horizon);
          });
}

void MainWindow::connectPlanning() {
  plannerPanel_->connectRunner(runner_);
  connect(plannerPanel_, &widgets::PlannerPanel::planRequested, this, &MainWindow::startPlan);
  connect(runner_, &widgets::PlannerRunner::started, this, [this] {
    convergence_->clear();
    view_->clearIteration();
    updateActions();
    statusBar()->showMessage(tr("Planning %1…").arg(doc_->displayName()));
  });
  connect(runner_, &widgets::PlannerRunner::progress, convergence_,
          &widgets::ConvergenceChart::addIteration);
  connect(runner_, &widgets::PlannerRunner::iteration, view_, &widgets::SceneView::setIteration);
  connect(runner_, &widgets::PlannerRunner::finished, this, &MainWindow::planFinished);
  connect(runner_, &widgets::PlannerRunner::failed, this, [this](const QString& message) {
    // The planner panel shows the message box; the scene is untouched.
    discardRun_ = false;
    view_->clearIteration();
    updateActions();
    statusBar()->showMessage(tr("Cannot plan: %1").arg(message), 15000);
  });
  connect(playback_, &widgets::PlaybackBar::timeChanged, this, [this](double t) {
    view_->setPlaybackTime(t);
    results_->setCursorTime(t);
  });
}

void MainWindow::forgetPlan() {
  // Another scenario: its plan (or the run still going) belongs to the old one.
  if (runner_->isRunning()) {
    discardRun_ = true;
    runner_->stop();
  }
  result_.reset();
  view_->clearPlan();
  view_->clearIteration();
  results_->clear();
  convergence_->clear();
  playback_->setDuration(0.0);
  updateActions();
}

void MainWindow::checkPoses() {
  if (poseCheckRunning_) {
    poseCheckPending_ = doc_->scenario();  // checked when the running check is done
    return;
  }
  poseCheckRunning_ = true;
  poseCheckPending_.reset();
  // The check builds the collision world, which reads the scenario's meshes (shared with
  // the view's loads through the repository): a thread of its own that the window does
  // not wait for when it closes; its result is dropped then (see PoseCheckChannel).
  std::thread([channel = poseChannel_, s = doc_->scenario()] {
    QStringList found;
    try {
      const scene::ScenarioProblem sp = scene::makePlanningProblem(s);
      for (const scene::ScenarioError& e : scene::startGoalProblems(s, sp)) {
        found << QString::fromStdString(e.field() + ": " + e.problem());
      }
    } catch (const std::exception&) {
      // Other problems (a missing mesh, a bad field) are reported where they belong.
    }
    std::lock_guard lock(channel->mutex);
    if (MainWindow* w = channel->window) {
      QMetaObject::invokeMethod(
          w, [w, found] { w->posesChecked(found); }, Qt::QueuedConnection);
    }
  }).detach();
}

void MainWindow::posesChecked(const QStringList& found) {
  poseCheckRunning_ = false;
  if (poseCheckPending_) {
    checkPoses();
    return;
  }
  const bool news = found != poseProblems_;
  poseProblems_ = found;
  view_->setSceneProblems(found);
  if (news && !found.isEmpty()) {
    statusBar()->showMessage(found.join("; "), 15000);
  }
}

void MainWindow::updatePlanStale() {
  // The plan shown belongs to the scene it was made for: any other scene (an edit, or an
  // undo past it) marks it out of date; undoing back to that scene makes it current again.
  const bool stale = result_ && !scene::sameScene(result_->scenario, doc_->scenario());
  if (stale == view_->planStale()) {
    return;
  }
  view_->setPlanStale(stale);
  results_->setStale(stale);
  updateActions();
  statusBar()->showMessage(
      stale ? tr("The plan is out of date: the scene has changed since it was planned (F5 plans "
                 "again)")
            : tr("The plan is current again: the scene is the one it was planned for"),
      8000);
}

void MainWindow::planFinished(std::shared_ptr<const widgets::PlanResult> result) {
  updateActions();
  view_->clearIteration();
  if (discardRun_) {
    discardRun_ = false;
    convergence_->clear();
    statusBar()->showMessage(tr("Planning stopped: another scenario was opened"), 5000);
    return;
  }
  if (!result) {
    return;
  }
  const planner::Plan& p = result->plan;
  convergence_->setIterations(p.iterations);
  const int n = static_cast<int>(p.iterations.size());
  if (p.trajectory.points.empty()) {
    statusBar()->showMessage(
        p.status == planner::PlanStatus::Cancelled
            ? tr("Stopped before any sample was evaluated: no plan")
            : tr("No feasible plan after %n iteration(s): no sample met every constraint", nullptr,
                 n),
        15000);
    return;
  }
  result_ = result;
  view_->setPlan(p.trajectory, result->layout);
  view_->setPlanFeasibility(result->feasible(), result->colliding);
  results_->setResult(result);
  updatePlanStale();
  playback_->setDuration(p.trajectory.points.back().t - p.trajectory.points.front().t);
  playback_->setTime(0.0);
  view_->setPlaybackTime(p.trajectory.points.front().t);
  results_->setCursorTime(0.0);
  updateActions();
  const planner::Metrics& m = p.metrics;
  QString what;
  if (p.status == planner::PlanStatus::Planned) {
    what = tr("Planned after %n iteration(s)", nullptr, n) +
           (p.descentSteps > 0
                ? tr(" and a local descent from cost %1").arg(p.descentCostBefore, 0, 'g', 5)
                : QString()) +
           tr(", every constraint holds");
  } else if (result->feasible()) {
    what = tr("Stopped after %n iteration(s): the best plan so far meets every constraint", nullptr,
              n);
  } else {
    const bool collides = std::isfinite(p.minClearance) && p.minClearance < 0.0;
    what = (p.status == planner::PlanStatus::Cancelled
                ? tr("Stopped after %n iteration(s) with no feasible plan", nullptr, n)
                : tr("No feasible plan after %n iteration(s)", nullptr, n)) +
           (collides ? tr(": the best sample (orange) collides, red where it does")
                     : tr(": the best sample (orange) breaks a constraint"));
  }
  statusBar()->showMessage(
      tr("%1 — cost %2, ΔV %3 m/s, fuel %4 N·s, min clearance %5 m")
          .arg(what)
          .arg(p.cost, 0, 'g', 5)
          .arg(m.deltaV, 0, 'f', 4)
          .arg(m.fuel, 0, 'f', 4)
          .arg(std::isfinite(p.minClearance) ? QString::number(p.minClearance, 'f', 3) : tr("∞")));
}

void MainWindow::readSettings() {
  QSettings s;
  if (!restoreGeometry(s.value("window/geometry").toByteArray())) {
    resize(1500, 920);
  }
  if (!restoreState(s.value("window/state").toByteArray())) {
    // The first start: room for the panels (dock sizes apply once the window is laid out).
    QTimer::singleShot(0, this, [this] {
      resizeDocks({findChild<QDockWidget*>("objectsDock"), findChild<QDockWidget*>("plannerDock")},
                  {400, 400}, Qt::Horizontal);
      resizeDocks({findChild<QDockWidget*>("objectsDock")}, {260}, Qt::Vertical);
    });
  }
  lastDirectory_ = s.value("window/lastDirectory").toString();
  localDownAction_->setChecked(s.value("view/localDown", false).toBool());
}

void MainWindow::writeSettings() {
  QSettings s;
  s.setValue("window/geometry", saveGeometry());
  s.setValue("window/state", saveState());
  s.setValue("window/lastDirectory", lastDirectory_);
  s.setValue("view/localDown", localDownAction_->isChecked());
}

// ---- state ----------------------------------------------------------------------------------

void MainWindow::updateTitle() {
  setWindowTitle(tr("CubePlan — %1[*]").arg(doc_->displayName()));
  setWindowModified(doc_->isModified());
  setWindowFilePath(doc_->filePath());
}

bool MainWindow::hasExportablePlan() const {
  return result_ && result_->plan.timeline && !result_->plan.trajectory.points.empty() &&
         result_->plan.violation <= 0.0;
}

void MainWindow::updateActions() {
  const bool running = runner_->isRunning();
  planAction_->setEnabled(!running);
  stopAction_->setEnabled(running);
  deleteAction_->setEnabled(doc_->selection().kind == widgets::ObjectRef::Obstacle);
  exportPlanFolderAction_->setEnabled(hasExportablePlan());
  exportPlotsAction_->setEnabled(hasExportablePlan());
  exportCommandsAction_->setEnabled(hasExportablePlan());
  exportTrajectoryAction_->setEnabled(hasExportablePlan());
  const planner::Environment::Model model = doc_->scenario().environment.model;
  localDownAction_->setEnabled(model == planner::Environment::Model::Gravity ||
                               model == planner::Environment::Model::Polyhedron);
  updateTestbedPlan();
}

void MainWindow::updateTestbedPlan() {
  // The Testbed dock flies the current plan: feasible and made for the scene shown.
  if (auto* panel = findChild<widgets::TestbedDock*>("testbedPanel")) {
    const bool current = hasExportablePlan() && !view_->planStale();
    const auto plan = current ? result_->plan.timeline : nullptr;
    if (plan != panel->plan()) {
      panel->setPlan(plan);
    }
  }
}

void MainWindow::showError(const QString& title, const QString& text) {
  auto* box = new QMessageBox(QMessageBox::Warning, title, text, QMessageBox::Ok, this);
  box->setObjectName("errorMessage");
  box->setAttribute(Qt::WA_DeleteOnClose);
  box->open();
  statusBar()->showMessage(title, 10000);
}

void MainWindow::showMeshError(const QString& message) {
  if (!meshErrorBox_) {
    meshErrors_.clear();
  }
  if (!meshErrors_.contains(message)) {
    meshErrors_ << message;
  }
  const QString text =
      tr("%1\n\nThe obstacle stays in the scenario but is not drawn, and the scenario cannot "
         "be planned until the file is repaired or the obstacle removed (a repaired file is "
         "read again at the next edit, or when the scenario is opened again).")
          .arg(meshErrors_.join("\n"));
  if (meshErrorBox_) {
    meshErrorBox_->setText(text);
  } else {
    meshErrorBox_ = new QMessageBox(QMessageBox::Warning, tr("Could not load a mesh"), text,
                                    QMessageBox::Ok, this);
    meshErrorBox_->setObjectName("meshErrorMessage");
    meshErrorBox_->setAttribute(Qt::WA_DeleteOnClose);
    meshErrorBox_->open();
  }
  statusBar()->showMessage(tr("Mesh not drawn: %1").arg(message), 10000);
}

QStringList MainWindow::recentFiles() const {
  return QSettings().value(kRecentKey).toStringList();
}

void MainWindow::addRecentFile(const QString& path) {
  QStringList files = recentFiles();
  files.removeAll(path);
  files.prepend(path);
  while (files.size() > kMaxRecentFiles) {
    files.removeLast();
  }
  QSettings().setValue(kRecentKey, files);
  lastDirectory_ = QFileInfo(path).absolutePath();
}

void MainWindow::fillRecentMenu() {
  recentMenu_->clear();
  const QStringList files = recentFiles();
  for (const QString& f : files) {
    QAction* a = recentMenu_->addAction(QFileInfo(f).fileName());
    a->setToolTip(f);
    a->setStatusTip(f);
    connect(a, &QAction::triggered, this, [this, f] {
      if (maybeSave(tr("opening %1").arg(QFileInfo(f).fileName()))) {
        openFile(f);
      }
    });
  }
  if (files.isEmpty()) {
    recentMenu_->addAction(tr("(none)"))->setEnabled(false);
    return;
  }
  recentMenu_->addSeparator();
  connect(recentMenu_->addAction(tr("Clear")), &QAction::triggered, this,
          [] { QSettings().remove(kRecentKey); });
}

QString MainWindow::exportDirectory() const {
  // The last folder used, else Documents, else the home folder: one that exists.
  for (const QString& d :
       {lastDirectory_, QStandardPaths::writableLocation(QStandardPaths::DocumentsLocation)}) {
    if (!d.isEmpty() && QFileInfo(d).isDir()) {
      return d;
    }
  }
  return QDir::homePath();
}

// ---- documents ------------------------------------------------------------------------------

bool MainWindow::maybeSave(const QString& action) {
  if (!doc_->isModified()) {
    return true;
  }
  const auto answer = QMessageBox::question(
      this, tr("Unsaved changes"),
      tr("%1 has unsaved changes. Save them before %2?").arg(doc_->displayName(), action),
      QMessageBox::Save | QMessageBox::Discard | QMessageBox::Cancel, QMessageBox::Save);
  if (answer == QMessageBox::Save) {
    return save();
  }
  return answer == QMessageBox::Discard;
}

void MainWindow::newDocument() {
  if (!maybeSave(tr("starting a new scenario"))) {
    return;
  }
  doc_->newDocument();
  statusBar()->showMessage(tr("New scenario"), 3000);
}

void MainWindow::open() {
  if (!maybeSave(tr("opening another scenario"))) {
    return;
  }
  const QString path = QFileDialog::getOpenFileName(this, tr("Open scenario"), exportDirectory(),
                                                    tr("Scenarios (*.json);;All files (*)"));
  if (!path.isEmpty()) {
    openFile(path);
  }
}

bool MainWindow::openFile(const QString& path) {
  try {
    doc_->open(path);
  } catch (const widgets::DocumentError& e) {
    showError(tr("Could not open the scenario"),
              tr("%1\n\nCorrect the field named above in the file (see the scenario format, "
                 "docs/scenario-format.md) or open another file. The current scenario is "
                 "unchanged.")
                  .arg(QString::fromStdString(e.what())));
    return false;
  }
  addRecentFile(doc_->filePath());
  QString message = tr("Opened %1").arg(doc_->filePath());
  if (!doc_->loadWarnings().isEmpty()) {
    message += tr(" (%n warning(s): %1)", nullptr, static_cast<int>(doc_->loadWarnings().size()))
                   .arg(doc_->loadWarnings().join("; "));
  }
  statusBar()->showMessage(message, 10000);
  return true;
}

bool MainWindow::openExample(const QString& name) {
  try {
    doc_->openBuiltin(name);
  } catch (const widgets::DocumentError& e) {
    showError(tr("Could not open the example"), QString::fromStdString(e.what()));
    return false;
  }
  statusBar()->showMessage(tr("Opened the example %1").arg(name), 5000);
  return true;
}

bool MainWindow::save() {
  if (doc_->filePath().isEmpty()) {
    return saveAs();
  }
  return saveTo(doc_->filePath());
}

bool MainWindow::saveAs() {
  const QString suggested =
      QDir(exportDirectory()).filePath(QString::fromStdString(doc_->scenario().name) + ".json");
  const QString path = withSuffix(
      QFileDialog::getSaveFileName(this, tr("Save scenario"), suggested, tr("Scenarios (*.json)")),
      "json");
  return !path.isEmpty() && saveTo(path);
}

bool MainWindow::saveTo(const QString& path) {
  try {
    doc_->saveAs(path);
  } catch (const widgets::DocumentError& e) {
    showError(tr("Could not save the scenario"),
              tr("%1\n\nThe previous file (if any) is unchanged; the scenario is still open.")
                  .arg(QString::fromStdString(e.what())));
    return false;
  }
  addRecentFile(doc_->filePath());
  statusBar()->showMessage(tr("Saved %1").arg(doc_->filePath()), 5000);
  return true;
}

void MainWindow::importMesh(const QString& file) {
  const int index = widgets::MeshImportDialog::importInto(doc_, this, file);
  if (index >= 0) {
    statusBar()->showMessage(
        tr("Added %1").arg(QString::fromStdString(doc_->scenario().obstacles[index].name)), 5000);
  }
}

// ---- export ---------------------------------------------------------------------------------

bool MainWindow::exportPlanFolder(const QString& directory) {
  if (!hasExportablePlan()) {
    showError(tr("Nothing to export"), tr("Plan the scenario first (Plan ▸ Plan, F5)."));
    return false;
  }
  QString written;
  try {
    app::PlanOptions options;
    options.outDir = directory.toStdString();
    options.rate = kExportRate;
    const std::vector<app::OutputFile> files =
        app::planFiles(result_->scenario, result_->plan, result_->layout, options);
    written = QString::fromStdString(app::writePlanFiles(options.outDir, files, options.plots));
  } catch (const std::exception& e) {
    showError(tr("Could not export the plan"), QString::fromStdString(e.what()));
    return false;
  }
  lastDirectory_ = QDir(directory).absolutePath();
  statusBar()->showMessage(tr("Wrote %1 into %2").arg(written, directory), 8000);
  return true;
}

bool MainWindow::exportPlots(const QString& directory, const QString& format) {
  if (!hasExportablePlan()) {
    showError(tr("Nothing to export"), tr("Plan the scenario first (Plan ▸ Plan, F5)."));
    return false;
  }
  std::vector<QChart*> charts = results_->charts();
  charts.push_back(convergence_->chart());
  QStringList written;
  try {
    QDir().mkpath(directory);
    for (QChart* chart : charts) {
      // File name from the chart's title: "Thrust per thruster — x" → thrust_per_thruster.
      QString name = chart->title().section(QChar(0x2014), 0, 0).trimmed().toLower();
      name.replace(QRegularExpression("[^a-z0-9]+"), "_");
      name = name.isEmpty() ? QString("plot_%1").arg(written.size() + 1) : name;
      const QString path = QDir(directory).filePath(name + "." + format);
      widgets::renderChart(chart, path, QSize(1200, 700));
      written << QFileInfo(path).fileName();
    }
  } catch (const std::exception& e) {
    showError(tr("Could not export the plots"), QString::fromStdString(e.what()));
    return false;
  }
  lastDirectory_ = QDir(directory).absolutePath();
  statusBar()->showMessage(tr("Wrote %1 into %2").arg(written.join(", "), directory), 8000);
  return true;
}

bool MainWindow::exportText(const QString& path, const QString& what,
                            const std::function<std::string(const planner::PlannedMotion&)>& text) {
  if (!hasExportablePlan()) {
    showError(tr("Nothing to export"), tr("Plan the scenario first (Plan ▸ Plan, F5)."));
    return false;
  }
  try {
    scene::writeFileAtomically(path.toStdString(), text(*result_->plan.timeline));
  } catch (const std::exception& e) {
    showError(tr("Could not export the %1").arg(what), QString::fromStdString(e.what()));
    return false;
  }
  lastDirectory_ = QFileInfo(path).absolutePath();
  statusBar()->showMessage(tr("Wrote %1").arg(path), 5000);
  return true;
}

bool MainWindow::exportCommands(const QString& path) {
  return exportText(path, tr("commands"), [](const planner::PlannedMotion& m) {
    return planner::commandsCsv(m, kExportRate);
  });
}

bool MainWindow::exportTrajectory(const QString& path) {
  return exportText(path, tr("trajectory"), [](const planner::PlannedMotion& m) {
    return planner::trajectoryCsv(m, kExportRate);
  });
}

namespace {

void writePng(const QImage& image, const QString& path) {
  QByteArray bytes;
  QBuffer buffer(&bytes);
  buffer.open(QIODevice::WriteOnly);
  if (!image.save(&buffer, "PNG")) {
    throw scene::FileWriteError(path.toStdString(), "the image could not be encoded as PNG");
  }
  scene::writeFileAtomically(path.toStdString(), std::string_view(bytes.constData(), bytes.size()));
}

}  // namespace

bool MainWindow::exportViewImage(const QString& path, QSize size) {
  if (size.isEmpty()) {
    size = view_->size() * view_->devicePixelRatioF();
  }
  const QImage image = view_->renderImage(size);
  if (image.isNull()) {
    showError(tr("Could not render the view"),
              tr("%1\n\nOpenGL 3.3 core is needed.").arg(view_->renderError()));
    return false;
  }
  try {
    writePng(image, path);
  } catch (const scene::FileWriteError& e) {
    showError(tr("Could not save the image"), QString::fromStdString(e.what()));
    return false;
  }
  lastDirectory_ = QFileInfo(path).absolutePath();
  statusBar()->showMessage(tr("Wrote %1").arg(path), 5000);
  return true;
}

QImage MainWindow::windowImage() {
  QPixmap shot = grab();
  // The GL view's own rendering (grab() of a QOpenGLWidget depends on the platform).
  const QImage scene = view_->renderImage(view_->size() * shot.devicePixelRatio());
  if (!scene.isNull()) {
    QPainter painter(&shot);
    painter.drawImage(QRect(view_->mapTo(this, QPoint(0, 0)), view_->size()), scene);
  }
  return shot.toImage();
}

bool MainWindow::exportWindowImage(const QString& path) {
  try {
    writePng(windowImage(), path);
  } catch (const scene::FileWriteError& e) {
    showError(tr("Could not save the image"), QString::fromStdString(e.what()));
    return false;
  }
  lastDirectory_ = QFileInfo(path).absolutePath();
  statusBar()->showMessage(tr("Wrote %1").arg(path), 5000);
  return true;
}

QString MainWindow::askSavePath(const QString& title, const QString& fileName,
                                const QString& filter, const char* suffix) {
  return withSuffix(
      QFileDialog::getSaveFileName(this, title, QDir(exportDirectory()).filePath(fileName), filter),
      suffix);
}

namespace {

// A folder chooser that also takes the name of a folder that does not exist yet and
// creates it (QFileDialog's own Directory mode refuses one: "Directory not found").
class NewFolderDialog : public QFileDialog {
 public:
  NewFolderDialog(QWidget* parent, const QString& title, const QString& directory,
                  const QString& proposed)
      : QFileDialog(parent, title, directory) {
    setObjectName("planFolderDialog");
    setFileMode(QFileDialog::Directory);
    setOption(QFileDialog::ShowDirsOnly);
    setOption(QFileDialog::DontUseNativeDialog);  // accept() below must run
    setLabelText(QFileDialog::FileName, tr("Folder (created when new):"));
    setLabelText(QFileDialog::Accept, tr("Export"));
    selectFile(proposed);
  }

  void accept() override {
    const QStringList files = selectedFiles();
    if (!files.isEmpty() && !files.front().isEmpty() && !QFileInfo::exists(files.front())) {
      if (!QDir().mkpath(files.front())) {
        QMessageBox::warning(this, windowTitle(),
                             tr("Cannot create the folder %1.").arg(files.front()));
        return;
      }
    }
    QFileDialog::accept();
  }
};

}  // namespace

void MainWindow::exportPlanFolderDialog() {
  // Proposes a new folder named after the scenario in the export directory.
  const QString name =
      QString::fromStdString(result_ ? result_->scenario.name : doc_->scenario().name);
  NewFolderDialog dialog(this, tr("Export the plan into a folder"), exportDirectory(),
                         (name.isEmpty() ? QStringLiteral("plan") : name + "-plan"));
  if (dialog.exec() == QDialog::Accepted && !dialog.selectedFiles().isEmpty()) {
    exportPlanFolder(dialog.selectedFiles().front());
  }
}

void MainWindow::exportPlotsDialog() {
  const QString dir = QFileDialog::getExistingDirectory(this, tr("Export the plots into a folder"),
                                                        exportDirectory());
  if (dir.isEmpty()) {
    return;
  }
  const QStringList formats{tr("SVG (vector)"), tr("PNG (1200 × 700)")};
  bool ok = false;
  const QString choice =
      QInputDialog::getItem(this, tr("Plot format"), tr("Format:"), formats, 0, false, &ok);
  if (ok) {
    exportPlots(dir, choice == formats[0] ? "svg" : "png");
  }
}

void MainWindow::exportCommandsDialog() {
  const QString path =
      askSavePath(tr("Export commands"), "commands.csv", tr("CSV files (*.csv)"), "csv");
  if (!path.isEmpty()) {
    exportCommands(path);
  }
}

void MainWindow::exportTrajectoryDialog() {
  const QString path =
      askSavePath(tr("Export trajectory"), "trajectory.csv", tr("CSV files (*.csv)"), "csv");
  if (!path.isEmpty()) {
    exportTrajectory(path);
  }
}

void MainWindow::exportViewDialog() {
  const QString path =
      askSavePath(tr("Save view image"), "view.png", tr("PNG images (*.png)"), "png");
  if (!path.isEmpty()) {
    exportViewImage(path);
  }
}

void MainWindow::exportWindowDialog() {
  const QString path =
      askSavePath(tr("Save window image"), "cubeplan.png", tr("PNG images (*.png)"), "png");
  if (!path.isEmpty()) {
    exportWindowImage(path);
  }
}

// ---- planning -------------------------------------------------------------------------------

bool MainWindow::startPlan() {
  if (runner_->isRunning()) {
    return false;
  }
  discardRun_ = false;
  const bool started = runner_->start(doc_->scenario());
  updateActions();
  return started;
}

void MainWindow::stopPlan() {
  if (runner_->isRunning()) {
    runner_->stop();
    statusBar()->showMessage(tr("Stopping: the best plan so far follows"), 5000);
  }
}

// ---- session --------------------------------------------------------------------------------

bool MainWindow::offerRestore() {
  const std::vector<Autosave::Orphan> found = Autosave::orphans();
  if (found.empty()) {
    return false;
  }
  const Autosave::Orphan& o = found.front();
  const QString what = o.name.isEmpty() ? tr("an untitled scenario") : o.name;
  QMessageBox box(
      QMessageBox::Question, tr("Restore unsaved work?"),
      tr("CubePlan did not exit cleanly last time. Unsaved changes to %1%2 were "
         "autosaved at %3.\n\nRestore them?")
          .arg(what, o.documentPath.isEmpty() ? QString() : tr(" (%1)").arg(o.documentPath),
               QLocale().toString(o.saved, QLocale::ShortFormat)),
      QMessageBox::NoButton, this);
  box.setObjectName("restoreQuestion");
  QPushButton* restore = box.addButton(tr("Restore"), QMessageBox::AcceptRole);
  box.addButton(tr("Discard"), QMessageBox::DestructiveRole);
  box.setDefaultButton(restore);
  box.exec();
  if (box.clickedButton() != restore) {
    Autosave::remove(o);
    return false;
  }
  try {
    const scene::Scenario s = Autosave::load(o);
    doc_->reset(s, o.documentPath, true);
  } catch (const widgets::DocumentError& e) {
    showError(tr("Could not restore the autosave"),
              tr("%1\n\nThe autosave is kept at %2; fix it in a text editor and open it, or "
                 "choose Discard next time.")
                  .arg(QString::fromStdString(e.what()), o.file));
    return false;
  }
  Autosave::remove(o);
  autosave_->saveNow();  // the restored work is this session's to protect now
  statusBar()->showMessage(tr("Restored the autosave of %1").arg(what), 10000);
  return true;
}

void MainWindow::about() {
  auto* box = new QMessageBox(
      QMessageBox::NoIcon, tr("About CubePlan"),
      tr("<h3>CubePlan %1</h3><p>Trajectory planning for cubesat proximity operations: "
         "rigid-body dynamics in the Hill–Clohessy–Wiltshire frame or constant gravity, "
         "trajectories through waypoints, exact controls by differential flatness or dynamics "
         "inversion, optimised by the cross-entropy method (Kobilarov &amp; Pellegrino).</p>"
         "<p>BSD-3-Clause licence. Qt %2.</p>")
          .arg(QStringLiteral(CUBEPLAN_VERSION), QLatin1String(qVersion())),
      QMessageBox::Ok, this);
  box->setObjectName("aboutBox");
  box->setIconPixmap(windowIcon().pixmap(96, 96));
  box->setAttribute(Qt::WA_DeleteOnClose);
  box->open();
}

void MainWindow::closeEvent(QCloseEvent* event) {
  if (!maybeSave(tr("quitting"))) {
    event->ignore();
    return;
  }
  runner_->stop();
  writeSettings();
  autosave_->discard();
  event->accept();
}

void MainWindow::dragEnterEvent(QDragEnterEvent* event) {
  if (!event->mimeData()->hasUrls()) {
    return;
  }
  for (const QUrl& url : event->mimeData()->urls()) {
    const QString f = url.toLocalFile();
    if (!f.isEmpty() && (widgets::MeshImportDialog::isMeshFile(f) ||
                         QFileInfo(f).suffix().compare("json", Qt::CaseInsensitive) == 0)) {
      event->acceptProposedAction();
      return;
    }
  }
}

void MainWindow::dropEvent(QDropEvent* event) {
  for (const QUrl& url : event->mimeData()->urls()) {
    const QString f = url.toLocalFile();
    if (f.isEmpty()) {
      continue;
    }
    if (QFileInfo(f).suffix().compare("json", Qt::CaseInsensitive) == 0) {
      event->acceptProposedAction();
      QMetaObject::invokeMethod(
          this,
          [this, f] {
            if (maybeSave(tr("opening %1").arg(QFileInfo(f).fileName()))) {
              openFile(f);
            }
          },
          Qt::QueuedConnection);
      return;
    }
    if (widgets::MeshImportDialog::isMeshFile(f)) {
      event->acceptProposedAction();
      // After the drop has finished: the dialog runs its own event loop.
      QMetaObject::invokeMethod(
          this, [this, f] { importMesh(f); }, Qt::QueuedConnection);
      return;
    }
  }
}

}  // namespace cubeplan::app
