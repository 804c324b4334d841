#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <QColor>
#include <QImage>
#include <QOpenGLWidget>
#include <QPointF>
#include <QSize>
#include <QString>
#include <QStringList>
#include <QSurfaceFormat>
#include <cstdint>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "planner/inversion.hpp"
#include "planner/planning.hpp"
#include "planner/thrusters.hpp"
#include "scene/scenario.hpp"
#include "widgets/view/camera.hpp"
#include "widgets/view/geometry.hpp"
#include "widgets/view/local_gravity.hpp"
#include "widgets/view/mesh_cache.hpp"
#include "widgets/view/mesh_loader.hpp"
#include "widgets/view/object_ref.hpp"
#include "widgets/view/palette.hpp"

class QOffscreenSurface;
class QOpenGLContext;
class QPainter;

namespace cubeplan::widgets {

class SceneRenderer;
struct DrawList;

/// The 3-D view of a scenario (OpenGL 3.3 core, a small shader renderer): the obstacles
/// (boxes, spheres, imported meshes) lit by a headlight and a key light, a ground grid
/// parallel to the frame's x–y plane just under the scene (its x = 0 and y = 0 lines in the
/// axis colours), the frame axes standing on it under the origin (x along-track,
/// y cross-track, z radial; named at their tips and in a legend, and shown again in a
/// corner gizmo), the vehicle box with its body axes,
/// thruster nozzles and plumes (cones along −direction, length ∝ command / max thrust),
/// the start and goal poses (axis triads and translucent ghosts; a free goal attitude is a
/// translucent sphere), the field-of-view cone (from the vehicle around R·sensor,
/// half-angle β, with the cone axis c as a line that must stay inside it) and the sun
/// keep-out cone (around the sun direction, with the sensor axis as a line that must stay
/// outside), the planned path and the vehicle at the playback time, and live
/// cross-entropy iterations (all samples faint, the elite highlighted, the best bold).
///
/// Mouse: left drag orbits, middle drag or Shift+left drag pans, the wheel zooms towards
/// the point under the cursor, a click picks (and selects) the obstacle, start or goal
/// under the cursor. The selected object carries a 3-D handle: dragging one of its arrows
/// moves the object along that frame axis, dragging one of its rings rotates it about that
/// frame axis (the goal without an attitude has no rings); Ctrl snaps (grid step, 15°),
/// Esc cancels. The view never edits the scenario: it emits objectMoved / objectRotated
/// when the drag ends and shows the old pose again until setScenario is called with the
/// edited scenario.
///
/// The camera fits the scene automatically (on the first scenario, a scenario from another
/// file, fitToScene() and setStandardView()) and keeps fitting it when the widget is
/// resized or a plan arrives, until the user orbits, pans or zooms. Edits of the same
/// scenario do not reframe it (F fits again).
class SceneView : public QOpenGLWidget {
  Q_OBJECT

 public:
  using Palette = ScenePalette;

  explicit SceneView(QWidget* parent = nullptr);
  ~SceneView() override;

  /// OpenGL 3.3 core profile, 24-bit depth, 4× multisampling: what the view asks for.
  static QSurfaceFormat defaultFormat();

  /// Draws `scenario` (copied), at once: an obstacle mesh not yet in the view's cache
  /// (keyed by path, scale and file version, so setting an edited scenario again is
  /// cheap) is read by a MeshLoader thread and drawn when it arrives; meanwhile the rest
  /// of the scene is drawn and the view says which files are loading
  /// (meshesLoadingChanged(), loadingFiles()). A mesh that cannot be imported is not
  /// drawn: meshLoadFailed is emitted when its load fails, and problems() names it
  /// (until that file changes on disk, it is not read again). The selection is kept when
  /// it still exists.
  void setScenario(const scene::Scenario& scenario);
  const scene::Scenario& scenario() const { return scenario_; }
  /// What could not be drawn, e.g. "obstacles[2].mesh: /x/y.stl: file not found".
  const QStringList& problems() const { return problems_; }
  /// Mesh obstacles of the scenario whose file is being read.
  int meshesLoading() const { return static_cast<int>(loadingObstacles_.size()); }
  /// Their file names (each once), e.g. "fels.3ds".
  QStringList loadingFiles() const;

  /// Shows a planned trajectory: its path (bold) and, at the playback time, the vehicle's
  /// pose and its thrusters' plumes from the commands (rows in `layout` actuator order).
  /// The playback time is reset to the plan's start.
  void setPlan(const planner::SampledTrajectory& trajectory, const planner::ThrusterLayout& layout);
  void clearPlan();
  bool hasPlan() const { return hasPlan_; }
  /// How the plan shown is drawn and labelled: `feasible` false (a failed or stopped
  /// run's best sample) draws it orange, its points flagged in `colliding` (one per
  /// trajectory point, as PlanResult::colliding) red and bold, and labels it "not a
  /// feasible plan"; setPlan() resets it to feasible.
  void setPlanFeasibility(bool feasible, std::vector<char> colliding = {});
  bool planFeasible() const { return planFeasible_; }
  /// A plan made for a scene that has changed since is drawn grey and labelled out of
  /// date (until setPlanStale(false), e.g. after undoing back to that scene).
  void setPlanStale(bool stale);
  bool planStale() const { return planStale_; }
  /// Problems of the scene found outside the view (e.g. "goal.position: the vehicle at
  /// the goal intersects obstacle 'ball' by 0.25 m"), listed in the warning colour at the
  /// top left until replaced.
  void setSceneProblems(const QStringList& problems);
  const QStringList& sceneProblems() const { return sceneProblems_; }
  /// The local "down" arrow (View ▸ Local Down, off by default): from the vehicle as drawn
  /// (vehiclePose(): the start pose while editing, the plan at the playback time) along
  /// localGravity(), a constant length on screen, drawn over everything, with its
  /// magnitude at the tip and in the legend. Only the constant-gravity and polyhedron
  /// models have one. The polyhedron's field is built on a worker thread when the arrow
  /// is shown (gravityField()); the view says so while it is built or when it cannot be.
  void setLocalDownShown(bool shown);
  bool localDownShown() const { return localDownShown_; }
  /// The acceleration a body at rest feels at the vehicle's drawn position
  /// (restAcceleration), m/s²: nullopt for HCW and None, and for the polyhedron while its
  /// field is not built (or cannot be). The exact field is evaluated once per position
  /// (≈ 0.3 ms for the 11 232-facet crater body), not once per paint.
  std::optional<Eigen::Vector3d> localGravity() const;
  /// Why the arrow shown is missing (the field being built, or its problem), else empty.
  QString localDownProblem() const;
  /// The polyhedron field builder behind the arrow (tests wait for its finished()).
  const GravityFieldBuilder* gravityField() const { return gravityField_; }

  /// First and last sample time of the plan (0, 0 without one), s.
  double planStartTime() const;
  double planEndTime() const;

  /// Shows one cross-entropy iteration (nullptr clears it): one vertex buffer for all
  /// samples, the elite and the best path.
  void setIteration(std::shared_ptr<const planner::IterationPaths> iteration);
  void clearIteration() { setIteration(nullptr); }
  const std::shared_ptr<const planner::IterationPaths>& iteration() const { return iteration_; }

  /// Moves the vehicle along the plan to time t (clamped to the plan): pose interpolated
  /// between samples (Hermite position, slerp attitude), commands held from the sample
  /// at or before t.
  void setPlaybackTime(double t);
  double playbackTime() const { return playbackTime_; }
  /// The pose the vehicle is drawn at: the plan at the playback time, else the start.
  Eigen::Isometry3d vehiclePose() const;
  /// The thruster commands drawn as plumes (N, one per thruster of the plan's layout;
  /// empty without a plan).
  Eigen::VectorXd thrusterCommands() const;
  /// The plume length of a thruster firing at its maximum thrust, m (plumes are scaled up
  /// when the plan never comes near the maximum: see plumeGain()).
  double plumeFullLength() const;
  /// Plume length = plumeFullLength() · plumeGain() · command / max thrust. The gain is
  /// 1 / (the plan's largest command / max thrust) so that the plan's strongest firing is
  /// drawn at full length; the legend states it.
  double plumeGain() const { return plumeGain_; }

  /// The vehicle flown over the testbed link (widgets/testbed/testbed_dock): its pose on
  /// the table plane as its STATE reports it (x, y in m, θ in rad about z; drawn at the
  /// height of the scenario's start, R = R_z(θ)), a solid box in the link colour with its
  /// body axes. nullopt hides it.
  struct LinkVehicle {
    double x = 0, y = 0, theta = 0;
  };
  void setLinkVehicle(std::optional<LinkVehicle> vehicle);
  const std::optional<LinkVehicle>& linkVehicle() const { return linkVehicle_; }
  /// The pose setLinkVehicle draws for `v` (frame coordinates).
  Eigen::Isometry3d linkVehiclePose(const LinkVehicle& v) const;
  /// The plan's ghost at the link's stream time (s on the plan's clock, clamped to the
  /// plan), drawn as a translucent box with its own legend entry beside the live vehicle;
  /// nullopt (or no plan) hides it. Independent of the playback time.
  void setLinkGhostTime(std::optional<double> t);
  std::optional<double> linkGhostTime() const { return linkGhostTime_; }
  /// The ghost's pose (the plan at linkGhostTime()); nullopt when it is hidden.
  std::optional<Eigen::Isometry3d> linkGhostPose() const;
  /// A vehicle pose estimated from a camera (Testbed ▸ Camera View), in the scene frame.
  struct EstimatedVehicle {
    QString name;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< body → scene frame
    std::vector<Eigen::Vector3d> leds;                       ///< its LED pattern, body, m
  };
  /// Draws `vehicles` (replacing those shown): each LED as a small magenta ball, the
  /// pattern's bounding box, the body axes and the name ("chaser (camera)") beside it.
  /// `camera`, when given, is the pose (camera → scene, OpenCV axes: x right, y down,
  /// z forward) of the camera that saw them, drawn as a small frustum. Empty clears.
  /// Nothing else in the view changes (no refit, the plan and selection stay).
  void setEstimatedVehicles(std::vector<EstimatedVehicle> vehicles,
                            std::optional<Eigen::Isometry3d> camera = std::nullopt);
  const std::vector<EstimatedVehicle>& estimatedVehicles() const { return estimated_; }
  /// The colour of the estimated vehicles (LEDs, box, frustum, name).
  static constexpr QColor estimatedColour{236, 72, 236};

  void setSelection(ObjectRef ref);
  ObjectRef selection() const { return selection_; }
  /// Frame length of the 3-D handle's arrows on the selection (they keep a constant size
  /// on screen; the rings have 0.72 of it as radius); 0 without a selection.
  double handleSize() const;

  void fitToScene();
  void setStandardView(StandardView view);
  /// The camera used for a viewport of `size` (logical pixels).
  OrbitCamera camera(QSize size) const;
  OrbitCamera camera() const { return camera(size()); }
  /// Replaces the camera (no automatic fitting afterwards).
  void setCamera(const OrbitCamera& camera);

  /// The scene rendered off screen into an image of `size` (4× multisampled), overlays
  /// included. Uses the widget's GL context once it exists, otherwise an internal
  /// offscreen context, so it works for a widget that was never shown. A null image when
  /// no OpenGL 3.3 context can be had (renderError() says why).
  QImage renderImage(QSize size);

  /// Pixel position of a frame point in the widget (logical pixels) or in an image of
  /// `viewport` pixels from renderImage(); NaN coordinates behind the camera.
  QPointF project(const Eigen::Vector3d& p) const;
  QPointF project(const Eigen::Vector3d& p, QSize viewport) const;
  /// The obstacle, start or goal under a widget position (the nearest along the ray).
  ObjectRef objectAt(QPointF position) const;

  const MeshCache& meshCache() const { return meshCache_; }
  /// Why nothing can be drawn (no OpenGL 3.3 core, shader errors); empty when fine.
  const QString& renderError() const { return renderError_; }

  QSize sizeHint() const override { return {900, 640}; }
  QSize minimumSizeHint() const override { return {240, 180}; }

 signals:
  /// A click picked `ref` (None: empty space); the view has selected it.
  void objectPicked(cubeplan::widgets::ObjectRef ref);
  /// End of an arrow drag of the 3-D handle: the object's new position (frame, m).
  void objectMoved(cubeplan::widgets::ObjectRef ref, Eigen::Vector3d position);
  /// End of a ring drag: the object's new attitude (its axes → frame axes).
  void objectRotated(cubeplan::widgets::ObjectRef ref, Eigen::Matrix3d attitude);
  /// An obstacle mesh could not be imported (`message` names the file and the problem):
  /// emitted when its load fails, once per file version.
  void meshLoadFailed(int obstacle, QString message);
  /// The mesh obstacles being read changed (`loading` of them now; 0: every mesh has
  /// arrived or failed).
  void meshesLoadingChanged(int loading);

 protected:
  void initializeGL() override;
  void paintGL() override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;
  void keyPressEvent(QKeyEvent* event) override;
  void leaveEvent(QEvent* event) override;

 private:
  enum class HandlePart { None, MoveX, MoveY, MoveZ, RotateX, RotateY, RotateZ };
  enum class Gesture { None, Click, Orbit, Pan, Handle };
  struct ObstacleShape {
    std::shared_ptr<const MeshData> mesh;  ///< null: not drawable
    Eigen::Vector3d scale = Eigen::Vector3d::Ones();
    Eigen::AlignedBox3d localBounds;  ///< in obstacle axes, scaled
  };

  void releaseGl();
  /// obstacles_, layout_, the problems and the mesh loads; returns the obstacles whose
  /// file failed to load before (index, message).
  std::vector<std::pair<int, QString>> rebuildShapes();
  void meshArrived(const MeshLoad& load);
  void rebuildStaticGeometry();
  std::pair<ObjectRef, double> pickRay(const Ray& ray) const;
  double ringAngle(const OrbitCamera& camera, QSize viewport, QPointF position) const;
  void takeCamera();  // leave automatic fitting, keeping the current view
  DrawList buildDrawList(QSize viewport) const;
  void paintOverlay(QPainter& painter, QSize viewport) const;
  struct DownArrow {
    Eigen::Vector3d base, tip;
    double length = 0.0;     // frame m
    double magnitude = 0.0;  // m/s²
  };
  std::optional<DownArrow> downArrow(const OrbitCamera& camera, QSize viewport) const;

  // Poses (with a live handle drag applied).
  bool objectExists(ObjectRef ref) const;
  Eigen::Vector3d objectPosition(ObjectRef ref) const;
  Eigen::Matrix3d objectAttitude(ObjectRef ref) const;
  bool objectRotatable(ObjectRef ref) const;
  QString objectName(ObjectRef ref) const;
  planner::State stateAt(double t) const;
  int commandColumn(double t) const;

  double handleLength(const OrbitCamera& camera, QSize viewport) const;
  HandlePart handlePartAt(QPointF position) const;
  void beginHandleDrag(HandlePart part, QPointF position);
  void updateHandleDrag(QPointF position, Qt::KeyboardModifiers modifiers);
  void endHandleDrag(bool commit);

  scene::Scenario scenario_;
  bool hasScenario_ = false;
  std::vector<ObstacleShape> obstacles_;
  std::optional<planner::ThrusterLayout> layout_;  // the scenario's, for the nozzles
  QStringList problems_;
  QStringList problemSummaries_;  // the same, shorter, for the overlay
  MeshCache meshCache_;
  MeshLoader* meshLoader_ = nullptr;
  std::vector<std::pair<MeshCache::Key, std::uint64_t>> meshLoads_;  // running, by key
  std::vector<int> loadingObstacles_;  // mesh obstacles waiting for their load
  bool reframeOnArrival_ = false;

  planner::SampledTrajectory trajectory_;
  std::optional<planner::ThrusterLayout> planLayout_;
  bool hasPlan_ = false;
  std::shared_ptr<const LineData> pathLines_;
  bool planFeasible_ = true;
  bool planStale_ = false;
  QStringList sceneProblems_;
  std::vector<char> planColliding_;
  void rebuildPathLines();
  double plumeGain_ = 1.0;
  double playbackTime_ = 0.0;

  std::optional<LinkVehicle> linkVehicle_;
  std::optional<double> linkGhostTime_;

  std::shared_ptr<const planner::IterationPaths> iteration_;
  std::shared_ptr<const LineData> iterationLines_;

  bool localDownShown_ = false;
  GravityFieldBuilder* gravityField_ = nullptr;
  planner::Environment downEnvironment_;  // the scenario's, with the field built
  struct DownCache {
    bool valid = false;
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    std::optional<Eigen::Vector3d> a;
  };
  mutable DownCache downCache_;
  void gravityFieldChanged();

  std::vector<EstimatedVehicle> estimated_;
  std::optional<Eigen::Isometry3d> estimationCamera_;

  std::vector<Eigen::Vector3d> fitPoints_;  // what fitting keeps in view
  // What the automatic fit frames: fitPoints_ as of the last new scenario, plan, Fit or
  // standard view (an edit does not reframe; a resize keeps framing the same points).
  std::vector<Eigen::Vector3d> framedPoints_;
  std::shared_ptr<const LineData> gridLines_;
  double gridStep_ = 0.1;
  double gridZ_ = 0.0;
  double axisLength_ = 0.3;
  std::shared_ptr<const MeshData> cube_, sphere_, cone_, cappedCone_, cylinder_, torus_;

  OrbitCamera camera_;
  bool autoFit_ = true;
  std::string fittedSource_;

  ObjectRef selection_;
  HandlePart hover_ = HandlePart::None;
  HandlePart dragPart_ = HandlePart::None;
  Eigen::Vector3d dragStartPosition_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d dragStartAttitude_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d dragPosition_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d dragAttitude_ = Eigen::Matrix3d::Identity();
  double dragParameter0_ = 0.0;  // axis parameter or angle at the press
  double dragAngle_ = 0.0;       // unwrapped rotation so far, rad
  double dragLastRaw_ = 0.0;
  bool dragMoved_ = false;
  bool dragScreenSpace_ = false;  // rotation measured around the projected centre

  Gesture gesture_ = Gesture::None;
  Qt::MouseButton gestureButton_ = Qt::NoButton;
  QPointF pressPosition_;
  QPointF lastPosition_;

  std::unique_ptr<SceneRenderer> renderer_;
  QMetaObject::Connection contextConnection_;
  QString renderError_;
  std::unique_ptr<QOpenGLContext> offscreenContext_;
  std::unique_ptr<QOffscreenSurface> offscreenSurface_;
  std::unique_ptr<SceneRenderer> offscreenRenderer_;
};

}  // namespace cubeplan::widgets
