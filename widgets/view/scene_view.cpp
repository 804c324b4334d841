#include "widgets/view/scene_view.hpp"

#include <QFontMetrics>
#include <QKeyEvent>
#include <QMouseEvent>
#include <QOffscreenSurface>
#include <QOpenGLContext>
#include <QOpenGLFramebufferObject>
#include <QOpenGLFunctions>
#include <QPainter>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>

#include "widgets/view/scene_renderer.hpp"

namespace cubeplan::widgets {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;
constexpr double kHandlePixels = 88.0;  // arrow length of the 3-D handle on screen
constexpr double kRingRadius = 0.72;    // ring radius / arrow length
constexpr double kDownPixels = 110.0;   // length of the local "down" arrow on screen
constexpr double kPlumeHalfAngle = 12.0 * kDeg;

Eigen::Vector4f rgba(const QColor& c, double alpha = 1.0) {
  return {static_cast<float>(c.redF()), static_cast<float>(c.greenF()),
          static_cast<float>(c.blueF()), static_cast<float>(alpha)};
}

Eigen::Matrix4f modelMatrix(const Eigen::Vector3d& p, const Eigen::Matrix3d& R,
                            const Eigen::Vector3d& scale) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = R * scale.asDiagonal();
  m.block<3, 1>(0, 3) = p;
  return m.cast<float>();
}

/// 1, 2 or 5 times a power of ten, the nearest at or below x (x > 0).
double niceStep(double x) {
  if (!(x > 0.0) || !std::isfinite(x)) {
    return 1.0;
  }
  const double p = std::pow(10.0, std::floor(std::log10(x)));
  const double m = x / p;
  return (m >= 5.0 ? 5.0 : m >= 2.0 ? 2.0 : 1.0) * p;
}

double smoothstep(double a, double b, double x) {
  const double t = std::clamp((x - a) / (b - a), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

/// Parameter s of the point of the line origin + s·axis closest to the ray (unit axis).
std::optional<double> axisParameter(const Ray& ray, const Eigen::Vector3d& origin,
                                    const Eigen::Vector3d& axis) {
  const double b = ray.direction.dot(axis);
  const double den = 1.0 - b * b;
  if (den < 1e-4) {
    return std::nullopt;  // the axis points along the view ray
  }
  const Eigen::Vector3d w = origin - ray.origin;
  return (b * ray.direction.dot(w) - axis.dot(w)) / den;
}

/// A unit vector perpendicular to the unit vector a.
Eigen::Vector3d perpendicular(const Eigen::Vector3d& a) {
  const Eigen::Vector3d other =
      std::abs(a.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return a.cross(other).normalized();
}

QString formatLength(double metres) {
  return QString::number(metres, 'g', 3) + " m";
}

QString formatVector(const Eigen::Vector3d& v) {
  return QStringLiteral("(%1, %2, %3)")
      .arg(v.x(), 0, 'f', 3)
      .arg(v.y(), 0, 'f', 3)
      .arg(v.z(), 0, 'f', 3);
}

}  // namespace

SceneView::SceneView(QWidget* parent) : QOpenGLWidget(parent) {
  setFormat(defaultFormat());
  setMouseTracking(true);
  setFocusPolicy(Qt::StrongFocus);
  qRegisterMetaType<ObjectRef>("cubeplan::widgets::ObjectRef");
  qRegisterMetaType<Eigen::Vector3d>("Eigen::Vector3d");
  qRegisterMetaType<Eigen::Matrix3d>("Eigen::Matrix3d");
  cube_ = makeUnitCube();
  sphere_ = makeUnitSphere();
  cone_ = makeUnitCone();
  {
    // The arrow head: the unit cone closed by its base disc.
    auto capped = std::make_shared<MeshData>(*cone_);
    const int slices = 40;
    for (int i = 0; i < slices; ++i) {
      const double p0 = 2 * kPi * i / slices, p1 = 2 * kPi * (i + 1) / slices;
      capped->addVertex(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d::UnitZ());
      capped->addVertex(Eigen::Vector3d(std::cos(p0), std::sin(p0), 1), Eigen::Vector3d::UnitZ());
      capped->addVertex(Eigen::Vector3d(std::cos(p1), std::sin(p1), 1), Eigen::Vector3d::UnitZ());
    }
    cappedCone_ = capped;
  }
  cylinder_ = makeUnitCylinder();
  torus_ = makeTorus(0.03);
  gravityField_ = new GravityFieldBuilder(this);
  connect(gravityField_, &GravityFieldBuilder::finished, this, &SceneView::gravityFieldChanged);
  meshLoader_ = new MeshLoader(this);
  connect(meshLoader_, &MeshLoader::loaded, this, &SceneView::meshArrived);
}

SceneView::~SceneView() {
  disconnect(contextConnection_);
  releaseGl();
}

QSurfaceFormat SceneView::defaultFormat() {
  QSurfaceFormat f;
  f.setRenderableType(QSurfaceFormat::OpenGL);
  f.setVersion(3, 3);
  f.setProfile(QSurfaceFormat::CoreProfile);
  f.setDepthBufferSize(24);
  f.setStencilBufferSize(8);
  f.setSamples(4);
  return f;
}

void SceneView::releaseGl() {
  if (renderer_ && context()) {
    makeCurrent();
    renderer_.reset();
    doneCurrent();
  }
  renderer_.reset();
  if (offscreenRenderer_ && offscreenContext_ && offscreenSurface_ &&
      offscreenContext_->makeCurrent(offscreenSurface_.get())) {
    offscreenRenderer_.reset();
    offscreenContext_->doneCurrent();
  }
  offscreenRenderer_.reset();
}

// ---------------------------------------------------------------------------- scene data

void SceneView::setScenario(const scene::Scenario& scenario) {
  const bool newSource = !hasScenario_ || scenario.sourcePath != fittedSource_;
  if (dragPart_ != HandlePart::None) {
    endHandleDrag(false);
  }
  scenario_ = scenario;
  hasScenario_ = true;
  const std::vector<std::pair<int, QString>> failed = rebuildShapes();
  if (!objectExists(selection_)) {
    selection_ = {};
  }
  if (newSource) {
    fittedSource_ = scenario_.sourcePath;
    autoFit_ = true;
    // A mesh still loading is framed when it arrives (unless the user takes the camera).
    reframeOnArrival_ = !loadingObstacles_.empty();
  }
  rebuildStaticGeometry();
  if (newSource || framedPoints_.empty()) {
    framedPoints_ = fitPoints_;  // an edit of the same scenario does not reframe
  }
  // The polyhedron's field (rebuilt only when its inputs change), for the "down" arrow.
  gravityField_->request(scenario_);
  gravityFieldChanged();
  if (newSource) {
    // Files that failed before (and have not changed since) are not read again, but a
    // scenario opened with them is told.
    for (const auto& [index, message] : failed) {
      emit meshLoadFailed(index, message);
    }
  }
}

std::vector<std::pair<int, QString>> SceneView::rebuildShapes() {
  std::vector<std::pair<int, QString>> failed;
  problems_.clear();
  problemSummaries_.clear();
  obstacles_.clear();
  obstacles_.reserve(scenario_.obstacles.size());
  const std::vector<int> loadingBefore = std::move(loadingObstacles_);
  loadingObstacles_.clear();
  std::vector<std::pair<MeshCache::Key, std::uint64_t>> stillNeeded;
  for (std::size_t i = 0; i < scenario_.obstacles.size(); ++i) {
    const scene::ObstacleSpec& o = scenario_.obstacles[i];
    ObstacleShape shape;
    switch (o.shape) {
      case scene::ObstacleSpec::Shape::Box:
        shape.mesh = cube_;
        shape.scale = o.size;
        shape.localBounds = Eigen::AlignedBox3d(-0.5 * o.size, 0.5 * o.size);
        break;
      case scene::ObstacleSpec::Shape::Sphere:
        shape.mesh = sphere_;
        shape.scale = Eigen::Vector3d::Constant(o.radius);
        shape.localBounds = Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-o.radius),
                                                Eigen::Vector3d::Constant(o.radius));
        break;
      case scene::ObstacleSpec::Shape::Mesh: {
        const std::string& path = o.meshResolved.empty() ? o.mesh : o.meshResolved;
        // Only the file's size and time are looked up here; the file is read by the
        // loader's thread, and the mesh is drawn when it arrives (meshArrived).
        const MeshCache::Key key = MeshCache::keyOf(path, o.scale);
        shape.localBounds = Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
        const MeshCache::Entry* e = meshCache_.find(key);
        if (e != nullptr && e->mesh) {
          shape.mesh = e->mesh;
          shape.localBounds = e->mesh->bounds;
        } else if (e != nullptr) {
          failed.emplace_back(static_cast<int>(i),
                              QStringLiteral("obstacles[%1].mesh: %2").arg(i).arg(e->error));
          problems_ << failed.back().second + QStringLiteral(" (not drawn)");
          // On screen: the file name and the problem (the path is in problems()).
          QString problem = e->error;
          const QString prefix = QString::fromStdString(path) + QStringLiteral(": ");
          if (problem.startsWith(prefix)) {
            problem = problem.mid(prefix.size());
          }
          problemSummaries_ << QStringLiteral("obstacles[%1] not drawn: %2: %3")
                                   .arg(i)
                                   .arg(QString::fromStdString(
                                       std::filesystem::path(path).filename().string()))
                                   .arg(problem);
        } else {
          loadingObstacles_.push_back(static_cast<int>(i));
          const auto running = std::find_if(meshLoads_.begin(), meshLoads_.end(),
                                            [&key](const auto& l) { return l.first == key; });
          if (running != meshLoads_.end()) {
            stillNeeded.push_back(*running);
            meshLoads_.erase(running);
          } else if (std::none_of(stillNeeded.begin(), stillNeeded.end(),
                                  [&key](const auto& l) { return l.first == key; })) {
            stillNeeded.emplace_back(key,
                                     meshLoader_->load(path, o.scale, MeshLoader::Form::Drawable));
          }
        }
        break;
      }
    }
    obstacles_.push_back(std::move(shape));
  }
  // Loads no obstacle waits for any more (an edited scale, a removed obstacle): their
  // results are dropped; the repository keeps the file for a later request.
  for (const auto& [key, ticket] : meshLoads_) {
    meshLoader_->cancel(ticket);
  }
  meshLoads_ = std::move(stillNeeded);
  layout_.reset();
  try {
    layout_.emplace(scenario_.vehicle.layout());
  } catch (const std::exception& e) {
    problems_ << QStringLiteral("vehicle.thrusters: %1 (thrusters not drawn)")
                     .arg(QString::fromStdString(e.what()));
    problemSummaries_ << problems_.back();
  }
  if (loadingBefore != loadingObstacles_) {
    emit meshesLoadingChanged(static_cast<int>(loadingObstacles_.size()));
  }
  return failed;
}

QStringList SceneView::loadingFiles() const {
  QStringList files;
  for (const int i : loadingObstacles_) {
    const scene::ObstacleSpec& o = scenario_.obstacles[static_cast<std::size_t>(i)];
    const QString name = QString::fromStdString(
        std::filesystem::path(o.meshResolved.empty() ? o.mesh : o.meshResolved)
            .filename()
            .string());
    if (!files.contains(name)) {
      files << name;
    }
  }
  return files;
}

void SceneView::meshArrived(const MeshLoad& load) {
  const auto it = std::find_if(meshLoads_.begin(), meshLoads_.end(),
                               [&load](const auto& l) { return l.second == load.ticket; });
  if (it == meshLoads_.end()) {
    return;
  }
  const MeshCache::Key key = it->first;
  meshLoads_.erase(it);
  MeshCache::Entry entry;
  if (load.mesh && load.drawable) {
    entry.mesh = load.drawable;
    entry.warnings = load.mesh->warnings;
  } else {
    entry.error = load.error;
  }
  meshCache_.put(key, std::move(entry));
  rebuildShapes();  // a handle drag going on goes on (it does not depend on the shapes)
  rebuildStaticGeometry();
  if (reframeOnArrival_ && autoFit_) {
    framedPoints_ = fitPoints_;  // the scenario just opened, framed with its mesh
  }
  if (loadingObstacles_.empty()) {
    reframeOnArrival_ = false;
  }
  update();
  if (!load.mesh) {
    for (std::size_t i = 0; i < scenario_.obstacles.size(); ++i) {
      const scene::ObstacleSpec& o = scenario_.obstacles[i];
      if (o.shape == scene::ObstacleSpec::Shape::Mesh &&
          MeshCache::keyOf(o.meshResolved.empty() ? o.mesh : o.meshResolved, o.scale) == key) {
        emit meshLoadFailed(static_cast<int>(i),
                            QStringLiteral("obstacles[%1].mesh: %2").arg(i).arg(load.error));
      }
    }
  }
}

void SceneView::rebuildStaticGeometry() {
  // What fitting keeps in view: every object's corners, the start and goal vehicles,
  // the planned path and the frame origin.
  fitPoints_.clear();
  fitPoints_.push_back(Eigen::Vector3d::Zero());
  if (hasScenario_) {
    // Obstacles are framed within the mission region: the box around the start, the goal
    // and the frame origin grown by twice its diagonal (at least 2 m) on every side. A
    // body much larger than the motion (a 200 m asteroid under a 5 m descent) is framed
    // by its part near the motion, so the vehicle stays visible.
    Eigen::AlignedBox3d mission(Eigen::Vector3d::Zero());
    mission.extend(scenario_.start.x);
    mission.extend(scenario_.goal.position);
    const double grow = std::max(2.0, 2.0 * mission.diagonal().norm());
    const Eigen::AlignedBox3d region(mission.min() - Eigen::Vector3d::Constant(grow),
                                     mission.max() + Eigen::Vector3d::Constant(grow));
    for (std::size_t i = 0; i < obstacles_.size(); ++i) {
      const scene::ObstacleSpec& o = scenario_.obstacles[i];
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.linear() = o.orientation.toRotationMatrix();
      pose.translation() = o.position;
      for (const Eigen::Vector3d& c : boxCorners(pose, obstacles_[i].localBounds)) {
        fitPoints_.push_back(c.cwiseMax(region.min()).cwiseMin(region.max()));
      }
    }
    const Eigen::Vector3d size = scenario_.vehicle.body.size;
    Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
    start.linear() = scenario_.start.R;
    start.translation() = scenario_.start.x;
    for (const Eigen::Vector3d& c : boxCorners(start, size)) {
      fitPoints_.push_back(c);
    }
    Eigen::Isometry3d goal = Eigen::Isometry3d::Identity();
    goal.translation() = scenario_.goal.position;
    if (scenario_.goal.orientation) {
      goal.linear() = scenario_.goal.orientation->toRotationMatrix();
      for (const Eigen::Vector3d& c : boxCorners(goal, size)) {
        fitPoints_.push_back(c);
      }
    } else {
      for (const Eigen::Vector3d& c : boxCorners(goal, Eigen::Vector3d::Constant(size.norm()))) {
        fitPoints_.push_back(c);
      }
    }
  }
  if (hasPlan_) {
    const std::size_t n = trajectory_.points.size();
    const std::size_t stride = std::max<std::size_t>(1, n / 400);
    for (std::size_t k = 0; k < n; k += stride) {
      fitPoints_.push_back(trajectory_.points[k].state.x);
    }
    fitPoints_.push_back(trajectory_.points.back().state.x);
  }

  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3d& p : fitPoints_) {
    box.extend(p);
  }
  const Eigen::Vector3d sizes = box.sizes();
  const double extent = std::max({sizes.x(), sizes.y(), sizes.z(), 0.2});
  camera_.sceneRadius = std::max(0.5 * sizes.norm(), 0.1);
  axisLength_ = niceStep(0.3 * extent);

  // Ground grid: a plane parallel to the frame's x–y plane just under the scene.
  const double horizontal = std::max({sizes.x(), sizes.y(), 0.2});
  gridStep_ = niceStep(horizontal / 10.0);
  gridZ_ = std::floor((box.min().z() - 0.25 * gridStep_) / gridStep_) * gridStep_;
  // The frame axes stand on the grid under the origin (where the x = 0 and y = 0 grid
  // lines cross), clear of whatever is at the origin itself.
  const Eigen::Vector3d axesOrigin(0.0, 0.0, gridZ_);
  for (int k = 0; k < 3; ++k) {
    fitPoints_.push_back(axesOrigin + 1.1 * axisLength_ * Eigen::Vector3d::Unit(k));
  }
  const double half = std::ceil((0.75 * horizontal + 2.0 * gridStep_) / gridStep_) * gridStep_;
  const double cx = std::round(box.center().x() / gridStep_) * gridStep_;
  const double cy = std::round(box.center().y() / gridStep_) * gridStep_;
  const int n = static_cast<int>(std::lround(half / gridStep_));
  auto grid = std::make_shared<LineData>();
  grid->reserveSegments(static_cast<std::size_t>(2 * (2 * n + 1) * 2 * n));
  auto alphaAt = [&](double x, double y, bool major) {
    const double r = std::hypot(x - cx, y - cy) / half;
    return static_cast<float>((major ? 0.55 : 0.30) * (1.0 - smoothstep(0.55, 1.0, r)));
  };
  for (int dir = 0; dir < 2; ++dir) {
    for (int i = -n; i <= n; ++i) {
      const double u = (dir == 0 ? cx : cy) + i * gridStep_;
      const long index = std::lround(u / gridStep_);
      const bool major = index % 5 == 0;
      // The lines through the origin take the colour of the axis they run along.
      const QColor colour = index == 0 ? (dir == 0 ? ScenePalette::axisY : ScenePalette::axisX)
                            : major    ? ScenePalette::gridMajor
                                       : ScenePalette::gridMinor;
      for (int j = -n; j < n; ++j) {
        const double v0 = (dir == 0 ? cy : cx) + j * gridStep_, v1 = v0 + gridStep_;
        const Eigen::Vector3d a =
            dir == 0 ? Eigen::Vector3d(u, v0, gridZ_) : Eigen::Vector3d(v0, u, gridZ_);
        const Eigen::Vector3d b =
            dir == 0 ? Eigen::Vector3d(u, v1, gridZ_) : Eigen::Vector3d(v1, u, gridZ_);
        grid->addSegment(a, b, rgba(colour, alphaAt(a.x(), a.y(), major)),
                         rgba(colour, alphaAt(b.x(), b.y(), major)), 1.0f);
      }
    }
  }
  gridLines_ = grid;
}

void SceneView::setPlan(const planner::SampledTrajectory& trajectory,
                        const planner::ThrusterLayout& layout) {
  trajectory_ = trajectory;
  planLayout_.emplace(layout);
  hasPlan_ = !trajectory_.points.empty();
  planFeasible_ = true;
  planStale_ = false;
  planColliding_.clear();
  rebuildPathLines();

  double peak = 0.0;
  const auto& thrusters = layout.thrusters();
  const Eigen::Index rows = std::min<Eigen::Index>(trajectory_.commands.rows(),
                                                   static_cast<Eigen::Index>(thrusters.size()));
  for (Eigen::Index i = 0; i < rows; ++i) {
    const double umax = thrusters[static_cast<std::size_t>(i)].maxThrust;
    if (umax > 0.0 && trajectory_.commands.cols() > 0) {
      peak = std::max(peak, trajectory_.commands.row(i).maxCoeff() / umax);
    }
  }
  plumeGain_ = peak > 1e-9 ? 1.0 / std::min(peak, 1.0) : 1.0;
  playbackTime_ = planStartTime();
  rebuildStaticGeometry();
  framedPoints_ = fitPoints_;  // a plan arriving is framed with the scene
  update();
}

void SceneView::rebuildPathLines() {
  if (!hasPlan_) {
    pathLines_.reset();
    return;
  }
  auto path = std::make_shared<LineData>();
  path->reserveSegments(trajectory_.points.size());
  const QColor base = planStale_      ? ScenePalette::stalePath
                      : planFeasible_ ? ScenePalette::path
                                      : ScenePalette::failedPath;
  auto colliding = [this](std::size_t k) {
    return k < planColliding_.size() && planColliding_[k] != 0;
  };
  for (std::size_t k = 1; k < trajectory_.points.size(); ++k) {
    const bool hit = !planFeasible_ && (colliding(k - 1) || colliding(k));
    path->addSegment(trajectory_.points[k - 1].state.x, trajectory_.points[k].state.x,
                     rgba(hit && !planStale_ ? ScenePalette::collidingPath : base),
                     hit ? 6.0f : (planStale_ ? 2.0f : 3.5f));
  }
  pathLines_ = path;
}

void SceneView::setPlanFeasibility(bool feasible, std::vector<char> colliding) {
  planFeasible_ = feasible;
  planColliding_ = std::move(colliding);
  rebuildPathLines();
  update();
}

void SceneView::setPlanStale(bool stale) {
  if (stale == planStale_) {
    return;
  }
  planStale_ = stale;
  rebuildPathLines();
  update();
}

void SceneView::setSceneProblems(const QStringList& problems) {
  if (problems != sceneProblems_) {
    sceneProblems_ = problems;
    update();
  }
}

void SceneView::clearPlan() {
  trajectory_ = {};
  planLayout_.reset();
  hasPlan_ = false;
  planFeasible_ = true;
  planStale_ = false;
  planColliding_.clear();
  pathLines_.reset();
  plumeGain_ = 1.0;
  playbackTime_ = 0.0;
  rebuildStaticGeometry();
  update();
}

double SceneView::planStartTime() const {
  return hasPlan_ ? trajectory_.points.front().t : 0.0;
}

double SceneView::planEndTime() const {
  return hasPlan_ ? trajectory_.points.back().t : 0.0;
}

void SceneView::setIteration(std::shared_ptr<const planner::IterationPaths> iteration) {
  iteration_ = std::move(iteration);
  iterationLines_.reset();
  if (iteration_) {
    const planner::IterationPaths& it = *iteration_;
    auto lines = std::make_shared<LineData>();
    std::size_t segments = static_cast<std::size_t>(std::max<Eigen::Index>(0, it.best.cols() - 1));
    for (const Eigen::Matrix3Xd& s : it.samples) {
      segments += static_cast<std::size_t>(std::max<Eigen::Index>(0, s.cols() - 1));
    }
    lines->reserveSegments(segments);
    auto flag = [](const std::vector<char>& v, std::size_t i) { return i < v.size() && v[i]; };
    // Faint samples first, then the elite over them, then the best path.
    for (int pass = 0; pass < 3; ++pass) {
      for (std::size_t i = 0; i < it.samples.size(); ++i) {
        const bool elite = flag(it.elite, i), feasible = flag(it.feasible, i);
        if (pass == 0 && !elite && !feasible) {
          lines->addPolyline(it.samples[i],
                             rgba(ScenePalette::infeasibleSample, ScenePalette::infeasibleAlpha),
                             1.0f);
        } else if (pass == 1 && !elite && feasible) {
          lines->addPolyline(it.samples[i], rgba(ScenePalette::sample, ScenePalette::sampleAlpha),
                             1.0f);
        } else if (pass == 2 && elite) {
          lines->addPolyline(it.samples[i], rgba(ScenePalette::elite, ScenePalette::eliteAlpha),
                             1.8f);
        }
      }
    }
    lines->addPolyline(it.best, rgba(ScenePalette::best), 3.5f);
    iterationLines_ = lines;
  }
  update();
}

// ---------------------------------------------------------------------------- local down

void SceneView::gravityFieldChanged() {
  downEnvironment_ = scenario_.environment;
  downEnvironment_.polyhedron = gravityField_->field();
  downCache_ = {};
  update();
}

void SceneView::setLocalDownShown(bool shown) {
  if (shown != localDownShown_) {
    localDownShown_ = shown;
    update();
  }
}

std::optional<Eigen::Vector3d> SceneView::localGravity() const {
  if (!hasScenario_) {
    return std::nullopt;
  }
  const Eigen::Vector3d x = vehiclePose().translation();
  if (!downCache_.valid || downCache_.x != x) {
    downCache_.valid = true;
    downCache_.x = x;
    downCache_.a = restAcceleration(downEnvironment_, x);
  }
  return downCache_.a;
}

QString SceneView::localDownProblem() const {
  if (!localDownShown_ || !hasScenario_ ||
      scenario_.environment.model != planner::Environment::Model::Polyhedron) {
    return {};
  }
  if (gravityField_->busy()) {
    return QStringLiteral("Local down: computing the gravity of '%1'…")
        .arg(QString::fromStdString(scenario_.environment.body));
  }
  if (!gravityField_->problem().empty()) {
    return QStringLiteral("Local down not shown: %1: %2")
        .arg(QString::fromStdString(gravityField_->problemField()),
             QString::fromStdString(gravityField_->problem()));
  }
  return {};
}

std::optional<SceneView::DownArrow> SceneView::downArrow(const OrbitCamera& cam,
                                                         QSize viewport) const {
  if (!localDownShown_) {
    return std::nullopt;
  }
  const std::optional<Eigen::Vector3d> a = localGravity();
  if (!a) {
    return std::nullopt;
  }
  const Eigen::Isometry3d pose = vehiclePose();
  const Eigen::Vector3d dir = a->normalized();
  // From where the direction leaves the vehicle's box, so that a large vehicle on screen
  // does not hide the arrow's root.
  const Eigen::Vector3d local = pose.linear().transpose() * dir;
  const Eigen::Vector3d size = scenario_.vehicle.body.size;
  double s = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (std::abs(local[k]) > 1e-12) {
      s = std::min(s, 0.5 * size[k] / std::abs(local[k]));
    }
  }
  DownArrow out;
  out.base = pose.translation() + (std::isfinite(s) ? s : 0.0) * dir;
  const double depth = std::max((out.base - cam.eye()).dot(-cam.back()), cam.nearPlane());
  out.length = kDownPixels * cam.metresPerPixel(depth, viewport.height());
  out.tip = out.base + out.length * dir;
  out.magnitude = a->norm();
  return out;
}

// ---------------------------------------------------------------------------- playback

planner::State SceneView::stateAt(double t) const {
  const auto& pts = trajectory_.points;
  if (!hasPlan_ || pts.empty()) {
    return scenario_.start;
  }
  if (!(t > pts.front().t)) {
    return pts.front().state;
  }
  if (t >= pts.back().t) {
    return pts.back().state;
  }
  const auto it =
      std::upper_bound(pts.begin(), pts.end(), t,
                       [](double v, const planner::TrajectoryPoint& p) { return v < p.t; });
  const planner::TrajectoryPoint& b = *it;
  const planner::TrajectoryPoint& a = *(it - 1);
  const double h = b.t - a.t;
  if (!(h > 0.0)) {
    return a.state;
  }
  const double s = (t - a.t) / h, s2 = s * s, s3 = s2 * s;
  planner::State out;
  out.x = (2 * s3 - 3 * s2 + 1) * a.state.x + (s3 - 2 * s2 + s) * h * a.state.v +
          (-2 * s3 + 3 * s2) * b.state.x + (s3 - s2) * h * b.state.v;
  out.v = (1 - s) * a.state.v + s * b.state.v;
  out.w = (1 - s) * a.state.w + s * b.state.w;
  const Eigen::Quaterniond qa(a.state.R), qb(b.state.R);
  out.R = qa.slerp(s, qb).normalized().toRotationMatrix();
  return out;
}

int SceneView::commandColumn(double t) const {
  const auto& pts = trajectory_.points;
  if (!hasPlan_ || trajectory_.commands.cols() == 0) {
    return -1;
  }
  const auto it =
      std::upper_bound(pts.begin(), pts.end(), t,
                       [](double v, const planner::TrajectoryPoint& p) { return v < p.t; });
  const long k = std::max<long>(0, static_cast<long>(it - pts.begin()) - 1);
  return static_cast<int>(std::min<long>(k, static_cast<long>(trajectory_.commands.cols()) - 1));
}

void SceneView::setPlaybackTime(double t) {
  if (hasPlan_ && std::isfinite(t)) {
    playbackTime_ = std::clamp(t, planStartTime(), planEndTime());
  } else if (!hasPlan_) {
    playbackTime_ = 0.0;
  }
  update();
}

Eigen::Isometry3d SceneView::vehiclePose() const {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  if (!hasPlan_) {
    pose.linear() = objectAttitude(ObjectRef::start());  // follows a drag of the start
    pose.translation() = objectPosition(ObjectRef::start());
    return pose;
  }
  const planner::State s = stateAt(playbackTime_);
  pose.linear() = s.R;
  pose.translation() = s.x;
  return pose;
}

void SceneView::setLinkVehicle(std::optional<LinkVehicle> vehicle) {
  linkVehicle_ = vehicle;
  update();
}

Eigen::Isometry3d SceneView::linkVehiclePose(const LinkVehicle& v) const {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(v.theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(v.x, v.y, scenario_.start.x.z());
  return pose;
}

void SceneView::setLinkGhostTime(std::optional<double> t) {
  linkGhostTime_ = t && std::isfinite(*t) ? t : std::nullopt;
  update();
}

std::optional<Eigen::Isometry3d> SceneView::linkGhostPose() const {
  if (!linkGhostTime_ || !hasPlan_) {
    return std::nullopt;
  }
  const planner::State s = stateAt(std::clamp(*linkGhostTime_, planStartTime(), planEndTime()));
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = s.R;
  pose.translation() = s.x;
  return pose;
}

Eigen::VectorXd SceneView::thrusterCommands() const {
  const int k = commandColumn(playbackTime_);
  if (k < 0 || !planLayout_) {
    return {};
  }
  const Eigen::Index n = std::min<Eigen::Index>(
      trajectory_.commands.rows(), static_cast<Eigen::Index>(planLayout_->thrusters().size()));
  return trajectory_.commands.col(k).head(n);
}

double SceneView::plumeFullLength() const {
  return 1.2 * scenario_.vehicle.body.size.maxCoeff();
}

// ---------------------------------------------------------------------------- objects

bool SceneView::objectExists(ObjectRef ref) const {
  switch (ref.kind) {
    case ObjectRef::None:
      return true;
    case ObjectRef::Obstacle:
      return hasScenario_ && ref.index >= 0 &&
             ref.index < static_cast<int>(scenario_.obstacles.size());
    case ObjectRef::Start:
    case ObjectRef::Goal:
      return hasScenario_;
  }
  return false;
}

Eigen::Vector3d SceneView::objectPosition(ObjectRef ref) const {
  if (ref == selection_ && dragPart_ != HandlePart::None) {
    return dragPosition_;
  }
  switch (ref.kind) {
    case ObjectRef::Obstacle:
      return scenario_.obstacles[static_cast<std::size_t>(ref.index)].position;
    case ObjectRef::Start:
      return scenario_.start.x;
    case ObjectRef::Goal:
      return scenario_.goal.position;
    case ObjectRef::None:
      break;
  }
  return Eigen::Vector3d::Zero();
}

Eigen::Matrix3d SceneView::objectAttitude(ObjectRef ref) const {
  if (ref == selection_ && dragPart_ != HandlePart::None) {
    return dragAttitude_;
  }
  switch (ref.kind) {
    case ObjectRef::Obstacle:
      return scenario_.obstacles[static_cast<std::size_t>(ref.index)]
          .orientation.toRotationMatrix();
    case ObjectRef::Start:
      return scenario_.start.R;
    case ObjectRef::Goal:
      return scenario_.goal.orientation ? scenario_.goal.orientation->toRotationMatrix()
                                        : Eigen::Matrix3d::Identity();
    case ObjectRef::None:
      break;
  }
  return Eigen::Matrix3d::Identity();
}

bool SceneView::objectRotatable(ObjectRef ref) const {
  return ref.kind == ObjectRef::Obstacle || ref.kind == ObjectRef::Start ||
         (ref.kind == ObjectRef::Goal && scenario_.goal.orientation.has_value());
}

QString SceneView::objectName(ObjectRef ref) const {
  switch (ref.kind) {
    case ObjectRef::Obstacle:
      return QString::fromStdString(scenario_.obstacles[static_cast<std::size_t>(ref.index)].name);
    case ObjectRef::Start:
      return QStringLiteral("start");
    case ObjectRef::Goal:
      return QStringLiteral("goal");
    case ObjectRef::None:
      break;
  }
  return {};
}

void SceneView::setEstimatedVehicles(std::vector<EstimatedVehicle> vehicles,
                                     std::optional<Eigen::Isometry3d> camera) {
  estimated_ = std::move(vehicles);
  estimationCamera_ = camera;
  update();
}

void SceneView::setSelection(ObjectRef ref) {
  if (!objectExists(ref)) {
    ref = {};
  }
  if (ref == selection_) {
    return;
  }
  if (dragPart_ != HandlePart::None) {
    endHandleDrag(false);
  }
  selection_ = ref;
  hover_ = HandlePart::None;
  update();
}

std::pair<ObjectRef, double> SceneView::pickRay(const Ray& ray) const {
  std::pair<ObjectRef, double> best{ObjectRef{}, std::numeric_limits<double>::infinity()};
  if (!hasScenario_) {
    return best;
  }
  auto consider = [&](ObjectRef ref, std::optional<double> s) {
    if (s && *s < best.second) {
      best = {ref, *s};
    }
  };
  for (std::size_t i = 0; i < obstacles_.size(); ++i) {
    const ObjectRef ref = ObjectRef::obstacle(static_cast<int>(i));
    const scene::ObstacleSpec& o = scenario_.obstacles[i];
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = objectAttitude(ref);
    pose.translation() = objectPosition(ref);
    switch (o.shape) {
      case scene::ObstacleSpec::Shape::Box:
        consider(ref, intersectBox(ray, pose, o.size));
        break;
      case scene::ObstacleSpec::Shape::Sphere:
        consider(ref, intersectSphere(ray, pose.translation(), o.radius));
        break;
      case scene::ObstacleSpec::Shape::Mesh:
        if (obstacles_[i].mesh) {
          consider(ref, intersectMesh(ray, pose, *obstacles_[i].mesh));
        }
        break;
    }
  }
  const Eigen::Vector3d size = scenario_.vehicle.body.size;
  for (const ObjectRef ref : {ObjectRef::start(), ObjectRef::goal()}) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = objectAttitude(ref);
    pose.translation() = objectPosition(ref);
    if (ref.kind == ObjectRef::Goal && !scenario_.goal.orientation) {
      consider(ref, intersectSphere(ray, pose.translation(), 0.5 * size.norm()));
    } else {
      consider(ref, intersectBox(ray, pose, 1.04 * size));
    }
  }
  return best;
}

ObjectRef SceneView::objectAt(QPointF position) const {
  const QSize s = size();
  const OrbitCamera cam = camera(s);
  return pickRay(cam.ray(position.x(), position.y(), s.width(), s.height())).first;
}

// ---------------------------------------------------------------------------- camera

OrbitCamera SceneView::camera(QSize size) const {
  if (!autoFit_ || size.isEmpty()) {
    return camera_;
  }
  OrbitCamera c = camera_;
  c.fit(framedPoints_.empty() ? fitPoints_ : framedPoints_,
        static_cast<double>(size.width()) / size.height());
  c.sceneRadius = camera_.sceneRadius;
  return c;
}

void SceneView::takeCamera() {
  if (autoFit_) {
    camera_ = camera(size());
    autoFit_ = false;
  }
}

void SceneView::setCamera(const OrbitCamera& camera) {
  const double radius = camera_.sceneRadius;
  camera_ = camera;
  camera_.sceneRadius = radius;
  autoFit_ = false;
  update();
}

void SceneView::fitToScene() {
  autoFit_ = true;
  framedPoints_ = fitPoints_;
  update();
}

void SceneView::setStandardView(StandardView view) {
  camera_.setStandardView(view);
  autoFit_ = true;
  framedPoints_ = fitPoints_;
  update();
}

QPointF SceneView::project(const Eigen::Vector3d& p) const {
  return project(p, size());
}

QPointF SceneView::project(const Eigen::Vector3d& p, QSize viewport) const {
  const auto q = camera(viewport).project(p, viewport.width(), viewport.height());
  if (!q) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan};
  }
  return {q->x(), q->y()};
}

// ---------------------------------------------------------------------------- 3-D handle

double SceneView::handleSize() const {
  if (selection_.isNone() || !objectExists(selection_)) {
    return 0.0;
  }
  return handleLength(camera(size()), size());
}

double SceneView::handleLength(const OrbitCamera& cam, QSize viewport) const {
  const Eigen::Vector3d p = objectPosition(selection_);
  const double depth = std::max((p - cam.eye()).dot(-cam.back()), cam.nearPlane());
  return kHandlePixels * cam.metresPerPixel(depth, viewport.height());
}

SceneView::HandlePart SceneView::handlePartAt(QPointF position) const {
  if (selection_.isNone() || !objectExists(selection_)) {
    return HandlePart::None;
  }
  const QSize s = size();
  const OrbitCamera cam = camera(s);
  const Eigen::Vector3d p = objectPosition(selection_);
  const double L = handleLength(cam, s);
  const Eigen::Vector2d m(position.x(), position.y());
  HandlePart best = HandlePart::None;
  double bestDistance = 8.0;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(k);
    const auto a = cam.project(p + 0.2 * L * e, s.width(), s.height());
    const auto b = cam.project(p + L * e, s.width(), s.height());
    if (a && b) {
      const double d = distanceToSegment(m, *a, *b) - 1.0;  // arrows win ties
      if (d < bestDistance) {
        bestDistance = d;
        best = static_cast<HandlePart>(static_cast<int>(HandlePart::MoveX) + k);
      }
    }
  }
  if (objectRotatable(selection_)) {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d e = Eigen::Vector3d::Unit(k);
      const Eigen::Vector3d u = perpendicular(e), v = e.cross(u);
      std::optional<Eigen::Vector2d> previous;
      for (int i = 0; i <= 72; ++i) {
        const double a = 2 * kPi * i / 72;
        const auto q = cam.project(p + kRingRadius * L * (std::cos(a) * u + std::sin(a) * v),
                                   s.width(), s.height());
        if (q && previous) {
          const double d = distanceToSegment(m, *previous, *q);
          if (d < bestDistance) {
            bestDistance = d;
            best = static_cast<HandlePart>(static_cast<int>(HandlePart::RotateX) + k);
          }
        }
        previous = q;
      }
    }
  }
  return best;
}

double SceneView::ringAngle(const OrbitCamera& cam, QSize viewport, QPointF position) const {
  const int k = static_cast<int>(dragPart_) - static_cast<int>(HandlePart::RotateX);
  const Eigen::Vector3d e = Eigen::Vector3d::Unit(k);
  const Eigen::Vector3d c = dragStartPosition_;
  if (dragScreenSpace_) {
    const auto q = cam.project(c, viewport.width(), viewport.height());
    const Eigen::Vector2d centre =
        q ? *q : Eigen::Vector2d(0.5 * viewport.width(), 0.5 * viewport.height());
    const double a = std::atan2(-(position.y() - centre.y()), position.x() - centre.x());
    return e.dot(cam.back()) >= 0.0 ? a : -a;
  }
  const Ray ray = cam.ray(position.x(), position.y(), viewport.width(), viewport.height());
  const double den = ray.direction.dot(e);
  const double t = std::abs(den) > 1e-9 ? (c - ray.origin).dot(e) / den : 0.0;
  const Eigen::Vector3d w = ray.at(t) - c;
  const Eigen::Vector3d u = perpendicular(e), v = e.cross(u);
  return std::atan2(w.dot(v), w.dot(u));
}

void SceneView::beginHandleDrag(HandlePart part, QPointF position) {
  const QSize s = size();
  const OrbitCamera cam = camera(s);
  dragStartPosition_ = objectPosition(selection_);
  dragStartAttitude_ = objectAttitude(selection_);
  dragPosition_ = dragStartPosition_;
  dragAttitude_ = dragStartAttitude_;
  dragMoved_ = false;
  dragAngle_ = 0.0;
  dragPart_ = part;
  const Ray ray = cam.ray(position.x(), position.y(), s.width(), s.height());
  if (part <= HandlePart::MoveZ) {
    const int k = static_cast<int>(part) - static_cast<int>(HandlePart::MoveX);
    dragParameter0_ =
        axisParameter(ray, dragStartPosition_, Eigen::Vector3d::Unit(k)).value_or(0.0);
  } else {
    const int k = static_cast<int>(part) - static_cast<int>(HandlePart::RotateX);
    // Edge-on rings are turned by the angle around their projected centre instead.
    dragScreenSpace_ = std::abs(ray.direction.dot(Eigen::Vector3d::Unit(k))) < 0.12;
    dragParameter0_ = ringAngle(cam, s, position);
    dragLastRaw_ = dragParameter0_;
  }
  update();
}

void SceneView::updateHandleDrag(QPointF position, Qt::KeyboardModifiers modifiers) {
  const QSize s = size();
  const OrbitCamera cam = camera(s);
  const bool snap = modifiers & Qt::ControlModifier;
  if (dragPart_ <= HandlePart::MoveZ) {
    const int k = static_cast<int>(dragPart_) - static_cast<int>(HandlePart::MoveX);
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(k);
    const Ray ray = cam.ray(position.x(), position.y(), s.width(), s.height());
    const auto param = axisParameter(ray, dragStartPosition_, e);
    if (!param) {
      return;
    }
    double delta = *param - dragParameter0_;
    // Keep the drag within reach: a ray nearly along the axis would throw the object far.
    const double limit = 20.0 * camera_.sceneRadius + 10.0 * cam.distance;
    delta = std::clamp(delta, -limit, limit);
    if (snap) {
      delta = std::round(delta / gridStep_) * gridStep_;
    }
    dragPosition_ = dragStartPosition_ + delta * e;
    dragMoved_ = delta != 0.0;
  } else {
    const int k = static_cast<int>(dragPart_) - static_cast<int>(HandlePart::RotateX);
    const double raw = ringAngle(cam, s, position);
    dragAngle_ += std::remainder(raw - dragLastRaw_, 2 * kPi);
    dragLastRaw_ = raw;
    double angle = dragAngle_;
    if (snap) {
      angle = std::round(angle / (15 * kDeg)) * (15 * kDeg);
    }
    dragAttitude_ =
        Eigen::AngleAxisd(angle, Eigen::Vector3d::Unit(k)).toRotationMatrix() * dragStartAttitude_;
    dragMoved_ = angle != 0.0;
  }
  update();
}

void SceneView::endHandleDrag(bool commit) {
  const HandlePart part = dragPart_;
  const bool moved = dragMoved_;
  dragPart_ = HandlePart::None;
  dragMoved_ = false;
  gesture_ = Gesture::None;
  update();
  if (!commit || !moved || part == HandlePart::None) {
    return;
  }
  if (part <= HandlePart::MoveZ) {
    emit objectMoved(selection_, dragPosition_);
  } else {
    emit objectRotated(selection_, dragAttitude_);
  }
}

// ---------------------------------------------------------------------------- input

void SceneView::mousePressEvent(QMouseEvent* event) {
  const QPointF pos = event->position();
  if (gesture_ != Gesture::None) {
    event->accept();
    return;
  }
  pressPosition_ = lastPosition_ = pos;
  gestureButton_ = event->button();
  if (event->button() == Qt::LeftButton) {
    if (event->modifiers() & Qt::ShiftModifier) {
      gesture_ = Gesture::Pan;
    } else if (const HandlePart part = handlePartAt(pos); part != HandlePart::None) {
      gesture_ = Gesture::Handle;
      beginHandleDrag(part, pos);
    } else {
      gesture_ = Gesture::Click;
    }
  } else if (event->button() == Qt::MiddleButton) {
    gesture_ = Gesture::Pan;
  }
  if (gesture_ == Gesture::Pan) {
    takeCamera();
    setCursor(Qt::ClosedHandCursor);
  }
  event->accept();
}

void SceneView::mouseMoveEvent(QMouseEvent* event) {
  const QPointF pos = event->position();
  QPointF delta = pos - lastPosition_;
  lastPosition_ = pos;
  switch (gesture_) {
    case Gesture::None: {
      const HandlePart h = handlePartAt(pos);
      if (h != hover_) {
        hover_ = h;
        if (h == HandlePart::None) {
          unsetCursor();
        } else {
          setCursor(Qt::PointingHandCursor);
        }
        update();
      }
      return;
    }
    case Gesture::Click:
      if ((pos - pressPosition_).manhattanLength() <= 3.0) {
        return;
      }
      gesture_ = Gesture::Orbit;
      takeCamera();
      delta = pos - pressPosition_;
      [[fallthrough]];
    case Gesture::Orbit:
      camera_.orbit(-delta.x() * 0.008, delta.y() * 0.008);
      update();
      break;
    case Gesture::Pan:
      camera_.pan(delta.x(), delta.y(), height());
      update();
      break;
    case Gesture::Handle:
      updateHandleDrag(pos, event->modifiers());
      break;
  }
  event->accept();
}

void SceneView::mouseReleaseEvent(QMouseEvent* event) {
  const Gesture g = gesture_;
  if (g == Gesture::None || event->button() != gestureButton_) {
    event->accept();  // another button than the one that started the gesture
    return;
  }
  if (g == Gesture::Handle) {
    updateHandleDrag(event->position(), event->modifiers());
    endHandleDrag(true);
  } else {
    gesture_ = Gesture::None;
    unsetCursor();
    if (g == Gesture::Click && event->button() == Qt::LeftButton) {
      const ObjectRef ref = objectAt(event->position());
      setSelection(ref);
      emit objectPicked(ref);
    }
  }
  event->accept();
}

void SceneView::wheelEvent(QWheelEvent* event) {
  const double steps = event->angleDelta().y() / 120.0;
  if (steps == 0.0) {
    event->ignore();
    return;
  }
  takeCamera();
  const QPointF pos = event->position();
  const Ray ray = camera_.ray(pos.x(), pos.y(), width(), height());
  Eigen::Vector3d anchor;
  if (const auto hit = pickRay(ray); !hit.first.isNone()) {
    anchor = ray.at(hit.second);
  } else {
    // The point under the cursor in the plane through the target facing the camera.
    const double den = ray.direction.dot(-camera_.back());
    const double t =
        den > 1e-6 ? (camera_.target - ray.origin).dot(-camera_.back()) / den : camera_.distance;
    anchor = ray.at(t);
  }
  camera_.zoom(std::pow(0.85, steps), anchor);
  update();
  event->accept();
}

void SceneView::keyPressEvent(QKeyEvent* event) {
  if (event->key() == Qt::Key_Escape && gesture_ == Gesture::Handle) {
    endHandleDrag(false);
    event->accept();
    return;
  }
  QOpenGLWidget::keyPressEvent(event);
}

void SceneView::leaveEvent(QEvent* event) {
  if (hover_ != HandlePart::None && gesture_ == Gesture::None) {
    hover_ = HandlePart::None;
    update();
  }
  QOpenGLWidget::leaveEvent(event);
}

// ---------------------------------------------------------------------------- drawing

DrawList SceneView::buildDrawList(QSize viewport) const {
  DrawList d;
  const OrbitCamera cam = camera(viewport);
  const double aspect = static_cast<double>(viewport.width()) / std::max(1, viewport.height());
  d.view = cam.view().cast<float>();
  d.projection = cam.projection(aspect).cast<float>();
  d.eye = cam.eye().cast<float>();
  d.keyLight = Eigen::Vector3d(0.35, -0.55, 0.76).normalized().cast<float>();
  d.backgroundTop = rgba(ScenePalette::backgroundTop);
  d.backgroundBottom = rgba(ScenePalette::backgroundBottom);
  if (!hasScenario_) {
    return d;
  }
  auto lines = std::make_shared<LineData>();  // this frame's small line sets
  auto mesh = [](std::vector<MeshDraw>& list, const std::shared_ptr<const MeshData>& m,
                 const Eigen::Matrix4f& model, const Eigen::Vector4f& colour, Shading shading,
                 bool cull = false) {
    list.push_back(MeshDraw{m, model, colour, shading, cull});
  };
  auto arrow = [&](std::vector<MeshDraw>& list, const Eigen::Vector3d& origin,
                   const Eigen::Vector3d& dir, double length, double radius,
                   const Eigen::Vector4f& colour) {
    const double head = std::min(0.25 * length, 5.0 * radius);
    const double headRadius = 2.4 * radius;
    mesh(list, cylinder_,
         modelMatrix(origin, rotationFromZ(dir), Eigen::Vector3d(radius, radius, length - head)),
         colour, Shading::Lit);
    mesh(list, cappedCone_,
         modelMatrix(origin + length * dir, rotationFromZ(-dir),
                     Eigen::Vector3d(headRadius, headRadius, head)),
         colour, Shading::Lit);
  };
  const Eigen::Vector4f axisColour[3] = {rgba(ScenePalette::axisX), rgba(ScenePalette::axisY),
                                         rgba(ScenePalette::axisZ)};

  d.translucentLines.push_back(gridLines_);

  // Frame axes on the grid under the origin.
  for (int k = 0; k < 3; ++k) {
    arrow(d.opaque, Eigen::Vector3d(0, 0, gridZ_), Eigen::Vector3d::Unit(k), axisLength_,
          0.016 * axisLength_, axisColour[k]);
  }

  // Obstacles.
  for (std::size_t i = 0; i < obstacles_.size(); ++i) {
    if (!obstacles_[i].mesh) {
      continue;
    }
    const ObjectRef ref = ObjectRef::obstacle(static_cast<int>(i));
    const QColor c = ref == selection_ ? ScenePalette::selectedObstacle : ScenePalette::obstacle;
    mesh(d.opaque, obstacles_[i].mesh,
         modelMatrix(objectPosition(ref), objectAttitude(ref), obstacles_[i].scale), rgba(c),
         Shading::Lit);
  }

  // The vehicle at the playback time, its body axes, nozzles and plumes.
  const Eigen::Vector3d size = scenario_.vehicle.body.size;
  const double dim = size.maxCoeff();
  const Eigen::Isometry3d pose = vehiclePose();
  const Eigen::Matrix3d R = pose.linear();
  const Eigen::Vector3d x = pose.translation();
  mesh(d.opaque, cube_, modelMatrix(x, R, size), rgba(ScenePalette::vehicle), Shading::Lit);
  {
    const auto corners = boxCorners(pose, 1.002 * size);
    for (int a = 0; a < 8; ++a) {
      for (int bit = 1; bit < 8; bit <<= 1) {
        if (!(a & bit)) {
          lines->addSegment(corners[a], corners[a | bit], rgba(ScenePalette::vehicleEdge), 1.4f);
        }
      }
    }
  }
  for (int k = 0; k < 3; ++k) {
    arrow(d.opaque, x, R.col(k), 0.5 * size[k] + 0.45 * dim, 0.02 * dim, axisColour[k]);
  }
  const planner::ThrusterLayout* layout =
      hasPlan_ && planLayout_ ? &*planLayout_ : (layout_ ? &*layout_ : nullptr);
  if (layout) {
    const Eigen::VectorXd u = thrusterCommands();
    const auto& thrusters = layout->thrusters();
    for (std::size_t i = 0; i < thrusters.size(); ++i) {
      const planner::Thruster& th = thrusters[i];
      const Eigen::Vector3d p = pose * th.position;
      const Eigen::Vector3d exhaust = -(R * th.direction).normalized();
      const double nl = 0.06 * dim, nr = 0.035 * dim;
      mesh(d.opaque, cappedCone_,
           modelMatrix(p - 0.3 * nl * exhaust, rotationFromZ(exhaust), Eigen::Vector3d(nr, nr, nl)),
           rgba(ScenePalette::nozzle), Shading::Lit);
      if (static_cast<Eigen::Index>(i) < u.size() && th.maxThrust > 0.0) {
        const double fraction =
            std::clamp(u[static_cast<Eigen::Index>(i)] / th.maxThrust, 0.0, 1.0);
        const double len =
            std::min(plumeFullLength() * plumeGain_ * fraction, 1.5 * plumeFullLength());
        if (len > 1e-3 * dim) {
          const double r = len * std::tan(kPlumeHalfAngle);
          mesh(d.translucent, cone_,
               modelMatrix(p + 0.7 * nl * exhaust, rotationFromZ(exhaust),
                           Eigen::Vector3d(r, r, len)),
               rgba(ScenePalette::plume, 0.9), Shading::Plume);
        }
      }
    }
  }

  // The vehicle flown over the link (solid, link colour) and the plan's ghost at the
  // link's stream time (translucent), each with its body axes.
  if (linkVehicle_) {
    const Eigen::Isometry3d lp = linkVehiclePose(*linkVehicle_);
    mesh(d.opaque, cube_, modelMatrix(lp.translation(), lp.linear(), size),
         rgba(ScenePalette::linkVehicle), Shading::Lit);
    for (int k = 0; k < 3; ++k) {
      arrow(d.opaque, lp.translation(), lp.linear().col(k), 0.5 * size[k] + 0.45 * dim, 0.02 * dim,
            axisColour[k]);
    }
  }
  if (const auto gp = linkGhostPose()) {
    mesh(d.translucent, cube_, modelMatrix(gp->translation(), gp->linear(), 1.02 * size),
         rgba(ScenePalette::linkGhost, 0.35), Shading::Glass, true);
    for (int k = 0; k < 3; ++k) {
      lines->addSegment(gp->translation(),
                        gp->translation() + (0.5 * size[k] + 0.35 * dim) * gp->linear().col(k),
                        axisColour[k], 1.5f);
    }
  }

  // Start and goal: axis triads and translucent ghosts.
  auto triad = [&](const Eigen::Vector3d& at, const Eigen::Matrix3d& att) {
    for (int k = 0; k < 3; ++k) {
      lines->addSegment(at, at + (0.5 * size[k] + 0.35 * dim) * att.col(k), axisColour[k], 2.0f);
    }
  };
  for (const ObjectRef ref : {ObjectRef::start(), ObjectRef::goal()}) {
    const bool selected = ref == selection_;
    // Where the vehicle is at this pose (no plan, or the start or end of playback) the
    // vehicle shows it; a ghost over it would only tint it.
    const bool coincident =
        (objectPosition(ref) - x).norm() < 1e-3 * dim &&
        (ref.kind == ObjectRef::Goal && !scenario_.goal.orientation
             ? true
             : (objectAttitude(ref).transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-2);
    if (coincident && !selected) {
      if (ref.kind == ObjectRef::Start || scenario_.goal.orientation) {
        triad(objectPosition(ref), objectAttitude(ref));
      }
      continue;
    }
    const QColor base = ref.kind == ObjectRef::Start ? ScenePalette::start : ScenePalette::goal;
    const QColor c = selected ? ScenePalette::selection : base;
    const double alpha = selected ? 0.45 : ScenePalette::ghostAlpha;
    const Eigen::Vector3d p = objectPosition(ref);
    if (ref.kind == ObjectRef::Goal && !scenario_.goal.orientation) {
      const double r = 0.5 * size.norm();
      mesh(d.translucent, sphere_,
           modelMatrix(p, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Constant(r)),
           rgba(c, 0.6 * alpha), Shading::Glass, true);
      for (int k = 0; k < 3; ++k) {
        lines->addSegment(p - 0.6 * r * Eigen::Vector3d::Unit(k),
                          p + 0.6 * r * Eigen::Vector3d::Unit(k), rgba(c), 1.5f);
      }
    } else {
      const Eigen::Matrix3d att = objectAttitude(ref);
      mesh(d.translucent, cube_, modelMatrix(p, att, 1.04 * size), rgba(c, alpha), Shading::Glass,
           true);
      triad(p, att);
    }
  }

  // Pointing cones, from the vehicle.
  const double coneLength = std::clamp(0.45 * camera_.sceneRadius, 0.25, 5.0);
  auto cone = [&](const Eigen::Vector3d& axis, double beta, const QColor& colour) {
    const double cb = std::cos(beta);
    const double z = std::copysign(std::max(std::abs(cb), 0.02), cb);
    const double r = coneLength * std::sin(beta);
    mesh(d.translucent, cone_,
         modelMatrix(x, rotationFromZ(axis), Eigen::Vector3d(r, r, coneLength * z)),
         rgba(colour, ScenePalette::coneAlpha), Shading::Glass);
  };
  if (const auto& fov = scenario_.constraints.fieldOfView) {
    cone(R * fov->sensor.normalized(), fov->halfAngle, ScenePalette::fieldOfView);
    lines->addSegment(x, x + 1.1 * coneLength * fov->axis.normalized(),
                      rgba(ScenePalette::fieldOfView), 2.0f);
  }
  if (const auto& sun = scenario_.constraints.sunKeepOut) {
    cone(sun->axis.normalized(), sun->halfAngle, ScenePalette::sunKeepOut);
    lines->addSegment(x, x + 1.1 * coneLength * (R * sun->sensor).normalized(),
                      rgba(ScenePalette::sunKeepOut), 2.0f);
  }

  if (pathLines_) {
    d.opaqueLines.push_back(pathLines_);
  }
  if (iterationLines_) {
    d.translucentLines.push_back(iterationLines_);
  }

  // Vehicles estimated from a camera: LEDs, the pattern's box, body axes; the camera.
  for (const EstimatedVehicle& v : estimated_) {
    if (v.leds.empty())
      continue;
    Eigen::AlignedBox3d box;
    for (const Eigen::Vector3d& led : v.leds)
      box.extend(led);
    const double dim = std::max(box.sizes().maxCoeff(), 0.02);
    for (const Eigen::Vector3d& led : v.leds)
      mesh(d.opaque, sphere_,
           modelMatrix(v.pose * led, Eigen::Matrix3d::Identity(),
                       Eigen::Vector3d::Constant(0.06 * dim)),
           rgba(estimatedColour), Shading::Lit);
    for (int a = 0; a < 8; ++a)
      for (int bit = 1; bit < 8; bit <<= 1)
        if (!(a & bit)) {
          auto corner = [&](int c) {
            return Eigen::Vector3d((c & 1) ? box.max().x() : box.min().x(),
                                   (c & 2) ? box.max().y() : box.min().y(),
                                   (c & 4) ? box.max().z() : box.min().z());
          };
          lines->addSegment(v.pose * corner(a), v.pose * corner(a | bit), rgba(estimatedColour),
                            1.4f);
        }
    for (int k = 0; k < 3; ++k)
      lines->addSegment(v.pose.translation(),
                        v.pose.translation() + 0.9 * dim * v.pose.linear().col(k), axisColour[k],
                        2.0f);
  }
  if (estimationCamera_ && !estimated_.empty()) {
    const Eigen::Isometry3d& c = *estimationCamera_;
    const double s = 0.12;  // m, the frustum's depth
    const Eigen::Vector3d o = c.translation();
    Eigen::Vector3d corners[4];
    for (int k = 0; k < 4; ++k)
      corners[k] = c * Eigen::Vector3d(((k == 1 || k == 2) ? 0.66 : -0.66) * s,
                                       (k >= 2 ? 0.5 : -0.5) * s, s);
    for (int k = 0; k < 4; ++k) {
      lines->addSegment(o, corners[k], rgba(estimatedColour), 1.2f);
      lines->addSegment(corners[k], corners[(k + 1) % 4], rgba(estimatedColour), 1.2f);
    }
  }

  // The local "down" at the vehicle, over everything (the vehicle may be a speck beside a
  // large body, or behind it).
  if (const std::optional<DownArrow> down = downArrow(cam, viewport)) {
    const Eigen::Vector3d dir = (down->tip - down->base) / down->length;
    arrow(d.onTop, down->base, dir, down->length, 0.03 * down->length, rgba(ScenePalette::down));
  }

  // The 3-D handle on the selection, drawn over everything.
  if (!selection_.isNone() && objectExists(selection_)) {
    const Eigen::Vector3d p = objectPosition(selection_);
    const double L = handleLength(cam, viewport);
    for (int k = 0; k < 3; ++k) {
      const HandlePart move = static_cast<HandlePart>(static_cast<int>(HandlePart::MoveX) + k);
      const bool active = dragPart_ == move || (dragPart_ == HandlePart::None && hover_ == move);
      arrow(d.onTop, p, Eigen::Vector3d::Unit(k), L, 0.028 * L,
            active ? rgba(ScenePalette::handleActive) : axisColour[k]);
      if (dragPart_ == move) {
        const Eigen::Vector3d e = Eigen::Vector3d::Unit(k);
        lines->addSegment(dragStartPosition_ - 30.0 * L * e, dragStartPosition_ + 30.0 * L * e,
                          rgba(ScenePalette::handleActive, 0.7), 1.2f);
      }
    }
    mesh(d.onTop, sphere_,
         modelMatrix(p, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Constant(0.07 * L)),
         rgba(ScenePalette::text), Shading::Lit);
    if (objectRotatable(selection_)) {
      for (int k = 0; k < 3; ++k) {
        const HandlePart rot = static_cast<HandlePart>(static_cast<int>(HandlePart::RotateX) + k);
        const bool active = dragPart_ == rot || (dragPart_ == HandlePart::None && hover_ == rot);
        mesh(d.onTop, torus_,
             modelMatrix(p, rotationFromZ(Eigen::Vector3d::Unit(k)),
                         Eigen::Vector3d::Constant(kRingRadius * L)),
             active ? rgba(ScenePalette::handleActive) : axisColour[k], Shading::Lit);
      }
    }
  }
  d.opaqueLines.push_back(lines);
  return d;
}

void SceneView::initializeGL() {
  renderer_ = std::make_unique<SceneRenderer>();
  QString error;
  if (renderer_->initialize(&error)) {
    renderError_.clear();
  } else {
    renderError_ = error;
    renderer_.reset();
  }
  disconnect(contextConnection_);
  contextConnection_ = connect(context(), &QOpenGLContext::aboutToBeDestroyed, this, [this] {
    makeCurrent();
    renderer_.reset();
    doneCurrent();
  });
}

void SceneView::paintGL() {
  const QSize s = size();
  const qreal ratio = devicePixelRatioF();
  if (renderer_) {
    renderer_->render(buildDrawList(s), static_cast<int>(std::lround(s.width() * ratio)),
                      static_cast<int>(std::lround(s.height() * ratio)), static_cast<float>(ratio));
  } else if (QOpenGLContext* c = context()) {
    QOpenGLFunctions* f = c->functions();
    f->glClearColor(0.1f, 0.1f, 0.12f, 1.0f);
    f->glClear(GL_COLOR_BUFFER_BIT);
  }
  QPainter painter(this);
  paintOverlay(painter, s);
}

QImage SceneView::renderImage(QSize size) {
  if (size.isEmpty()) {
    return {};
  }
  SceneRenderer* renderer = nullptr;
  bool widgetContext = false;
  if (context() && context()->isValid()) {
    makeCurrent();
    widgetContext = true;
    renderer = renderer_.get();
  } else {
    if (!offscreenContext_) {
      offscreenContext_ = std::make_unique<QOpenGLContext>();
      offscreenContext_->setFormat(defaultFormat());
      offscreenSurface_ = std::make_unique<QOffscreenSurface>();
      offscreenSurface_->setFormat(defaultFormat());
      offscreenSurface_->create();
      if (!offscreenContext_->create() || !offscreenSurface_->isValid()) {
        renderError_ =
            QStringLiteral("no OpenGL context could be created for rendering off screen");
        offscreenContext_.reset();
        offscreenSurface_.reset();
        return {};
      }
    }
    if (!offscreenContext_->makeCurrent(offscreenSurface_.get())) {
      renderError_ = QStringLiteral("the offscreen OpenGL context could not be made current");
      return {};
    }
    if (!offscreenRenderer_ && renderError_.isEmpty()) {
      offscreenRenderer_ = std::make_unique<SceneRenderer>();
      QString error;
      if (!offscreenRenderer_->initialize(&error)) {
        renderError_ = error;
        offscreenRenderer_.reset();
      }
    }
    renderer = offscreenRenderer_.get();
  }
  QImage image;
  if (renderer) {
    QOpenGLFramebufferObjectFormat format;
    format.setAttachment(QOpenGLFramebufferObject::CombinedDepthStencil);
    format.setSamples(4);
    QOpenGLFramebufferObject fbo(size, format);
    if (fbo.isValid() && fbo.bind()) {
      renderer->render(buildDrawList(size), size.width(), size.height(), 1.0f);
      fbo.release();
      image = fbo.toImage().convertToFormat(QImage::Format_RGB32);
    } else {
      renderError_ =
          QStringLiteral("an offscreen framebuffer of %1 × %2 pixels could not be created")
              .arg(size.width())
              .arg(size.height());
    }
  }
  if (widgetContext) {
    doneCurrent();
  } else {
    offscreenContext_->doneCurrent();
  }
  if (image.isNull()) {
    return image;
  }
  QPainter painter(&image);
  paintOverlay(painter, size);
  painter.end();
  return image;
}

// ---------------------------------------------------------------------------- overlay

void SceneView::paintOverlay(QPainter& painter, QSize viewport) const {
  painter.setRenderHint(QPainter::Antialiasing);
  painter.setRenderHint(QPainter::TextAntialiasing);
  QFont font = this->font();
  font.setPointSizeF(8.5);
  painter.setFont(font);
  const QFontMetrics fm(font);
  const int lineHeight = fm.height() + 2;
  auto text = [&](QPointF at, const QString& s, const QColor& colour) {
    painter.setPen(QColor(0, 0, 0, 160));
    painter.drawText(at + QPointF(1, 1), s);
    painter.setPen(colour);
    painter.drawText(at, s);
  };

  if (!renderError_.isEmpty() && !renderer_ && !offscreenRenderer_) {
    painter.setPen(ScenePalette::warning);
    painter.drawText(QRect(QPoint(0, 0), viewport), Qt::AlignCenter | Qt::TextWordWrap,
                     QStringLiteral("The 3-D view cannot draw: %1").arg(renderError_));
    return;
  }
  if (!hasScenario_) {
    painter.setPen(ScenePalette::text);
    painter.drawText(QRect(QPoint(0, 0), viewport), Qt::AlignCenter,
                     QStringLiteral("No scenario loaded"));
    return;
  }
  const OrbitCamera cam = camera(viewport);
  auto at = [&](const Eigen::Vector3d& p) -> std::optional<QPointF> {
    const auto q = cam.project(p, viewport.width(), viewport.height());
    if (!q) {
      return std::nullopt;
    }
    return QPointF(q->x(), q->y());
  };
  const bool orbital = scenario_.environment.model == planner::Environment::Model::Hcw;

  // Frame axis names at the arrow tips.
  const QString axisNames[3] = {orbital ? QStringLiteral("x along-track") : QStringLiteral("x"),
                                orbital ? QStringLiteral("y cross-track") : QStringLiteral("y"),
                                orbital ? QStringLiteral("z radial") : QStringLiteral("z up")};
  const QColor axisColours[3] = {ScenePalette::axisX, ScenePalette::axisY, ScenePalette::axisZ};
  auto hidden = [&](const Eigen::Vector3d& p) {  // behind an obstacle, the start or the goal
    const Eigen::Vector3d e = cam.eye();
    Ray ray;
    ray.origin = e;
    ray.direction = (p - e).normalized();
    return pickRay(ray).second < (p - e).norm();
  };
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d tip =
        Eigen::Vector3d(0, 0, gridZ_) + 1.08 * axisLength_ * Eigen::Vector3d::Unit(k);
    if (const auto q = at(tip); q && !hidden(tip)) {
      text(*q + QPointF(4, -4), axisNames[k], axisColours[k]);
    }
  }
  const double dim = scenario_.vehicle.body.size.maxCoeff();
  for (const ObjectRef ref : {ObjectRef::start(), ObjectRef::goal()}) {
    if (const auto q = at(objectPosition(ref) + 0.9 * dim * Eigen::Vector3d::UnitZ())) {
      text(*q + QPointF(6, 0), objectName(ref),
           ref.kind == ObjectRef::Start ? ScenePalette::start : ScenePalette::goal);
    }
  }

  const std::optional<DownArrow> down = downArrow(cam, viewport);
  const QString downLabel =
      down ? QStringLiteral("down, %1 m/s²").arg(down->magnitude, 0, 'g', 3) : QString();
  if (down) {
    if (const auto q = at(down->tip)) {
      text(*q + QPointF(8, 4), downLabel, ScenePalette::down);
    }
  }

  // Top right: legend.
  struct Entry {
    QColor colour;
    QString label;
  };
  std::vector<Entry> entries;
  const QString frame =
      orbital
          ? QStringLiteral("Frame at the target (RSW-like): x along-track, y cross-track, z radial")
          : QStringLiteral("Frame: x, y level, z up (away from the surface)");
  entries.push_back(
      {ScenePalette::vehicle, hasPlan_ ? QStringLiteral("vehicle at t, body axes")
                                       : QStringLiteral("vehicle at the start, body axes")});
  if (linkVehicle_) {
    entries.push_back({ScenePalette::linkVehicle, QStringLiteral("vehicle over the link (STATE)")});
  }
  if (linkGhostPose()) {
    entries.push_back({ScenePalette::linkGhost, QStringLiteral("plan at the link's stream time")});
  }
  if (!scenario_.obstacles.empty()) {
    entries.push_back(
        {ScenePalette::obstacle, QStringLiteral("obstacles (%1)").arg(scenario_.obstacles.size())});
  }
  entries.push_back({ScenePalette::start, QStringLiteral("start pose")});
  entries.push_back({ScenePalette::goal, scenario_.goal.orientation
                                             ? QStringLiteral("goal pose")
                                             : QStringLiteral("goal (attitude free)")});
  if (hasPlan_) {
    if (planStale_) {
      entries.push_back(
          {ScenePalette::stalePath, QStringLiteral("path planned for an earlier scene")});
    } else if (planFeasible_) {
      entries.push_back({ScenePalette::path, QStringLiteral("planned path")});
    } else {
      entries.push_back(
          {ScenePalette::failedPath, QStringLiteral("best sample: NOT a feasible plan")});
      if (std::count(planColliding_.begin(), planColliding_.end(), 1) > 0) {
        entries.push_back(
            {ScenePalette::collidingPath, QStringLiteral("where it collides or comes too close")});
      }
    }
    if (planLayout_ && !planLayout_->thrusters().empty()) {
      entries.push_back(
          {ScenePalette::plume,
           plumeGain_ > 1.0 + 1e-9
               ? QStringLiteral("plumes ∝ command / max thrust, full = %1 % (plan peak)")
                     .arg(100.0 / plumeGain_, 0, 'g', 3)
               : QStringLiteral("plumes ∝ command / max thrust, full = max")});
    }
  }
  if (iteration_) {
    const auto& f = iteration_->feasible;
    const std::size_t feasible = static_cast<std::size_t>(std::count(f.begin(), f.end(), 1));
    if (feasible > 0) {
      entries.push_back({ScenePalette::sample, QStringLiteral("feasible samples")});
    }
    if (feasible < iteration_->samples.size()) {
      entries.push_back({ScenePalette::infeasibleSample, QStringLiteral("infeasible samples")});
    }
    entries.push_back({ScenePalette::elite, QStringLiteral("elite samples")});
    entries.push_back({ScenePalette::best, QStringLiteral("best so far")});
  }
  if (const auto& fov = scenario_.constraints.fieldOfView) {
    entries.push_back(
        {ScenePalette::fieldOfView, QStringLiteral("field of view β = %1° (line c stays inside)")
                                        .arg(fov->halfAngle / kDeg, 0, 'g', 3)});
  }
  if (const auto& sun = scenario_.constraints.sunKeepOut) {
    entries.push_back(
        {ScenePalette::sunKeepOut, QStringLiteral("sun keep-out β = %1° (sensor line stays out)")
                                       .arg(sun->halfAngle / kDeg, 0, 'g', 3)});
  }
  if (down) {
    const planner::Environment& e = scenario_.environment;
    const bool spinning =
        e.model == planner::Environment::Model::Polyhedron && e.spin.squaredNorm() > 0.0;
    entries.push_back({ScenePalette::down,
                       spinning
                           ? QStringLiteral("local down at the vehicle (gravity + centrifugal)")
                           : QStringLiteral("local down at the vehicle (gravity)")});
  }
  entries.push_back(
      {ScenePalette::gridMajor,
       QStringLiteral("grid %1 at z = %2 m").arg(formatLength(gridStep_)).arg(gridZ_, 0, 'f', 2)});

  int width = fm.horizontalAdvance(frame);
  for (const Entry& e : entries) {
    width = std::max(width, 18 + fm.horizontalAdvance(e.label));
  }
  const int rows = static_cast<int>(entries.size()) + 1;
  const QRectF panel(viewport.width() - 8 - (width + 16), 8, width + 16, rows * lineHeight + 10);
  painter.setPen(Qt::NoPen);
  painter.setBrush(QColor(16, 18, 22, 150));
  painter.drawRoundedRect(panel, 5, 5);
  double y = panel.top() + 5 + fm.ascent();
  text(QPointF(panel.left() + 8, y), frame, ScenePalette::text);
  for (const Entry& e : entries) {
    y += lineHeight;
    painter.setPen(Qt::NoPen);
    painter.setBrush(e.colour);
    painter.drawRoundedRect(QRectF(panel.left() + 8, y - fm.ascent() + 2, 11, fm.ascent() - 3), 2,
                            2);
    text(QPointF(panel.left() + 26, y), e.label, ScenePalette::text);
  }

  // Top left: scenario, problems, planning and playback state, selection.
  QStringList info;
  std::vector<QColor> infoColours;
  auto addInfo = [&](const QString& s, const QColor& c) {
    info << s;
    infoColours.push_back(c);
  };
  addInfo(QString::fromStdString(scenario_.name.empty() ? std::string("scenario") : scenario_.name),
          ScenePalette::text);
  if (const QStringList files = loadingFiles(); !files.isEmpty()) {
    addInfo(QStringLiteral("Loading mesh %1… (drawn when it arrives)").arg(files.join(", ")),
            ScenePalette::text);
  }
  for (const QString& p : problemSummaries_ + sceneProblems_) {
    addInfo(p, ScenePalette::warning);
  }
  if (const QString p = localDownProblem(); !p.isEmpty()) {
    addInfo(p, gravityField_->busy() ? ScenePalette::text : ScenePalette::warning);
  }
  if (hasPlan_ && planStale_) {
    addInfo(QStringLiteral("Plan out of date: the scene changed since it was planned (F5 "
                           "plans again)"),
            ScenePalette::warning);
  } else if (hasPlan_ && !planFeasible_) {
    addInfo(QStringLiteral("Not a feasible plan: the best sample breaks a constraint"),
            ScenePalette::warning);
  }
  if (iteration_) {
    const planner::CrossEntropyStatistics& st = iteration_->statistics;
    addInfo(QStringLiteral("CE iteration %1: %2 samples, elite %3, feasible %4 %, best cost %5")
                .arg(st.iteration + 1)
                .arg(iteration_->samples.size())
                .arg(st.eliteSize)
                .arg(100.0 * st.feasibleFraction, 0, 'f', 0)
                .arg(std::isfinite(st.bestCost) ? QString::number(st.bestCost, 'g', 4)
                                                : QStringLiteral("none feasible yet")),
            ScenePalette::text);
  }
  if (hasPlan_) {
    addInfo(QStringLiteral("t = %1 s of %2 s")
                .arg(playbackTime_, 0, 'f', 1)
                .arg(planEndTime(), 0, 'f', 1),
            ScenePalette::text);
  }
  if (!selection_.isNone()) {
    if (dragPart_ != HandlePart::None && dragPart_ <= HandlePart::MoveZ) {
      const int k = static_cast<int>(dragPart_) - static_cast<int>(HandlePart::MoveX);
      addInfo(QStringLiteral("moving %1 along %2 by %3 m to %4 (Ctrl: %5 steps, Esc: cancel)")
                  .arg(objectName(selection_))
                  .arg(QChar('x' + k))
                  .arg(dragPosition_[k] - dragStartPosition_[k], 0, 'f', 3)
                  .arg(formatVector(dragPosition_))
                  .arg(formatLength(gridStep_)),
              ScenePalette::handleActive);
    } else if (dragPart_ != HandlePart::None) {
      const int k = static_cast<int>(dragPart_) - static_cast<int>(HandlePart::RotateX);
      const Eigen::AngleAxisd delta(dragAttitude_ * dragStartAttitude_.transpose());
      const double signedAngle = delta.angle() * (delta.axis()[k] >= 0 ? 1.0 : -1.0);
      addInfo(QStringLiteral("rotating %1 about %2 by %3° (Ctrl: 15° steps, Esc: cancel)")
                  .arg(objectName(selection_))
                  .arg(QChar('x' + k))
                  .arg(signedAngle / kDeg, 0, 'f', 1),
              ScenePalette::handleActive);
    } else {
      addInfo(QStringLiteral("selected: %1 at %2")
                  .arg(objectName(selection_), formatVector(objectPosition(selection_))),
              ScenePalette::selection);
    }
  }
  // Beside the legend, or under it when the view is too narrow.
  // Under it also when a line (the iteration summary, a problem) would be cut beside it.
  double infoTop = 10;
  int infoWidth = static_cast<int>(panel.left()) - 20;
  int widest = 0;
  for (const QString& line : info) {
    widest = std::max(widest, fm.horizontalAdvance(line) + 4);
  }
  if (infoWidth < 220 || (widest > infoWidth && infoWidth < viewport.width() - 20)) {
    infoTop = panel.bottom() + 6;
    infoWidth = viewport.width() - 20;
  }
  for (int i = 0; i < info.size(); ++i) {
    QFont f = font;
    f.setBold(i == 0);
    painter.setFont(f);
    const QString line = QFontMetrics(f).elidedText(info[i], Qt::ElideRight, infoWidth);
    text(QPointF(10, infoTop + fm.ascent() + i * lineHeight), line,
         infoColours[static_cast<std::size_t>(i)]);
  }
  painter.setFont(font);

  // Names of the vehicles estimated from the camera.
  for (const EstimatedVehicle& v : estimated_)
    if (const auto q = at(v.pose.translation()))
      text(*q + QPointF(12, -10), v.name + QStringLiteral(" (camera)"), estimatedColour);

  // Bottom right: orientation of the frame axes.
  const QPointF centre(viewport.width() - 46, viewport.height() - 46);
  painter.setBrush(QColor(16, 18, 22, 150));
  painter.setPen(Qt::NoPen);
  painter.drawEllipse(centre, 40, 40);
  int order[3] = {0, 1, 2};
  std::sort(order, order + 3, [&](int a, int b) {
    return cam.back()[a] < cam.back()[b];  // farthest first
  });
  for (const int k : order) {
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(k);
    const QPointF tip = centre + 28.0 * QPointF(e.dot(cam.right()), -e.dot(cam.up()));
    painter.setPen(QPen(axisColours[k], 2.2, Qt::SolidLine, Qt::RoundCap));
    painter.drawLine(centre, tip);
    const QPointF dir = tip - centre;
    const double len = std::hypot(dir.x(), dir.y());
    const QPointF labelAt = len > 1e-6 ? centre + dir * ((len + 8.0) / len) : tip;
    text(labelAt - QPointF(3, -4), QString(QChar('x' + k)), axisColours[k]);
  }
}

}  // namespace cubeplan::widgets
