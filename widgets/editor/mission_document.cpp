#include "widgets/editor/mission_document.hpp"

#include <QDir>
#include <QFileInfo>
#include <QUndoCommand>
#include <algorithm>
#include <cmath>
#include <exception>
#include <nlohmann/json.hpp>
#include <numbers>
#include <utility>

#include "planner/errors.hpp"
#include "planner/so3.hpp"

namespace cubeplan::widgets {

namespace {

bool finite(const Eigen::Vector3d& v) {
  return v.allFinite();
}

bool positive(const Eigen::Vector3d& v) {
  return v.allFinite() && (v.array() > 0.0).all();
}

bool positive(double x) {
  return std::isfinite(x) && x > 0.0;
}

bool validCone(const scene::ConeSpec& c) {
  return finite(c.axis) && c.axis.norm() > 0.0 && finite(c.sensor) && c.sensor.norm() > 0.0 &&
         std::isfinite(c.halfAngle) && c.halfAngle > 0.0 && c.halfAngle < std::numbers::pi;
}

scene::ConeSpec normalizedCone(scene::ConeSpec c) {
  c.axis.normalize();
  c.sensor.normalize();
  return c;
}

QString obstacleKey(int index, const char* field) {
  return QStringLiteral("obstacle/%1/%2").arg(index).arg(QLatin1String(field));
}

}  // namespace

// One edit: the scenario before and after (a scenario is a few kilobytes: whole copies keep
// undo exact whatever the field), the selection before and after, and the field key and
// edit run for merging.
class MissionDocument::EditCommand : public QUndoCommand {
 public:
  EditCommand(MissionDocument* doc, const QString& text, QString key, int run,
              scene::Scenario before, scene::Scenario after, ObjectRef selectionBefore,
              ObjectRef selectionAfter)
      : QUndoCommand(text),
        doc_(doc),
        key_(std::move(key)),
        run_(run),
        before_(std::move(before)),
        after_(std::move(after)),
        selectionBefore_(selectionBefore),
        selectionAfter_(selectionAfter) {}

  int id() const override { return 1; }
  void undo() override { doc_->applyState(before_, selectionBefore_); }
  void redo() override { doc_->applyState(after_, selectionAfter_); }
  bool mergeWith(const QUndoCommand* other) override {
    const auto* o = dynamic_cast<const EditCommand*>(other);
    if (o == nullptr || key_.isEmpty() || o->key_ != key_ || o->run_ != run_) {
      return false;
    }
    after_ = o->after_;
    selectionAfter_ = o->selectionAfter_;
    return true;
  }

 private:
  MissionDocument* doc_;
  QString key_;
  int run_;
  scene::Scenario before_;
  scene::Scenario after_;
  ObjectRef selectionBefore_;
  ObjectRef selectionAfter_;
};

MissionDocument::MissionDocument(QObject* parent) : QObject(parent) {
  scenario_ = defaultScenario();
  connect(&undo_, &QUndoStack::cleanChanged, this,
          [this](bool clean) { emit modifiedChanged(!clean); });
}

MissionDocument::~MissionDocument() {
  // The commands refer to this document: drop them before the members go.
  undo_.clear();
}

QString MissionDocument::displayName() const {
  if (!filePath_.isEmpty()) {
    return QFileInfo(filePath_).fileName();
  }
  if (!scenario_.name.empty()) {
    return QString::fromStdString(scenario_.name);
  }
  return tr("untitled");
}

scene::Scenario MissionDocument::defaultScenario() {
  scene::Scenario s;
  s.name = "untitled";
  s.start.x = Eigen::Vector3d::Zero();
  s.goal.position = Eigen::Vector3d(1.0, 0.0, 0.0);
  return s;
}

void MissionDocument::replace(scene::Scenario scenario, const QString& path,
                              const QStringList& warnings) {
  undo_.clear();
  undo_.setClean();
  scenario_ = std::move(scenario);
  warnings_ = warnings;
  const bool pathChanged = filePath_ != path;
  filePath_ = path;
  const bool hadSelection = selection_.kind != ObjectRef::None;
  selection_ = ObjectRef{};
  ++run_;
  emit replaced();
  emit changed();
  if (hadSelection) {
    emit selectionChanged(selection_);
  }
  if (pathChanged) {
    emit filePathChanged(filePath_);
  }
  emit modifiedChanged(isModified());
}

void MissionDocument::newDocument() {
  replace(defaultScenario(), QString(), {});
}

namespace {

QStringList toQStringList(const std::vector<std::string>& v) {
  QStringList out;
  for (const std::string& s : v) {
    out << QString::fromStdString(s);
  }
  return out;
}

}  // namespace

void MissionDocument::open(const QString& path) {
  scene::LoadResult r;
  try {
    r = scene::loadScenario(path.toStdString());
  } catch (const scene::ScenarioError& e) {
    throw DocumentError(e.what());
  } catch (const planner::InvalidInput& e) {
    throw DocumentError(path.toStdString() + ": " + e.what());
  }
  replace(std::move(r.scenario), QFileInfo(path).absoluteFilePath(), toQStringList(r.warnings));
}

void MissionDocument::openBuiltin(const QString& name) {
  scene::LoadResult r;
  try {
    r = scene::loadBuiltinScenario(name.toStdString());
  } catch (const scene::ScenarioError& e) {
    throw DocumentError(e.what());
  }
  replace(std::move(r.scenario), QString(), toQStringList(r.warnings));
}

void MissionDocument::reset(const scene::Scenario& scenario, const QString& path, bool modified) {
  replace(scenario, path.isEmpty() ? QString() : QFileInfo(path).absoluteFilePath(), {});
  if (modified) {
    undo_.resetClean();
  }
}

QString MissionDocument::problem() const {
  const std::vector<scene::ValidationIssue> issues = scene::validate(scenario_);
  if (issues.empty()) {
    return {};
  }
  const scene::ValidationIssue& first = issues.front();
  return QString::fromStdString(first.field.empty() ? first.problem
                                                    : first.field + ": " + first.problem);
}

void MissionDocument::save() {
  if (filePath_.isEmpty()) {
    throw DocumentError("the scenario has no file yet: use Save As");
  }
  saveAs(filePath_);
}

void MissionDocument::saveAs(const QString& path) {
  const QString absolute = QFileInfo(path).absoluteFilePath();
  if (const QString p = problem(); !p.isEmpty()) {
    throw DocumentError(absolute.toStdString() +
                        ": not saved, the scenario would not load back: " + p.toStdString());
  }
  try {
    scene::saveScenario(scenario_, absolute.toStdString());
  } catch (const scene::ScenarioError& e) {
    throw DocumentError(e.what());
  } catch (const planner::InvalidInput& e) {
    throw DocumentError(absolute.toStdString() + ": " + e.what());
  }
  // Snapshots on the undo stack keep the old source path; it only names the file in
  // messages, and the current scenario carries the new one.
  scenario_.sourcePath = absolute.toStdString();
  const bool pathChanged = filePath_ != absolute;
  filePath_ = absolute;
  undo_.setClean();
  ++run_;
  if (pathChanged) {
    emit filePathChanged(filePath_);
  }
}

void MissionDocument::setSelection(ObjectRef ref) {
  if (ref.kind == ObjectRef::Obstacle && !validObstacle(ref.index)) {
    ref = ObjectRef{};
  }
  if (ref.kind != ObjectRef::Obstacle) {
    ref.index = -1;
  }
  if (ref == selection_) {
    return;
  }
  selection_ = ref;
  ++run_;
  emit selectionChanged(selection_);
}

void MissionDocument::applyState(const scene::Scenario& scenario, ObjectRef selection) {
  scenario_ = scenario;
  if (selection.kind == ObjectRef::Obstacle && !validObstacle(selection.index)) {
    selection = ObjectRef{};
  }
  const bool selectionMoved = selection != selection_;
  selection_ = selection;
  emit changed();
  if (selectionMoved) {
    emit selectionChanged(selection_);
  }
}

bool MissionDocument::edit(const QString& text, const QString& key,
                           const std::function<void(scene::Scenario&)>& change,
                           std::optional<ObjectRef> selectAfter) {
  scene::Scenario after = scenario_;
  change(after);
  undo_.push(new EditCommand(this, text, key, run_, scenario_, std::move(after), selection_,
                             selectAfter.value_or(selection_)));
  return true;
}

bool MissionDocument::validObstacle(int index) const {
  return index >= 0 && index < static_cast<int>(scenario_.obstacles.size());
}

std::string MissionDocument::uniqueName(const std::string& base, int ignore) const {
  auto used = [&](const std::string& n) {
    for (int i = 0; i < static_cast<int>(scenario_.obstacles.size()); ++i) {
      if (i != ignore && scenario_.obstacles[i].name == n) {
        return true;
      }
    }
    return false;
  };
  const std::string stem = base.empty() ? "obstacle" : base;
  if (!used(stem)) {
    return stem;
  }
  for (int k = 2;; ++k) {
    const std::string n = stem + "_" + std::to_string(k);
    if (!used(n)) {
      return n;
    }
  }
}

// ---- edits --------------------------------------------------------------------------------

bool MissionDocument::setName(const std::string& name) {
  if (name == scenario_.name) {
    return false;
  }
  return edit(tr("Rename scenario"), "name", [&](scene::Scenario& s) { s.name = name; });
}

bool MissionDocument::setDescription(const std::string& description) {
  if (description == scenario_.description) {
    return false;
  }
  return edit(tr("Edit description"), "description",
              [&](scene::Scenario& s) { s.description = description; });
}

bool MissionDocument::setObstaclePosition(int index, const Eigen::Vector3d& position) {
  if (!validObstacle(index) || !finite(position) ||
      scenario_.obstacles[index].position == position) {
    return false;
  }
  return edit(tr("Move %1").arg(QString::fromStdString(scenario_.obstacles[index].name)),
              obstacleKey(index, "position"),
              [&](scene::Scenario& s) { s.obstacles[index].position = position; });
}

bool MissionDocument::setObstacleOrientation(int index, const Eigen::Quaterniond& orientation) {
  if (!validObstacle(index) || !orientation.coeffs().allFinite() || orientation.norm() == 0.0) {
    return false;
  }
  const Eigen::Quaterniond q = orientation.normalized();
  if (scenario_.obstacles[index].orientation == q) {
    return false;
  }
  return edit(tr("Rotate %1").arg(QString::fromStdString(scenario_.obstacles[index].name)),
              obstacleKey(index, "orientation"),
              [&](scene::Scenario& s) { s.obstacles[index].orientation = q; });
}

bool MissionDocument::setObstacleSize(int index, const Eigen::Vector3d& size) {
  if (!validObstacle(index) ||
      scenario_.obstacles[index].shape != scene::ObstacleSpec::Shape::Box || !positive(size) ||
      scenario_.obstacles[index].size == size) {
    return false;
  }
  return edit(tr("Resize %1").arg(QString::fromStdString(scenario_.obstacles[index].name)),
              obstacleKey(index, "size"),
              [&](scene::Scenario& s) { s.obstacles[index].size = size; });
}

bool MissionDocument::setObstacleRadius(int index, double radius) {
  if (!validObstacle(index) ||
      scenario_.obstacles[index].shape != scene::ObstacleSpec::Shape::Sphere || !positive(radius) ||
      scenario_.obstacles[index].radius == radius) {
    return false;
  }
  return edit(tr("Resize %1").arg(QString::fromStdString(scenario_.obstacles[index].name)),
              obstacleKey(index, "radius"),
              [&](scene::Scenario& s) { s.obstacles[index].radius = radius; });
}

bool MissionDocument::setObstacleScale(int index, double scale) {
  if (!validObstacle(index) ||
      scenario_.obstacles[index].shape != scene::ObstacleSpec::Shape::Mesh || !positive(scale) ||
      scenario_.obstacles[index].scale == scale) {
    return false;
  }
  return edit(tr("Scale %1").arg(QString::fromStdString(scenario_.obstacles[index].name)),
              obstacleKey(index, "scale"),
              [&](scene::Scenario& s) { s.obstacles[index].scale = scale; });
}

bool MissionDocument::renameObstacle(int index, const std::string& name) {
  if (!validObstacle(index) || name.empty() || scenario_.obstacles[index].name == name ||
      uniqueName(name, index) != name) {
    return false;
  }
  return edit(tr("Rename %1").arg(QString::fromStdString(scenario_.obstacles[index].name)),
              QString(), [&](scene::Scenario& s) {
                if (s.environment.body == s.obstacles[index].name) {
                  s.environment.body = name;  // the polyhedron's body keeps its obstacle
                }
                s.obstacles[index].name = name;
              });
}

int MissionDocument::addObstacle(scene::ObstacleSpec obstacle) {
  using Shape = scene::ObstacleSpec::Shape;
  const bool ok =
      finite(obstacle.position) && obstacle.orientation.coeffs().allFinite() &&
      obstacle.orientation.norm() > 0.0 &&
      ((obstacle.shape == Shape::Box && positive(obstacle.size)) ||
       (obstacle.shape == Shape::Sphere && positive(obstacle.radius)) ||
       (obstacle.shape == Shape::Mesh && positive(obstacle.scale) && !obstacle.mesh.empty()));
  if (!ok) {
    return -1;
  }
  obstacle.orientation.normalize();
  obstacle.name =
      uniqueName(obstacle.name.empty() ? scene::toString(obstacle.shape) : obstacle.name);
  if (obstacle.shape == Shape::Mesh && obstacle.meshResolved.empty()) {
    obstacle.meshResolved =
        QFileInfo(QString::fromStdString(obstacle.mesh)).absoluteFilePath().toStdString();
  }
  const int index = static_cast<int>(scenario_.obstacles.size());
  const QString name = QString::fromStdString(obstacle.name);
  edit(
      tr("Add %1").arg(name), QString(),
      [&](scene::Scenario& s) { s.obstacles.push_back(obstacle); },
      ObjectRef{ObjectRef::Obstacle, index});
  return index;
}

Eigen::Vector3d MissionDocument::besideThePath(double offset) const {
  const Eigen::Vector3d a = scenario_.start.x;
  const Eigen::Vector3d b = scenario_.goal.position;
  Eigen::Vector3d d = b - a;
  // A direction perpendicular to the start–goal line (frame y for a line along x).
  Eigen::Vector3d side = Eigen::Vector3d::UnitY();
  if (d.norm() > 1e-9) {
    d.normalize();
    side = side - side.dot(d) * d;
    if (side.norm() < 1e-6) {
      side = Eigen::Vector3d::UnitZ() - d.z() * d;
    }
    side.normalize();
  }
  return 0.5 * (a + b) + offset * side;
}

int MissionDocument::addBox() {
  scene::ObstacleSpec o;
  o.name = "box";
  o.shape = scene::ObstacleSpec::Shape::Box;
  o.size = Eigen::Vector3d::Constant(0.2);
  o.position = besideThePath(0.6);
  return addObstacle(o);
}

int MissionDocument::addSphere() {
  scene::ObstacleSpec o;
  o.name = "sphere";
  o.shape = scene::ObstacleSpec::Shape::Sphere;
  o.radius = 0.15;
  o.position = besideThePath(-0.6);
  return addObstacle(o);
}

bool MissionDocument::removeObstacle(int index) {
  if (!validObstacle(index)) {
    return false;
  }
  return edit(
      tr("Delete %1").arg(QString::fromStdString(scenario_.obstacles[index].name)), QString(),
      [&](scene::Scenario& s) { s.obstacles.erase(s.obstacles.begin() + index); }, ObjectRef{});
}

bool MissionDocument::setStartPosition(const Eigen::Vector3d& position) {
  if (!finite(position) || scenario_.start.x == position) {
    return false;
  }
  return edit(tr("Move start"), "start/position",
              [&](scene::Scenario& s) { s.start.x = position; });
}

bool MissionDocument::setStartAttitude(const Eigen::Matrix3d& attitude) {
  if (!planner::so3::isRotation(attitude)) {
    return false;
  }
  const Eigen::Matrix3d R = planner::so3::orthonormalize(attitude);
  if (scenario_.start.R == R) {
    return false;
  }
  return edit(tr("Rotate start"), "start/attitude", [&](scene::Scenario& s) { s.start.R = R; });
}

bool MissionDocument::setStartVelocity(const Eigen::Vector3d& velocity) {
  if (!finite(velocity) || scenario_.start.v == velocity) {
    return false;
  }
  return edit(tr("Start velocity"), "start/velocity",
              [&](scene::Scenario& s) { s.start.v = velocity; });
}

bool MissionDocument::setStartAngularVelocity(const Eigen::Vector3d& omega) {
  if (!finite(omega) || scenario_.start.w == omega) {
    return false;
  }
  return edit(tr("Start angular velocity"), "start/omega",
              [&](scene::Scenario& s) { s.start.w = omega; });
}

bool MissionDocument::setGoalPosition(const Eigen::Vector3d& position) {
  if (!finite(position) || scenario_.goal.position == position) {
    return false;
  }
  return edit(tr("Move goal"), "goal/position",
              [&](scene::Scenario& s) { s.goal.position = position; });
}

bool MissionDocument::setGoalOrientation(const std::optional<Eigen::Quaterniond>& orientation) {
  std::optional<Eigen::Quaterniond> q;
  if (orientation) {
    if (!orientation->coeffs().allFinite() || orientation->norm() == 0.0) {
      return false;
    }
    q = orientation->normalized();
  }
  const auto& current = scenario_.goal.orientation;
  if (q == current) {
    return false;
  }
  return edit(q ? tr("Rotate goal") : tr("Free goal attitude"), "goal/orientation",
              [&](scene::Scenario& s) { s.goal.orientation = q; });
}

bool MissionDocument::setGoalVelocity(const Eigen::Vector3d& velocity) {
  if (!finite(velocity) || scenario_.goal.velocity == velocity) {
    return false;
  }
  return edit(tr("Goal velocity"), "goal/velocity",
              [&](scene::Scenario& s) { s.goal.velocity = velocity; });
}

bool MissionDocument::setGoalAngularVelocity(const Eigen::Vector3d& omega) {
  if (!finite(omega) || scenario_.goal.angularVelocity == omega) {
    return false;
  }
  return edit(tr("Goal angular velocity"), "goal/omega",
              [&](scene::Scenario& s) { s.goal.angularVelocity = omega; });
}

bool MissionDocument::setGoalPositionTolerance(double tolerance) {
  if (!positive(tolerance) || scenario_.goal.positionTolerance == tolerance) {
    return false;
  }
  return edit(tr("Goal position tolerance"), "goal/position_tolerance",
              [&](scene::Scenario& s) { s.goal.positionTolerance = tolerance; });
}

bool MissionDocument::setGoalVelocityTolerance(double tolerance) {
  if (!positive(tolerance) || scenario_.goal.velocityTolerance == tolerance) {
    return false;
  }
  return edit(tr("Goal velocity tolerance"), "goal/velocity_tolerance",
              [&](scene::Scenario& s) { s.goal.velocityTolerance = tolerance; });
}

bool MissionDocument::setThrusterPreset(const std::string& preset) {
  const auto names = scene::thrusterPresetNames();
  if (std::find(names.begin(), names.end(), preset) == names.end() ||
      scenario_.vehicle.thrusters == preset) {
    return false;
  }
  return edit(tr("Thrusters: %1").arg(QString::fromStdString(preset)), QString(),
              [&](scene::Scenario& s) { s.vehicle.thrusters = preset; });
}

bool MissionDocument::setCustomLayout(const std::vector<planner::Thruster>& thrusters,
                                      const std::optional<planner::AttitudeControl>& acs,
                                      double maxRate) {
  try {
    planner::ThrusterLayout("custom", thrusters, acs, maxRate);
  } catch (const planner::InvalidInput&) {
    return false;
  }
  return edit(tr("Custom thruster layout"), QString(), [&](scene::Scenario& s) {
    s.vehicle.thrusters = "custom";
    s.vehicle.custom = thrusters;
    s.vehicle.customAcs = acs;
    s.vehicle.customMaxRate = maxRate;
  });
}

bool MissionDocument::setMass(double mass) {
  if (!positive(mass) || scenario_.vehicle.body.mass == mass) {
    return false;
  }
  return edit(tr("Vehicle mass"), "vehicle/mass",
              [&](scene::Scenario& s) { s.vehicle.body.mass = mass; });
}

bool MissionDocument::setInertia(const Eigen::Vector3d& inertia) {
  if (!positive(inertia) || scenario_.vehicle.body.inertia == inertia) {
    return false;
  }
  planner::Vehicle v = scenario_.vehicle.body;
  v.inertia = inertia;
  try {
    v.validate();
  } catch (const planner::InvalidInput&) {
    return false;  // violates the triangle inequality
  }
  return edit(tr("Vehicle inertia"), "vehicle/inertia",
              [&](scene::Scenario& s) { s.vehicle.body.inertia = inertia; });
}

bool MissionDocument::setVehicleSize(const Eigen::Vector3d& size) {
  if (!positive(size) || scenario_.vehicle.body.size == size) {
    return false;
  }
  return edit(tr("Vehicle size"), "vehicle/size",
              [&](scene::Scenario& s) { s.vehicle.body.size = size; });
}

bool MissionDocument::setEnvironmentModel(planner::Environment::Model model) {
  if (scenario_.environment.model == model) {
    return false;
  }
  return edit(tr("Environment model"), QString(), [&](scene::Scenario& s) {
    s.environment.model = model;
    if (model != planner::Environment::Model::Polyhedron) {
      // The polyhedron's fields belong to that model alone (Environment::validate).
      s.environment.body.clear();
      s.environment.density = 0.0;
      s.environment.gm = 0.0;
      s.environment.spin.setZero();
    }
  });
}

bool MissionDocument::setOrbitRate(double rate) {
  if (!positive(rate) || scenario_.environment.orbitRate == rate) {
    return false;
  }
  return edit(tr("Orbit rate"), "environment/orbit_rate",
              [&](scene::Scenario& s) { s.environment.orbitRate = rate; });
}

bool MissionDocument::setGravity(const Eigen::Vector3d& gravity) {
  if (!finite(gravity) || scenario_.environment.gravity == gravity) {
    return false;
  }
  return edit(tr("Gravity"), "environment/gravity",
              [&](scene::Scenario& s) { s.environment.gravity = gravity; });
}

bool MissionDocument::setPolyhedron(const std::string& body, double density, double gm,
                                    const Eigen::Vector3d& spin) {
  const bool mass = (positive(density) && gm == 0.0) || (positive(gm) && density == 0.0);
  if (body.empty() || !mass || !finite(spin)) {
    return false;
  }
  const planner::Environment& e = scenario_.environment;
  const bool model = e.model != planner::Environment::Model::Polyhedron;
  const bool bodyChanged = e.body != body;
  const bool massChanged = e.density != density || e.gm != gm;
  if (!model && !bodyChanged && !massChanged && e.spin == spin) {
    return false;
  }
  // Merging key: one field per run (dragging the density is one step, the body another).
  const QString key = model         ? QString()
                      : bodyChanged ? QStringLiteral("environment/body")
                      : massChanged ? QStringLiteral("environment/mass")
                                    : QStringLiteral("environment/spin");
  return edit(model ? tr("Environment model") : tr("Polyhedron gravity"), key,
              [&](scene::Scenario& s) {
                s.environment.model = planner::Environment::Model::Polyhedron;
                s.environment.body = body;
                s.environment.density = density;
                s.environment.gm = gm;
                s.environment.spin = spin;
              });
}

bool MissionDocument::setMaxSpeed(double maxSpeed) {
  if (std::isnan(maxSpeed) || maxSpeed <= 0.0 || scenario_.constraints.maxSpeed == maxSpeed) {
    return false;
  }
  return edit(tr("Speed bound"), "constraints/max_speed",
              [&](scene::Scenario& s) { s.constraints.maxSpeed = maxSpeed; });
}

bool MissionDocument::setMaxRate(const std::optional<double>& maxRate) {
  if (maxRate && !positive(*maxRate)) {
    return false;
  }
  if (maxRate == scenario_.constraints.maxRate) {
    return false;
  }
  return edit(tr("Rate bound"), "constraints/max_rate",
              [&](scene::Scenario& s) { s.constraints.maxRate = maxRate; });
}

bool MissionDocument::setClearance(double clearance) {
  if (!std::isfinite(clearance) || clearance < 0.0 ||
      scenario_.constraints.clearance == clearance) {
    return false;
  }
  return edit(tr("Clearance"), "constraints/clearance",
              [&](scene::Scenario& s) { s.constraints.clearance = clearance; });
}

bool MissionDocument::setFieldOfView(const std::optional<scene::ConeSpec>& cone) {
  if (cone && !validCone(*cone)) {
    return false;
  }
  const std::optional<scene::ConeSpec> c =
      cone ? std::optional<scene::ConeSpec>(normalizedCone(*cone)) : std::nullopt;
  if (c == scenario_.constraints.fieldOfView) {
    return false;
  }
  return edit(tr("Field-of-view cone"), "constraints/field_of_view",
              [&](scene::Scenario& s) { s.constraints.fieldOfView = c; });
}

bool MissionDocument::setSunKeepOut(const std::optional<scene::ConeSpec>& cone) {
  if (cone && !validCone(*cone)) {
    return false;
  }
  const std::optional<scene::ConeSpec> c =
      cone ? std::optional<scene::ConeSpec>(normalizedCone(*cone)) : std::nullopt;
  if (c == scenario_.constraints.sunKeepOut) {
    return false;
  }
  return edit(tr("Sun keep-out cone"), "constraints/sun_keep_out",
              [&](scene::Scenario& s) { s.constraints.sunKeepOut = c; });
}

bool MissionDocument::setCostModel(scene::CostModel model) {
  if (scenario_.cost.model == model) {
    return false;
  }
  return edit(tr("Cost model"), QString(), [&](scene::Scenario& s) { s.cost.model = model; });
}

bool MissionDocument::setCostLambda(double lambda) {
  if (!positive(lambda) || scenario_.cost.lambda == lambda) {
    return false;
  }
  return edit(tr("Cost weight λ"), "cost/lambda",
              [&](scene::Scenario& s) { s.cost.lambda = lambda; });
}

bool MissionDocument::setPlannerSettings(const scene::PlannerSpec& planner,
                                         const scene::HorizonSpec& horizon) {
  if (planner == scenario_.planner && horizon == scenario_.horizon) {
    return false;
  }
  return edit(tr("Planner settings"), "planner", [&](scene::Scenario& s) {
    s.planner = planner;
    s.horizon = horizon;
  });
}

}  // namespace cubeplan::widgets
