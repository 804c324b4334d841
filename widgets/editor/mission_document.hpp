#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <QObject>
#include <QString>
#include <QStringList>
#include <QUndoStack>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "scene/scenario.hpp"
#include "widgets/view/object_ref.hpp"

namespace cubeplan::widgets {

/// A document operation (open, save, import) that failed. what() says what went wrong and
/// names the file and field; the document is unchanged.
class DocumentError : public Error {
 public:
  /// The whole message as problem(); file() and field() are empty (the message names
  /// them when it is about a file).
  explicit DocumentError(const std::string& message) : Error({}, {}, message) {}
};

/// The mission being edited: a scene::Scenario, its undo stack, the file it belongs to and
/// the selected object.
///
/// Every change of the scenario is a QUndoCommand on undoStack(): the edit functions below
/// push one and return true, or return false and change nothing when the value is the
/// current one or invalid (an unknown obstacle index, a non-finite number, a non-positive
/// size, …; the panels keep their spin boxes within the valid ranges). Consecutive edits of
/// the same field (the same function with the same object) merge into one undo step, so
/// dragging a spin box is undone at once; endEditRun() ends such a run. The document is
/// modified while the undo stack is not at its clean state.
class MissionDocument : public QObject {
  Q_OBJECT

 public:
  explicit MissionDocument(QObject* parent = nullptr);
  ~MissionDocument() override;

  const scene::Scenario& scenario() const { return scenario_; }
  QUndoStack* undoStack() { return &undo_; }
  /// Absolute path of the file the document is saved to; empty while untitled (new, or a
  /// built-in example, or a restored autosave without a file).
  QString filePath() const { return filePath_; }
  /// The file name, else the scenario name, else "untitled".
  QString displayName() const;
  bool isModified() const { return !undo_.isClean(); }
  ObjectRef selection() const { return selection_; }
  /// Warnings of the last open (unknown fields, duplicate keys).
  const QStringList& loadWarnings() const { return warnings_; }

  // ---- documents ------------------------------------------------------------------------
  /// A new scenario: the default vehicle (ACS+Z, Table 1), HCW, start at the origin, goal
  /// 1 m along x, at rest, no obstacles, the default planner settings.
  static scene::Scenario defaultScenario();
  /// Replaces the document with defaultScenario() (untitled, unmodified, empty undo stack).
  void newDocument();
  /// Loads a scenario file. Throws DocumentError with the loader's message ("<file>:
  /// <field>: <problem>") when it cannot be read; the document is then unchanged.
  void open(const QString& path);
  /// Loads resources/scenarios/<name>.json as an untitled document (Save asks for a file,
  /// so the built-in file is never overwritten). Throws DocumentError as open().
  void openBuiltin(const QString& name);
  /// Writes the scenario atomically to filePath() and marks the document clean. Throws
  /// DocumentError when untitled, when the scenario would not load back (problem()), or on
  /// an I/O error (the previous file is then untouched).
  void save();
  /// The same to `path`, which becomes filePath().
  void saveAs(const QString& path);
  /// Replaces the document with `scenario` (e.g. a restored autosave) belonging to `path`
  /// (may be empty); `modified` marks it as unsaved.
  void reset(const scene::Scenario& scenario, const QString& path, bool modified);

  /// Empty when the scenario is valid as a file (it loads back), else the first issue of
  /// scene::validate as "<field>: <problem>", saying what to change.
  QString problem() const;

  // ---- selection ------------------------------------------------------------------------
  /// Selects an object (an unknown obstacle index selects nothing). Not an undoable edit.
  void setSelection(ObjectRef ref);

  // ---- edits ----------------------------------------------------------------------------
  bool setName(const std::string& name);
  bool setDescription(const std::string& description);

  bool setObstaclePosition(int index, const Eigen::Vector3d& position);
  bool setObstacleOrientation(int index, const Eigen::Quaterniond& orientation);
  bool setObstacleSize(int index, const Eigen::Vector3d& size);  ///< box, each > 0
  bool setObstacleRadius(int index, double radius);              ///< sphere, > 0
  bool setObstacleScale(int index, double scale);                ///< mesh, > 0
  /// A non-empty name not used by another obstacle (the polyhedron's body follows it).
  bool renameObstacle(int index, const std::string& name);
  /// Appends an obstacle (its name is made unique: "box" → "box_2" …), selects it and
  /// returns its index, or −1 when the shape's size/radius/scale is not positive.
  int addObstacle(scene::ObstacleSpec obstacle);
  /// A 0.2 m box / a 0.15 m sphere beside the straight start–goal line.
  int addBox();
  int addSphere();
  bool removeObstacle(int index);

  bool setStartPosition(const Eigen::Vector3d& position);
  bool setStartAttitude(const Eigen::Matrix3d& attitude);  ///< body → frame
  bool setStartVelocity(const Eigen::Vector3d& velocity);
  bool setStartAngularVelocity(const Eigen::Vector3d& omega);  ///< body axes

  bool setGoalPosition(const Eigen::Vector3d& position);
  /// Body → frame; std::nullopt leaves the goal attitude free.
  bool setGoalOrientation(const std::optional<Eigen::Quaterniond>& orientation);
  bool setGoalVelocity(const Eigen::Vector3d& velocity);
  bool setGoalAngularVelocity(const Eigen::Vector3d& omega);
  bool setGoalPositionTolerance(double tolerance);  ///< > 0
  bool setGoalVelocityTolerance(double tolerance);  ///< > 0

  /// A preset of scene::thrusterPresetNames() ("acs+z", "acs-x", "vacco", "t10").
  bool setThrusterPreset(const std::string& preset);
  /// A custom layout (the scenario format's custom_layout); it must form a valid
  /// planner::ThrusterLayout.
  bool setCustomLayout(const std::vector<planner::Thruster>& thrusters,
                       const std::optional<planner::AttitudeControl>& acs, double maxRate);
  bool setMass(double mass);                         ///< > 0
  bool setInertia(const Eigen::Vector3d& inertia);   ///< > 0, triangle inequality
  bool setVehicleSize(const Eigen::Vector3d& size);  ///< each > 0

  bool setEnvironmentModel(planner::Environment::Model model);
  bool setOrbitRate(double rate);  ///< > 0
  bool setGravity(const Eigen::Vector3d& gravity);
  /// The polyhedron model (and the model set to it): the mesh obstacle `body` (a
  /// non-empty name; whether it names a closed mesh is the field's to say,
  /// scene::makePolyhedronGravity), exactly one of `density` (kg/m³) and `gm` (m³/s²)
  /// positive and the other 0, the body's spin in frame axes (rad/s, finite).
  bool setPolyhedron(const std::string& body, double density, double gm,
                     const Eigen::Vector3d& spin);

  bool setMaxSpeed(double maxSpeed);                      ///< > 0; +∞ removes the bound
  bool setMaxRate(const std::optional<double>& maxRate);  ///< > 0; nullopt: the layout's
  bool setClearance(double clearance);                    ///< ≥ 0
  bool setFieldOfView(const std::optional<scene::ConeSpec>& cone);
  bool setSunKeepOut(const std::optional<scene::ConeSpec>& cone);
  bool setCostModel(scene::CostModel model);
  bool setCostLambda(double lambda);  ///< > 0

  /// Replaces the planner settings and the horizon (one command).
  bool setPlannerSettings(const scene::PlannerSpec& planner, const scene::HorizonSpec& horizon);

  /// Ends the current run of merging edits: the next edit is a separate undo step.
  void endEditRun() { ++run_; }

 signals:
  /// The scenario changed (an edit, undo, redo, new, open, reset).
  void changed();
  /// The document was replaced by another scenario (new, open, reset), before changed().
  void replaced();
  void selectionChanged(cubeplan::widgets::ObjectRef ref);
  void filePathChanged(const QString& path);
  void modifiedChanged(bool modified);

 private:
  class EditCommand;
  friend class EditCommand;

  /// Pushes a command changing the scenario by `change`; `key` identifies the field for
  /// merging (empty: never merges).
  bool edit(const QString& text, const QString& key,
            const std::function<void(scene::Scenario&)>& change,
            std::optional<ObjectRef> selectAfter = std::nullopt);
  void applyState(const scene::Scenario& scenario, ObjectRef selection);
  void replace(scene::Scenario scenario, const QString& path, const QStringList& warnings);
  bool validObstacle(int index) const;
  std::string uniqueName(const std::string& base, int ignore = -1) const;
  Eigen::Vector3d besideThePath(double offset) const;

  scene::Scenario scenario_;
  QUndoStack undo_;
  QString filePath_;
  ObjectRef selection_;
  QStringList warnings_;
  int run_ = 0;
};

}  // namespace cubeplan::widgets
