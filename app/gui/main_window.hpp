#pragma once

#include <QImage>
#include <QMainWindow>
#include <QPointer>
#include <QSize>
#include <QString>
#include <QStringList>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "scene/scenario.hpp"

#include "planner/planned_motion.hpp"

class QAction;
class QDockWidget;
class QLabel;
class QMenu;
class QMessageBox;

namespace cubeplan::widgets {
class ConvergenceChart;
class EnvironmentPanel;
class MissionDocument;
class ObjectInspector;
class ObjectList;
class PlannerPanel;
class PlannerRunner;
class PlaybackBar;
class ResultsPanel;
class SceneView;
class VehiclePanel;
struct PlanResult;
}  // namespace cubeplan::widgets

namespace cubeplan::app {

class Autosave;

/// The CubePlan desktop window: the 3-D scene view in the centre; docks for the object
/// list, the inspector, the vehicle, the environment, the planner (settings, Plan/Stop,
/// live convergence), the results (plots, metrics) and playback. Menus File (New, Open…,
/// Open Recent, Examples, Save, Save As…, Import Mesh…, Export ▸ commands / trajectory
/// (as cubeplan-cli writes them) / view and window screenshots, Quit), Edit (Undo, Redo,
/// Add Box, Add Sphere, Delete), View (Fit to Scene, Top/Front/Side/Iso, the docks), Plan
/// (Plan, Stop), Testbed (Camera Calibration…: a window of its own), Help (About); a
/// toolbar with the common actions.
///
/// Planning runs on PlannerRunner's worker thread; the window only reacts to its signals.
/// Errors (a file that does not load, a failed export) are shown in a message box that says
/// what to change; the scene survives every error. Settings (geometry, dock layout, recent
/// files) are kept with QSettings. The modified document is autosaved every 60 s
/// (Autosave) and offered for restoring after a crash (offerRestore()).
///
/// Object names of the actions: actionNew, actionOpen, actionSave, actionSaveAs,
/// actionImportMesh, actionExportCommands, actionExportTrajectory, actionExportView,
/// actionExportWindow, actionQuit, actionUndo, actionRedo, actionAddBox, actionAddSphere,
/// actionDelete, actionFit, actionViewTop, actionViewFront, actionViewSide, actionViewIso,
/// actionPlan, actionStop, actionCameraCalibration, actionAbout, and actionExample_<name>
/// per built-in scenario.
class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  explicit MainWindow(QWidget* parent = nullptr);
  ~MainWindow() override;

  widgets::MissionDocument* document() const { return doc_; }
  widgets::SceneView* sceneView() const { return view_; }
  widgets::PlannerRunner* runner() const { return runner_; }
  widgets::PlannerPanel* plannerPanel() const { return plannerPanel_; }
  widgets::ConvergenceChart* convergenceChart() const { return convergence_; }
  widgets::ResultsPanel* resultsPanel() const { return results_; }
  widgets::PlaybackBar* playbackBar() const { return playback_; }
  Autosave* autosave() const { return autosave_; }
  /// What the last start/goal check while editing found (empty: both poses clear).
  QStringList poseProblems() const { return poseProblems_; }
  bool poseCheckRunning() const { return poseCheckRunning_; }
  /// The last plan shown (null before the first).
  std::shared_ptr<const widgets::PlanResult> planResult() const { return result_; }

  // What the actions do, without their file dialogs and prompts. Each returns false
  // after showing a message box (non-blocking, object name "errorMessage") on failure.
  bool openFile(const QString& path);
  bool openExample(const QString& name);
  bool saveTo(const QString& path);
  /// commands.csv / trajectory.csv of the last plan at 10 Hz, as cubeplan-cli writes them.
  /// Every file `cubeplan-cli plan` writes (plan.json, trajectory.csv, commands.csv,
  /// trajectory.oem, attitude.aem, the PNG plots), written atomically into `directory`.
  bool exportPlanFolder(const QString& directory);
  /// The result plots (thrust, torque, velocity, angular velocity, as shown, with the
  /// playback cursor) and the convergence chart, one file each in `directory`, as SVG or
  /// PNG (`format` "svg" or "png"). Returns false (after a dialog) on failure.
  bool exportPlots(const QString& directory, const QString& format);
  bool exportCommands(const QString& path);
  bool exportTrajectory(const QString& path);
  /// The 3-D view rendered off screen (size: the view's size in device pixels when empty).
  bool exportViewImage(const QString& path, QSize size = {});
  /// The whole window (QWidget::grab with the view's own rendering in place).
  bool exportWindowImage(const QString& path);
  QImage windowImage();
  /// Starts planning the document's scenario (false while a run is in progress).
  bool startPlan();
  void stopPlan();

  /// Offers to restore an autosave left by a session that did not exit cleanly; returns
  /// true when one was restored.
  bool offerRestore();
  QStringList recentFiles() const;

 protected:
  void closeEvent(QCloseEvent* event) override;
  void dragEnterEvent(QDragEnterEvent* event) override;
  void dropEvent(QDropEvent* event) override;

 private:
  void createActions();
  void createMenus();
  void createDocks();
  void connectDocument();
  void connectPlanning();
  void readSettings();
  void writeSettings();

  void newDocument();
  void open();
  bool save();
  bool saveAs();
  void importMesh(const QString& file = {});
  void exportPlanFolderDialog();
  void exportPlotsDialog();
  void exportCommandsDialog();
  void exportTrajectoryDialog();
  void exportViewDialog();
  void exportWindowDialog();
  void about();
  /// The unsaved-changes prompt; true to go on (saved or discarded).
  bool maybeSave(const QString& action);
  void addRecentFile(const QString& path);
  void fillRecentMenu();
  void updateTitle();
  void updateActions();
  /// Hands the current plan (or none) to the Testbed dock when it exists.
  void updateTestbedPlan();
  void planFinished(std::shared_ptr<const widgets::PlanResult> result);
  void forgetPlan();
  void updatePlanStale();
  /// Checks the start and goal poses against the obstacles on a worker thread (meshes are
  /// imported there) and shows what it finds in the view and the status bar.
  void checkPoses();
  void showError(const QString& title, const QString& text);
  /// One dialog for the meshes that failed to load (a failure arriving while it is open
  /// is added to it).
  void showMeshError(const QString& message);
  QString exportDirectory() const;
  /// Writes text(the plan's motion) to `path` atomically; a dialog naming `what` on failure.
  bool exportText(const QString& path, const QString& what,
                  const std::function<std::string(const planner::PlannedMotion&)>& text);
  /// A save-file dialog in the export directory, `suffix` added when the name has none.
  QString askSavePath(const QString& title, const QString& fileName, const QString& filter,
                      const char* suffix);
  bool hasExportablePlan() const;
  QDockWidget* addDock(const QString& title, const QString& name, QWidget* widget,
                       Qt::DockWidgetArea area, bool scroll);

  widgets::MissionDocument* doc_ = nullptr;
  widgets::SceneView* view_ = nullptr;
  widgets::ObjectList* objects_ = nullptr;
  widgets::ObjectInspector* inspector_ = nullptr;
  widgets::VehiclePanel* vehicle_ = nullptr;
  widgets::EnvironmentPanel* environment_ = nullptr;
  widgets::PlannerPanel* plannerPanel_ = nullptr;
  widgets::ConvergenceChart* convergence_ = nullptr;
  widgets::ResultsPanel* results_ = nullptr;
  widgets::PlaybackBar* playback_ = nullptr;
  widgets::PlannerRunner* runner_ = nullptr;
  Autosave* autosave_ = nullptr;
  std::shared_ptr<const widgets::PlanResult> result_;

  QMenu* recentMenu_ = nullptr;
  QMenu* viewMenu_ = nullptr;
  QAction* newAction_ = nullptr;
  QAction* openAction_ = nullptr;
  QAction* saveAction_ = nullptr;
  QAction* saveAsAction_ = nullptr;
  QAction* importMeshAction_ = nullptr;
  QAction* exportPlanFolderAction_ = nullptr;
  QAction* exportPlotsAction_ = nullptr;
  QAction* exportCommandsAction_ = nullptr;
  QAction* exportTrajectoryAction_ = nullptr;
  QAction* exportViewAction_ = nullptr;
  QAction* exportWindowAction_ = nullptr;
  QAction* quitAction_ = nullptr;
  QAction* undoAction_ = nullptr;
  QAction* redoAction_ = nullptr;
  QAction* addBoxAction_ = nullptr;
  QAction* addSphereAction_ = nullptr;
  QAction* deleteAction_ = nullptr;
  QAction* fitAction_ = nullptr;
  QAction* topAction_ = nullptr;
  QAction* frontAction_ = nullptr;
  QAction* sideAction_ = nullptr;
  QAction* isoAction_ = nullptr;
  QAction* localDownAction_ = nullptr;
  QAction* planAction_ = nullptr;
  QAction* stopAction_ = nullptr;
  QAction* aboutAction_ = nullptr;
  QList<QAction*> exampleActions_;
  QList<QDockWidget*> docks_;
  QString lastDirectory_;
  bool discardRun_ = false;             // the running plan is of a scenario no longer open
  QLabel* meshStatus_ = nullptr;        // "Loading mesh …" in the status bar while meshes load
  QPointer<QMessageBox> meshErrorBox_;  // open while it shows meshErrors_
  QStringList meshErrors_;
  std::optional<scene::Scenario> poseCheckPending_;  // edited while a check ran
  bool poseCheckRunning_ = false;
  QStringList poseProblems_;
  struct PoseCheckChannel;
  std::shared_ptr<PoseCheckChannel> poseChannel_;  // shared with the running check
  void posesChecked(const QStringList& found);
};

}  // namespace cubeplan::app
