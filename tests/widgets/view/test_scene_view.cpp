// The 3-D scene view as a user sees it: renders of the reference scenario with a plan and
// a live CE iteration (pixels of each object's colour where it projects), picking by
// click, fitting, standard views, playback, the 3-D handle and broken meshes; the local
// "down" arrow's direction (computed, not read from pixels).

#include <QApplication>
#include <QDir>
#include <QElapsedTimer>
#include <QMouseEvent>
#include <QSignalSpy>
#include <QtTest>
#include <cmath>
#include <future>
#include <numbers>
#include <random>

#include "../held_importer.hpp"
#include "planner/planning.hpp"
#include "scene/mesh_repository.hpp"
#include "scene/problem.hpp"
#include "scene/scenario.hpp"
#include "widgets/view/local_gravity.hpp"
#include "widgets/view/mesh_loader.hpp"
#include "widgets/view/scene_view.hpp"

using cubeplan::widgets::ObjectRef;
using cubeplan::widgets::ScenePalette;
using cubeplan::widgets::SceneView;
using cubeplan::widgets::StandardView;
namespace planner = cubeplan::planner;
namespace scene = cubeplan::scene;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

/// A pixel shows `colour` (lit or not): its chromaticity r:g:b matches within `tolerance`
/// and it is not too dark to tell.
bool matches(QRgb pixel, const QColor& colour, double tolerance = 0.045) {
  const double r = qRed(pixel), g = qGreen(pixel), b = qBlue(pixel);
  const double s = r + g + b;
  if (s < 90.0) {
    return false;
  }
  const double cs = colour.red() + colour.green() + colour.blue();
  return std::abs(r / s - colour.red() / cs) < tolerance &&
         std::abs(g / s - colour.green() / cs) < tolerance &&
         std::abs(b / s - colour.blue() / cs) < tolerance;
}

/// Pixels of `colour` in the (2 radius + 1)² window around `centre`.
int countNear(const QImage& image, QPointF centre, int radius, const QColor& colour) {
  int n = 0;
  const int cx = static_cast<int>(std::lround(centre.x()));
  const int cy = static_cast<int>(std::lround(centre.y()));
  for (int y = cy - radius; y <= cy + radius; ++y) {
    for (int x = cx - radius; x <= cx + radius; ++x) {
      if (image.rect().contains(x, y) && matches(image.pixel(x, y), colour)) {
        ++n;
      }
    }
  }
  return n;
}

int countAll(const QImage& image, const QColor& colour) {
  int n = 0;
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) {
      n += matches(image.pixel(x, y), colour) ? 1 : 0;
    }
  }
  return n;
}

QString savePng(const QImage& image, const QString& name) {
  const QString path = QDir(QDir::tempPath()).filePath(name);
  if (!image.save(path)) {
    qWarning("could not write %s", qPrintable(path));
  }
  return path;
}

scene::Scenario reference() {
  return scene::loadBuiltinScenario("reconfiguration-acsz").scenario;
}

struct QuickPlan {
  planner::Plan plan;
  std::shared_ptr<const planner::IterationPaths> lastIteration;
  planner::ThrusterLayout layout = planner::ThrusterLayout::acsPlusZ();
};

/// The reference scenario planned with few samples (N = 60, 2 iterations).
const QuickPlan& quickPlan() {
  static const QuickPlan result = [] {
    QuickPlan q;
    const scene::Scenario s = reference();
    scene::ScenarioProblem sp = scene::makePlanningProblem(s);
    sp.problem.optimizer.samples = 60;
    sp.problem.optimizer.maxIterations = 2;
    sp.problem.optimizer.minElite = 3;
    // The drawing checks need this short plan's path in front of the servicer from the
    // default camera (the vehicle visible at 35 % of the playback, a clear point beside
    // the path): seed 2 routes it so. A change to the optimizer that moves the route of
    // 2 iterations of 60 samples may need another seed (now seeds 1, 5 and 6 leave no
    // clear point beside the path; 2–4 and 7–12 pass).
    sp.problem.optimizer.seed = 2;
    const planner::PlanningProblem& problem = sp.problem;
    q.plan = planner::plan(problem, [&](const planner::CrossEntropyIteration& it) {
      q.lastIteration =
          std::make_shared<planner::IterationPaths>(planner::iterationPaths(problem, it));
    });
    q.layout = s.vehicle.layout();
    return q;
  }();
  return result;
}

/// Every point fitting must keep in view: obstacle box corners, the start and goal
/// vehicle corners and the planned path.
std::vector<Eigen::Vector3d> objectPoints(const scene::Scenario& s,
                                          const planner::SampledTrajectory* path) {
  std::vector<Eigen::Vector3d> pts;
  auto box = [&](const Eigen::Vector3d& p, const Eigen::Matrix3d& R, const Eigen::Vector3d& size) {
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector3d c((i & 1) ? 0.5 : -0.5, (i & 2) ? 0.5 : -0.5, (i & 4) ? 0.5 : -0.5);
      pts.push_back(p + R * c.cwiseProduct(size));
    }
  };
  for (const scene::ObstacleSpec& o : s.obstacles) {
    box(o.position, o.orientation.toRotationMatrix(), o.size);
  }
  box(s.start.x, s.start.R, s.vehicle.body.size);
  box(s.goal.position, Eigen::Matrix3d::Identity(), s.vehicle.body.size);
  if (path) {
    for (const planner::TrajectoryPoint& p : path->points) {
      pts.push_back(p.state.x);
    }
  }
  return pts;
}

// Meshes are read by a loader thread and drawn when they arrive: the tests that look at
// them wait for the view to have them (at most a minute on a loaded machine).
bool waitForMeshes(const SceneView& view) {
  return QTest::qWaitFor([&view] { return view.meshesLoading() == 0; }, 60000);
}

using cubeplan::testing::HeldImporter;

// The rock of the cache test: fels.3ds 35 cm across, beside the servicer.
scene::ObstacleSpec rockObstacle() {
  scene::ObstacleSpec rock;
  rock.name = "rock";
  rock.shape = scene::ObstacleSpec::Shape::Mesh;
  rock.mesh = rock.meshResolved = CUBEPLAN_TEST_DATA "/fels.3ds";
  const scene::MeshImport probe = scene::importMesh(rock.meshResolved, 1.0);
  rock.scale = 0.35 / probe.bounds.sizes().maxCoeff();
  rock.position = Eigen::Vector3d(0.5, -0.75, 0.2) - rock.scale * probe.bounds.center();
  return rock;
}

void sendMouse(QWidget* w, QEvent::Type type, QPointF pos, Qt::MouseButton button,
               Qt::MouseButtons buttons, Qt::KeyboardModifiers modifiers = Qt::NoModifier) {
  QMouseEvent e(type, pos, w->mapToGlobal(pos), button, buttons, modifiers);
  QApplication::sendEvent(w, &e);
}

void click(QWidget* w, QPointF pos) {
  sendMouse(w, QEvent::MouseButtonPress, pos, Qt::LeftButton, Qt::LeftButton);
  sendMouse(w, QEvent::MouseButtonRelease, pos, Qt::LeftButton, Qt::NoButton);
}

/// Drags with the left button from a to b in a few steps.
void drag(QWidget* w, QPointF a, QPointF b, bool release = true) {
  sendMouse(w, QEvent::MouseButtonPress, a, Qt::LeftButton, Qt::LeftButton);
  for (int i = 1; i <= 8; ++i) {
    sendMouse(w, QEvent::MouseMove, a + (b - a) * (i / 8.0), Qt::NoButton, Qt::LeftButton);
  }
  if (release) {
    sendMouse(w, QEvent::MouseButtonRelease, b, Qt::LeftButton, Qt::NoButton);
  }
}

}  // namespace

class TestSceneView : public QObject {
  Q_OBJECT

 private slots:
  void initTestCase() {
    const QuickPlan& q = quickPlan();
    QVERIFY2(!q.plan.trajectory.points.empty(), "the quick plan has a trajectory");
    QVERIFY(q.lastIteration);
  }

  void rendersVehicleObstaclesAndPath() {
    SceneView view;
    view.resize(960, 640);
    const scene::Scenario s = reference();
    view.setScenario(s);
    QVERIFY(waitForMeshes(view));
    const QuickPlan& q = quickPlan();
    view.setPlan(q.plan.trajectory, q.layout);
    view.setPlaybackTime(0.35 * view.planEndTime());
    const QImage image = view.renderImage(view.size());
    QVERIFY(!image.isNull());
    QCOMPARE(image.size(), QSize(960, 640));
    savePng(image, "cubeplan-view-reference.png");

    // The vehicle where its centre projects.
    const QPointF vehicle = view.project(view.vehiclePose().translation());
    QVERIFY2(countNear(image, vehicle, 3, ScenePalette::vehicle) >= 25,
             qPrintable(QString("vehicle colour at (%1, %2)").arg(vehicle.x()).arg(vehicle.y())));

    // Each obstacle that is the first thing its centre's ray meets shows obstacle colour.
    int visible = 0;
    for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
      const QPointF c = view.project(s.obstacles[i].position);
      if (view.objectAt(c) == ObjectRef::obstacle(static_cast<int>(i))) {
        ++visible;
        QVERIFY2(countNear(image, c, 3, ScenePalette::obstacle) >= 25,
                 qPrintable(QString("obstacle %1 colour at its centre").arg(i)));
      }
    }
    QVERIFY2(visible >= 3, "most obstacles are visible from the default view");
    QVERIFY(view.objectAt(view.project(s.obstacles[0].position)) == ObjectRef::obstacle(0));

    // The path where its points project, away from the vehicle and not behind obstacles.
    // The vehicle box is drawn over the path wherever it projects: skip the points inside
    // the projection of its bounding sphere (0.17 m: half the 0.1 × 0.1 × 0.3 m diagonal).
    const Eigen::Vector3d centre = view.vehiclePose().translation();
    double vehiclePx = 0.0;
    for (int axis = 0; axis < 3; ++axis) {
      const QPointF d = view.project(centre + 0.17 * Eigen::Vector3d::Unit(axis)) - vehicle;
      vehiclePx = std::max(vehiclePx, std::hypot(d.x(), d.y()));
    }
    int tested = 0, shown = 0;
    const auto& pts = q.plan.trajectory.points;
    for (std::size_t k = 0; k < pts.size(); k += 5) {
      const Eigen::Vector3d p = pts[k].state.x;
      if ((p - centre).norm() < 0.3) {
        continue;
      }
      const QPointF at = view.project(p);
      if (std::hypot(at.x() - vehicle.x(), at.y() - vehicle.y()) < vehiclePx + 2.0) {
        continue;  // behind the vehicle as drawn
      }
      if (!view.objectAt(at).isNone()) {
        continue;  // an obstacle, start or goal is in front of (or around) this point
      }
      ++tested;
      shown += countNear(image, at, 2, ScenePalette::path) > 0 ? 1 : 0;
    }
    QVERIFY2(tested >= 20, "enough unobstructed path points");
    QVERIFY2(shown >= 0.9 * tested,
             qPrintable(QString("path colour at %1 of %2 path points").arg(shown).arg(tested)));
    QVERIFY(view.problems().isEmpty());
  }

  void offscreenAndWidgetContextsRenderTheSame() {
    SceneView view;
    view.resize(640, 420);
    view.setScenario(reference());
    QVERIFY(waitForMeshes(view));
    const QImage before = view.renderImage(view.size());  // internal offscreen context
    view.show();
    QVERIFY(QTest::qWaitForWindowExposed(&view));
    QVERIFY(view.renderError().isEmpty());
    const QImage after = view.renderImage(view.size());  // the widget's context
    QVERIFY(!before.isNull() && !after.isNull());
    QCOMPARE(before.size(), after.size());
    double diff = 0.0;
    for (int y = 0; y < before.height(); ++y) {
      for (int x = 0; x < before.width(); ++x) {
        const QRgb a = before.pixel(x, y), b = after.pixel(x, y);
        diff += std::abs(qRed(a) - qRed(b)) + std::abs(qGreen(a) - qGreen(b)) +
                std::abs(qBlue(a) - qBlue(b));
      }
    }
    diff /= 3.0 * before.width() * before.height();
    QVERIFY2(diff < 2.0, qPrintable(QString("mean channel difference %1").arg(diff)));
    // The widget's own frame shows the scene too.
    const QImage grabbed = view.grabFramebuffer();
    savePng(grabbed, "cubeplan-view-widget.png");
    QVERIFY(countAll(grabbed, ScenePalette::obstacle) > 2000);
  }

  void everyBuiltinScenarioRenders() {
    for (const std::string& name : scene::builtinScenarioNames()) {
      const scene::Scenario s = scene::loadBuiltinScenario(name).scenario;
      SceneView view;
      view.resize(800, 560);
      view.setScenario(s);
      QVERIFY(waitForMeshes(view));
      QVERIFY2(view.problems().isEmpty(), name.c_str());
      // A plan that holds the start pose with every thruster at 60 % of its maximum.
      const planner::ThrusterLayout layout = s.vehicle.layout();
      planner::SampledTrajectory t;
      for (int k = 0; k <= 10; ++k) {
        planner::TrajectoryPoint p;
        p.t = k;
        p.state = s.start;
        t.points.push_back(p);
      }
      t.commands = Eigen::MatrixXd::Zero(layout.actuatorCount(), 11);
      for (std::size_t i = 0; i < layout.thrusters().size(); ++i) {
        t.commands.row(static_cast<Eigen::Index>(i))
            .setConstant(0.6 * layout.thrusters()[i].maxThrust);
      }
      view.setPlan(t, layout);
      QVERIFY(std::abs(view.plumeGain() - 1.0 / 0.6) < 1e-12);
      const QImage image = view.renderImage(view.size());
      savePng(image, QString("cubeplan-view-%1.png").arg(QString::fromStdString(name)));
      // Within the vehicle's projected outline (a few pixels across in the crater scenes).
      QRectF outline;
      for (const Eigen::Vector3d& c : objectPoints(s, nullptr)) {
        if ((c - s.start.x).norm() < s.vehicle.body.size.norm()) {
          const QPointF at = view.project(c);
          outline = outline.isNull() ? QRectF(at, QSizeF(1, 1))
                                     : outline.united(QRectF(at, QSizeF(1, 1)));
        }
      }
      const int r = static_cast<int>(std::ceil(std::max(outline.width(), outline.height()) / 2));
      // Where the vehicle projects below 2 px (a 200 m body framed near a 5 m descent) only
      // the rest of the picture is checked.
      // In narrow-slot-t10 the start lies behind the slot's upper wall as the default
      // camera sees it: only its plumes show through the slot.
      if (std::max(outline.width(), outline.height()) >= 2.0 && name != "narrow-slot-t10") {
        QVERIFY2(countNear(image, outline.center(), r, ScenePalette::vehicle) >= 3, name.c_str());
      }
      QVERIFY2(countAll(image, ScenePalette::obstacle) > 1000, name.c_str());
      QVERIFY2(countAll(image, ScenePalette::plume) > 30, name.c_str());
    }
  }

  void clickPicksObstaclesStartAndGoal() {
    SceneView view;
    view.resize(900, 600);
    const scene::Scenario s = reference();
    view.setScenario(s);
    QVERIFY(waitForMeshes(view));
    view.setStandardView(StandardView::Top);
    view.show();
    QVERIFY(QTest::qWaitForWindowExposed(&view));
    QSignalSpy picked(&view, &SceneView::objectPicked);

    // From the top, every obstacle but the one under the servicer is in plain view.
    for (const int i : {0, 1, 2, 4}) {
      click(&view, view.project(s.obstacles[static_cast<std::size_t>(i)].position));
      QCOMPARE(picked.count(), 1);
      const ObjectRef ref = picked.takeFirst().at(0).value<ObjectRef>();
      QVERIFY2(ref == ObjectRef::obstacle(i), qPrintable(QString("obstacle %1 picked").arg(i)));
      QVERIFY(view.selection() == ObjectRef::obstacle(i));
    }
    click(&view, view.project(s.start.x));
    QCOMPARE(picked.count(), 1);
    QVERIFY(picked.takeFirst().at(0).value<ObjectRef>() == ObjectRef::start());
    click(&view, view.project(s.goal.position));
    QCOMPARE(picked.count(), 1);
    QVERIFY(picked.takeFirst().at(0).value<ObjectRef>() == ObjectRef::goal());
    // Empty space clears the selection.
    click(&view, QPointF(view.width() - 120, 60));
    QCOMPARE(picked.count(), 1);
    QVERIFY(picked.takeFirst().at(0).value<ObjectRef>().isNone());
    QVERIFY(view.selection().isNone());
    // A drag orbits instead of picking.
    const double azimuth = view.camera().azimuth;
    drag(&view, QPointF(450, 300), QPointF(520, 330));
    QCOMPARE(picked.count(), 0);
    QVERIFY(std::abs(view.camera().azimuth - azimuth) > 0.1);
  }

  void wheelZoomsTowardsTheCursorAndShiftDragPans() {
    SceneView view;
    view.resize(900, 600);
    view.setScenario(reference());
    QVERIFY(waitForMeshes(view));
    view.show();
    QVERIFY(QTest::qWaitForWindowExposed(&view));
    // What is under the cursor stays under it (here a point of the servicer, then empty
    // space at the left).
    for (const QPointF cursor :
         {view.project(reference().obstacles[0].position), QPointF(120, 420)}) {
      const cubeplan::widgets::OrbitCamera before = view.camera();
      const Eigen::Vector3d q =
          before.ray(cursor.x(), cursor.y(), view.width(), view.height()).at(0.8 * before.distance);
      QWheelEvent wheel(cursor, view.mapToGlobal(cursor), QPoint(), QPoint(0, 240), Qt::NoButton,
                        Qt::NoModifier, Qt::NoScrollPhase, false);
      QApplication::sendEvent(&view, &wheel);
      QVERIFY(std::abs(view.camera().distance - before.distance * 0.85 * 0.85) <
              1e-9 * before.distance);
      const QPointF after = view.project(q);
      QVERIFY2(std::hypot(after.x() - cursor.x(), after.y() - cursor.y()) < 0.5,
               qPrintable(QString("moved to (%1, %2)").arg(after.x()).arg(after.y())));
    }
    // Shift + left drag and middle drag move the scene with the mouse.
    for (const bool middle : {false, true}) {
      const Eigen::Vector3d target = view.camera().target;
      const QPointF t0 = view.project(target);
      const QPointF a(400, 300), b(440, 325);
      const Qt::MouseButton button = middle ? Qt::MiddleButton : Qt::LeftButton;
      const Qt::KeyboardModifiers mods = middle ? Qt::NoModifier : Qt::ShiftModifier;
      sendMouse(&view, QEvent::MouseButtonPress, a, button, button, mods);
      for (int i = 1; i <= 8; ++i) {
        sendMouse(&view, QEvent::MouseMove, a + (b - a) * (i / 8.0), Qt::NoButton, button, mods);
      }
      sendMouse(&view, QEvent::MouseButtonRelease, b, button, Qt::NoButton, mods);
      const QPointF t1 = view.project(target);
      QVERIFY(std::abs(t1.x() - t0.x() - 40) < 0.5 && std::abs(t1.y() - t0.y() - 25) < 0.5);
    }
    QVERIFY(view.selection().isNone());  // neither gesture picked anything
  }

  void fitKeepsEveryObjectInView() {
    const scene::Scenario s = reference();
    const QuickPlan& q = quickPlan();
    for (const QSize size : {QSize(900, 600), QSize(360, 800), QSize(1400, 300)}) {
      SceneView view;
      view.resize(size);
      view.setScenario(s);
      QVERIFY(waitForMeshes(view));
      view.setPlan(q.plan.trajectory, q.layout);
      for (const StandardView v :
           {StandardView::Iso, StandardView::Top, StandardView::Front, StandardView::Side}) {
        view.setStandardView(v);
        // Wander off first, as a user would, then fit.
        cubeplan::widgets::OrbitCamera away = view.camera();
        away.target += Eigen::Vector3d(5, -3, 2);
        away.distance *= 0.2;
        view.setCamera(away);
        view.fitToScene();
        double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
        for (const Eigen::Vector3d& p : objectPoints(s, &q.plan.trajectory)) {
          const QPointF at = view.project(p);
          QVERIFY2(at.x() >= 0 && at.x() <= size.width() && at.y() >= 0 && at.y() <= size.height(),
                   qPrintable(QString("%1 view %2x%3: point at (%4, %5)")
                                  .arg(cubeplan::widgets::toString(v))
                                  .arg(size.width())
                                  .arg(size.height())
                                  .arg(at.x())
                                  .arg(at.y())));
          xmin = std::min(xmin, at.x());
          xmax = std::max(xmax, at.x());
          ymin = std::min(ymin, at.y());
          ymax = std::max(ymax, at.y());
        }
        // And the scene fills the view along one direction at least half way.
        QVERIFY(std::max((xmax - xmin) / size.width(), (ymax - ymin) / size.height()) > 0.5);
      }
    }
  }

  void standardViewsLookAlongTheFrameAxes() {
    SceneView view;
    view.resize(800, 600);
    view.setScenario(reference());
    QVERIFY(waitForMeshes(view));
    auto screen = [&](const Eigen::Vector3d& e) {
      const QPointF a = view.project(Eigen::Vector3d::Zero()), b = view.project(e);
      return QPointF(b.x() - a.x(), b.y() - a.y());
    };
    view.setStandardView(StandardView::Top);  // x right, y up the screen
    QVERIFY(screen(Eigen::Vector3d::UnitX()).x() > 10 &&
            std::abs(screen(Eigen::Vector3d::UnitX()).y()) < 1);
    QVERIFY(screen(Eigen::Vector3d::UnitY()).y() < -10 &&
            std::abs(screen(Eigen::Vector3d::UnitY()).x()) < 1);
    view.setStandardView(StandardView::Front);  // x right, z up
    QVERIFY(screen(Eigen::Vector3d::UnitX()).x() > 10);
    QVERIFY(screen(Eigen::Vector3d::UnitZ()).y() < -10 &&
            std::abs(screen(Eigen::Vector3d::UnitZ()).x()) < 1);
    view.setStandardView(StandardView::Side);  // y right, z up
    QVERIFY(screen(Eigen::Vector3d::UnitY()).x() > 10);
    QVERIFY(screen(Eigen::Vector3d::UnitZ()).y() < -10);
    view.setStandardView(StandardView::Iso);  // all three axes visible, z up
    QVERIFY(screen(Eigen::Vector3d::UnitZ()).y() < -10);
    QVERIFY(screen(Eigen::Vector3d::UnitX()).x() > 10);
    QVERIFY(screen(Eigen::Vector3d::UnitY()).x() > 5);
  }

  // Vehicles estimated from a camera: drawn (LED balls, box, axes, the camera's frustum)
  // where their pose puts them, and gone when cleared; nothing else changes.
  void estimatedVehiclesAreDrawn() {
    SceneView view;
    view.resize(960, 640);
    const scene::Scenario s = reference();
    view.setScenario(s);
    QVERIFY(waitForMeshes(view));
    const QImage plain = view.renderImage(view.size());
    QVERIFY(countAll(plain, SceneView::estimatedColour) < 30);
    const cubeplan::widgets::OrbitCamera before = view.camera();
    SceneView::EstimatedVehicle v;
    v.name = "chaser";
    v.pose.translation() = s.goal.position + Eigen::Vector3d(0.0, 0.0, 0.4);  // in free space
    for (int k = 0; k < 8; ++k)
      v.leds.emplace_back((k & 1) ? 0.15 : -0.15, (k & 2) ? 0.15 : -0.15, (k & 4) ? 0.15 : -0.15);
    Eigen::Isometry3d camera = Eigen::Isometry3d::Identity();
    camera.translation() = s.goal.position + Eigen::Vector3d(0.0, 0.0, 1.0);
    view.setEstimatedVehicles({v}, camera);
    QCOMPARE(view.estimatedVehicles().size(), std::size_t{1});
    const QImage image = view.renderImage(view.size());
    savePng(image, "cubeplan-view-estimated.png");
    QVERIFY2(countAll(image, SceneView::estimatedColour) > 100, "estimated-vehicle pixels");
    QVERIFY(countNear(image, view.project(v.pose * v.leds[7]), 4, SceneView::estimatedColour) > 0);
    QVERIFY((view.camera().eye() - before.eye()).norm() < 1e-12);
    view.setEstimatedVehicles({});
    QVERIFY(countAll(view.renderImage(view.size()), SceneView::estimatedColour) < 30);
  }

  void iterationDrawsSamplesEliteAndBest() {
    SceneView view;
    view.resize(960, 640);
    view.setScenario(reference());
    QVERIFY(waitForMeshes(view));
    const QImage plain = view.renderImage(view.size());
    // (Allowing for a few anti-aliased edge pixels of other colours' mixtures.)
    QVERIFY(countAll(plain, ScenePalette::elite) < 30);
    QVERIFY(countAll(plain, ScenePalette::best) < 30);

    const auto& it = quickPlan().lastIteration;
    view.setIteration(it);
    const QImage image = view.renderImage(view.size());
    savePng(image, "cubeplan-view-iteration.png");
    QVERIFY2(countAll(image, ScenePalette::elite) > 200, "elite pixels");
    QVERIFY2(countAll(image, ScenePalette::best) > 200, "best-path pixels");
    // At the midpoint of each elite sample's first segment (outside obstacles).
    int tested = 0, shown = 0;
    for (std::size_t i = 0; i < it->samples.size(); ++i) {
      if (!it->elite[i]) {
        continue;
      }
      const Eigen::Vector3d mid = 0.5 * (it->samples[i].col(0) + it->samples[i].col(1));
      const QPointF at = view.project(mid);
      if (!view.objectAt(at).isNone()) {
        continue;
      }
      ++tested;
      shown += countNear(image, at, 2, ScenePalette::elite) +
                   countNear(image, at, 2, ScenePalette::best) >
               0;
    }
    QVERIFY(tested >= 1);
    QVERIFY2(shown >= 0.75 * tested,
             qPrintable(QString("%1 of %2 elite midpoints").arg(shown).arg(tested)));

    view.clearIteration();
    QVERIFY(countAll(view.renderImage(view.size()), ScenePalette::elite) < 30);
  }

  void thousandSamplesAreOneBatch() {
    // N = 1000 polylines of 6 points, the paper's setting: measure the cost of showing it.
    auto paths = std::make_shared<planner::IterationPaths>();
    std::mt19937 rng(3);
    std::normal_distribution<double> n(0.0, 0.25);
    const int N = 1000;
    for (int i = 0; i < N; ++i) {
      Eigen::Matrix3Xd p(3, 6);
      p.col(0) = Eigen::Vector3d::Zero();
      p.col(5) = Eigen::Vector3d::UnitX();
      for (int j = 1; j <= 4; ++j) {
        p.col(j) = Eigen::Vector3d(0.2 * j, -0.55, 0.35) + Eigen::Vector3d(n(rng), n(rng), n(rng));
      }
      paths->samples.push_back(p);
      paths->elite.push_back(i < 100);
      paths->feasible.push_back(i % 3 != 0);
    }
    paths->best = paths->samples.front();
    paths->statistics.eliteSize = 100;
    SceneView view;
    view.resize(960, 640);
    view.setScenario(reference());
    QVERIFY(waitForMeshes(view));
    view.show();
    QVERIFY(QTest::qWaitForWindowExposed(&view));
    QElapsedTimer timer;
    timer.start();
    for (int i = 0; i < 3; ++i) {
      view.renderImage(view.size());
    }
    const double plainMs = double(timer.elapsed()) / 3;
    timer.restart();
    view.setIteration(paths);
    const QImage first = view.renderImage(view.size());
    const qint64 firstMs = timer.elapsed();
    timer.restart();
    const int frames = 5;
    QImage image;
    for (int i = 0; i < frames; ++i) {
      image = view.renderImage(view.size());
    }
    const double laterMs = double(timer.elapsed()) / frames;
    timer.restart();
    for (int i = 0; i < frames; ++i) {
      view.grabFramebuffer();
    }
    qInfo(
        "960 x 640, 4x MSAA: scene without samples %.1f ms per renderImage; N = %d samples: "
        "setIteration + first renderImage %lld ms, later renderImage %.1f ms, widget frame "
        "(grabFramebuffer) %.1f ms",
        plainMs, N, static_cast<long long>(firstMs), laterMs, double(timer.elapsed()) / frames);
    savePng(image, "cubeplan-view-iteration-1000.png");
    QVERIFY(countAll(image, ScenePalette::elite) > 1000);
  }

  void playbackFollowsThePlan() {
    SceneView view;
    view.resize(640, 480);
    view.setScenario(reference());
    QVERIFY(waitForMeshes(view));
    const QuickPlan& q = quickPlan();
    const auto& pts = q.plan.trajectory.points;
    QVERIFY(pts.size() > 10);
    // Without a plan the vehicle is at the start.
    QVERIFY(view.vehiclePose().translation().isApprox(reference().start.x));
    QCOMPARE(view.thrusterCommands().size(), 0);
    view.setPlan(q.plan.trajectory, q.layout);
    QCOMPARE(view.playbackTime(), pts.front().t);
    for (const std::size_t k : {std::size_t(0), pts.size() / 3, pts.size() - 1}) {
      view.setPlaybackTime(pts[k].t);
      QVERIFY((view.vehiclePose().translation() - pts[k].state.x).norm() < 1e-9);
      QVERIFY((view.vehiclePose().linear() - pts[k].state.R).norm() < 1e-9);
      const Eigen::VectorXd u = view.thrusterCommands();
      QCOMPARE(u.size(), 1);
      QVERIFY(std::abs(u[0] - q.plan.trajectory.commands(0, static_cast<Eigen::Index>(k))) < 1e-15);
    }
    // Between two samples: between them (Hermite interpolation of a slow motion).
    const std::size_t k = pts.size() / 2;
    view.setPlaybackTime(0.5 * (pts[k].t + pts[k + 1].t));
    const Eigen::Vector3d mid = view.vehiclePose().translation();
    const Eigen::Vector3d chord = 0.5 * (pts[k].state.x + pts[k + 1].state.x);
    QVERIFY((mid - chord).norm() < 0.1 * (pts[k + 1].state.x - pts[k].state.x).norm() + 1e-9);
    // Outside the plan: clamped.
    view.setPlaybackTime(1e9);
    QCOMPARE(view.playbackTime(), pts.back().t);
    // The plan's strongest firing is drawn at full length.
    double peak = 0.0;
    for (Eigen::Index c = 0; c < q.plan.trajectory.commands.cols(); ++c) {
      peak = std::max(peak, q.plan.trajectory.commands(0, c) / q.layout.thrusters()[0].maxThrust);
    }
    QVERIFY(std::abs(view.plumeGain() * peak - 1.0) < 1e-9);
    // Plumes are drawn while the thruster fires: at the peak command.
    Eigen::Index strongest = 0;
    q.plan.trajectory.commands.row(0).maxCoeff(&strongest);
    view.setPlaybackTime(pts[static_cast<std::size_t>(strongest)].t);
    const QImage image = view.renderImage(QSize(640, 480));
    savePng(image, "cubeplan-view-plume.png");
    QVERIFY2(countAll(image, ScenePalette::plume) > 40, "plume pixels");
  }

  // The vehicle flown over the testbed link at its STATE pose (x, y, θ on the plane of
  // the start), and the plan's ghost at the link's stream time, both drawn at once.
  void linkVehicleAndGhostAreDrawnTogether() {
    SceneView view;
    view.resize(640, 480);
    const scene::Scenario s = reference();
    view.setScenario(s);
    QVERIFY(waitForMeshes(view));
    const QuickPlan& q = quickPlan();
    view.setPlan(q.plan.trajectory, q.layout);
    QVERIFY(!view.linkVehicle() && !view.linkGhostPose());
    const QImage before = view.renderImage(view.size());
    QCOMPARE(countAll(before, ScenePalette::linkVehicle), 0);
    // On a point of the path nothing hides, away from the start, the goal and the
    // playback vehicle (at the end), turned 30° about z; the point is on the start's
    // plane, so also away from where the drawn path crosses it in the image and from
    // the ghost drawn below (a quarter along the path).
    const auto& path = q.plan.trajectory.points;
    Eigen::Vector3d mid = s.start.x;
    const double far = 0.2 * (s.goal.position - s.start.x).norm();
    auto clearOfPath = [&](const Eigen::Vector3d& p) {
      const QPointF c = view.project(p);
      if (QLineF(c, view.project(path[path.size() / 4].state.x)).length() < 60.0) {
        return false;
      }
      for (const auto& point : path) {
        if (QLineF(c, view.project(point.state.x)).length() < 8.0) {
          return false;
        }
      }
      return true;
    };
    for (std::size_t i = path.size() / 8; i < path.size(); ++i) {
      const Eigen::Vector3d p(path[i].state.x.x(), path[i].state.x.y(), s.start.x.z());
      if (view.objectAt(view.project(p)).kind == ObjectRef::None && (p - s.start.x).norm() > far &&
          (p - s.goal.position).norm() > far && (p - path.back().state.x).norm() > far &&
          clearOfPath(p)) {
        mid = p;
        break;
      }
    }
    QVERIFY(mid != s.start.x);
    view.setLinkVehicle(SceneView::LinkVehicle{mid.x(), mid.y(), 30 * kDeg});
    const Eigen::Isometry3d pose = view.linkVehiclePose(*view.linkVehicle());
    QVERIFY((pose.translation() - Eigen::Vector3d(mid.x(), mid.y(), s.start.x.z())).norm() < 1e-12);
    QVERIFY(std::abs(std::atan2(pose.linear()(1, 0), pose.linear()(0, 0)) - 30 * kDeg) < 1e-12);
    // The ghost at a stream time is the plan's pose then, whatever the playback time.
    const auto& pts = q.plan.trajectory.points;
    const std::size_t k = pts.size() / 4;
    view.setPlaybackTime(pts.back().t);
    view.setLinkGhostTime(pts[k].t);
    QVERIFY(view.linkGhostPose());
    QVERIFY((view.linkGhostPose()->translation() - pts[k].state.x).norm() < 1e-9);
    const QImage image = view.renderImage(view.size());
    savePng(image, "cubeplan-view-link.png");
    QVERIFY2(countNear(image, view.project(pose.translation()), 3, ScenePalette::linkVehicle) >= 20,
             "link vehicle colour where it projects");
    // The playback vehicle is still drawn (at the end of the plan).
    QVERIFY(countAll(image, ScenePalette::vehicle) > 20);
    view.setLinkVehicle(std::nullopt);
    view.setLinkGhostTime(std::nullopt);
    QVERIFY(!view.linkGhostPose());
    QCOMPARE(countAll(view.renderImage(view.size()), ScenePalette::linkVehicle), 0);
  }

  void selectionIsHighlighted() {
    SceneView view;
    view.resize(900, 600);
    const scene::Scenario s = reference();
    view.setScenario(s);
    QVERIFY(waitForMeshes(view));
    // (A few anti-aliased edge pixels of red arrows over the gold vehicle are orange too.)
    QVERIFY(countAll(view.renderImage(view.size()), ScenePalette::selectedObstacle) < 50);
    view.setSelection(ObjectRef::obstacle(0));
    QVERIFY(view.handleSize() > 0.0);
    const QImage image = view.renderImage(view.size());
    savePng(image, "cubeplan-view-selection.png");
    QVERIFY(countAll(image, ScenePalette::selectedObstacle) > 2000);
    // An index that does not exist selects nothing.
    view.setSelection(ObjectRef::obstacle(99));
    QVERIFY(view.selection().isNone());
    QCOMPARE(view.handleSize(), 0.0);
  }

  void handleArrowMovesAlongItsAxis() {
    SceneView view;
    view.resize(900, 600);
    const scene::Scenario s = reference();
    view.setScenario(s);
    QVERIFY(waitForMeshes(view));
    view.show();
    QVERIFY(QTest::qWaitForWindowExposed(&view));
    view.setSelection(ObjectRef::obstacle(0));
    QSignalSpy moved(&view, &SceneView::objectMoved);
    QSignalSpy picked(&view, &SceneView::objectPicked);
    const Eigen::Vector3d p = s.obstacles[0].position;
    const double L = view.handleSize();
    const Eigen::Vector3d grab = p + 0.7 * L * Eigen::Vector3d::UnitX();
    // Inside the moved box, outside the old one: the drag is shown live.
    const QPoint probe = view.project(p + Eigen::Vector3d(0.35, -0.25, -0.15)).toPoint();
    QVERIFY(!matches(view.renderImage(view.size()).pixel(probe), ScenePalette::selectedObstacle));
    drag(&view, view.project(grab), view.project(grab + Eigen::Vector3d(0.15, 0, 0)), false);
    QCOMPARE(moved.count(), 0);
    const QImage live = view.renderImage(view.size());
    savePng(live, "cubeplan-view-drag.png");
    QVERIFY(matches(live.pixel(probe), ScenePalette::selectedObstacle));
    sendMouse(&view, QEvent::MouseButtonRelease, view.project(grab + Eigen::Vector3d(0.15, 0, 0)),
              Qt::LeftButton, Qt::NoButton);
    QCOMPARE(picked.count(), 0);
    QCOMPARE(moved.count(), 1);
    QVERIFY(moved.at(0).at(0).value<ObjectRef>() == ObjectRef::obstacle(0));
    const Eigen::Vector3d to = moved.at(0).at(1).value<Eigen::Vector3d>();
    QVERIFY2(std::abs(to.x() - (p.x() + 0.15)) < 0.01, qPrintable(QString("x = %1").arg(to.x())));
    QCOMPARE(to.y(), p.y());
    QCOMPARE(to.z(), p.z());
    // The view does not edit the scenario: the obstacle is drawn where it was until the
    // editor sets the edited scenario.
    QVERIFY(view.scenario().obstacles[0].position.isApprox(p));

    // The z arrow of the start pose, with Esc cancelling the drag.
    view.setSelection(ObjectRef::start());
    const double Ls = view.handleSize();
    const Eigen::Vector3d grabZ = s.start.x + 0.7 * Ls * Eigen::Vector3d::UnitZ();
    drag(&view, view.project(grabZ), view.project(grabZ + Eigen::Vector3d(0, 0, 0.1)), false);
    QTest::keyClick(&view, Qt::Key_Escape);
    sendMouse(&view, QEvent::MouseButtonRelease, view.project(grabZ + Eigen::Vector3d(0, 0, 0.1)),
              Qt::LeftButton, Qt::NoButton);
    QCOMPARE(moved.count(), 1);
    drag(&view, view.project(grabZ), view.project(grabZ + Eigen::Vector3d(0, 0, 0.1)));
    QCOMPARE(moved.count(), 2);
    QVERIFY(moved.at(1).at(0).value<ObjectRef>() == ObjectRef::start());
    const Eigen::Vector3d startTo = moved.at(1).at(1).value<Eigen::Vector3d>();
    QVERIFY(std::abs(startTo.z() - (s.start.x.z() + 0.1)) < 0.01);
    QCOMPARE(startTo.x(), s.start.x.x());
  }

  void handleRingRotatesAboutItsAxis() {
    SceneView view;
    view.resize(900, 600);
    const scene::Scenario s = reference();
    view.setScenario(s);
    QVERIFY(waitForMeshes(view));
    view.show();
    QVERIFY(QTest::qWaitForWindowExposed(&view));
    view.setSelection(ObjectRef::obstacle(0));
    QSignalSpy rotated(&view, &SceneView::objectRotated);
    const Eigen::Vector3d p = s.obstacles[0].position;
    const double r = 0.72 * view.handleSize();
    auto ring = [&](double a) {
      return view.project(p + r * (std::cos(a) * Eigen::Vector3d::UnitX() +
                                   std::sin(a) * Eigen::Vector3d::UnitY()));
    };
    // Along the z ring from 200° to 240°, in small steps.
    sendMouse(&view, QEvent::MouseButtonPress, ring(200 * kDeg), Qt::LeftButton, Qt::LeftButton);
    for (int i = 1; i <= 10; ++i) {
      sendMouse(&view, QEvent::MouseMove, ring((200 + 4 * i) * kDeg), Qt::NoButton, Qt::LeftButton);
    }
    sendMouse(&view, QEvent::MouseButtonRelease, ring(240 * kDeg), Qt::LeftButton, Qt::NoButton);
    QCOMPARE(rotated.count(), 1);
    const Eigen::Matrix3d R = rotated.at(0).at(1).value<Eigen::Matrix3d>();
    const Eigen::AngleAxisd delta(R * s.obstacles[0].orientation.toRotationMatrix().transpose());
    QVERIFY2(std::abs(delta.angle() - 40 * kDeg) < 1.5 * kDeg,
             qPrintable(QString("angle %1°").arg(delta.angle() / kDeg)));
    QVERIFY(delta.axis().isApprox(Eigen::Vector3d::UnitZ(), 1e-6));
    QVERIFY((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-9);

    // A goal without an attitude has no rings: the same gesture there does not rotate.
    {
      QVERIFY(!s.goal.orientation);
      view.setSelection(ObjectRef::goal());
      const double rg = 0.72 * view.handleSize();
      const QPointF at = view.project(
          s.goal.position + rg * Eigen::Vector3d(std::cos(200 * kDeg), std::sin(200 * kDeg), 0));
      drag(&view, at, at + QPointF(25, 25));
      QCOMPARE(rotated.count(), 1);
    }
  }

  void pointingConesAreDrawnFromTheVehicle() {
    scene::Scenario s = reference();
    planner::ConeConstraint fov;
    fov.axis = -Eigen::Vector3d::UnitY();  // c: the target direction, frame
    fov.halfAngle = 30 * kDeg;
    fov.sensor = Eigen::Vector3d::UnitZ();  // e_c: the camera, body
    s.constraints.fieldOfView = fov;
    planner::ConeConstraint sun;
    sun.axis = Eigen::Vector3d(-1, 0, 1).normalized();
    sun.halfAngle = 20 * kDeg;
    sun.sensor = -Eigen::Vector3d::UnitX();
    s.constraints.sunKeepOut = sun;
    SceneView view;
    view.resize(900, 600);
    view.setScenario(s);
    QVERIFY(waitForMeshes(view));
    const QImage image = view.renderImage(view.size());
    savePng(image, "cubeplan-view-cones.png");
    // The field-of-view cone's axis c and the keep-out cone's sensor axis R e_c are drawn
    // as lines from the vehicle.
    const Eigen::Vector3d x = view.vehiclePose().translation();
    QVERIFY(countNear(image, view.project(x + 0.35 * fov.axis), 2, ScenePalette::fieldOfView) > 0);
    QVERIFY(countNear(image, view.project(x + 0.35 * view.vehiclePose().linear() * sun.sensor), 2,
                      ScenePalette::sunKeepOut) > 0);
    // The cones themselves: translucent, so their pixels are tinted, not their colour.
    SceneView bare;
    bare.resize(900, 600);
    bare.setScenario(reference());
    QVERIFY(waitForMeshes(bare));
    const QImage without = bare.renderImage(bare.size());
    const QPointF inside = view.project(x + 0.4 * view.vehiclePose().linear() * fov.sensor);
    const QRgb a = image.pixel(inside.toPoint()), b = without.pixel(inside.toPoint());
    QVERIFY2(qBlue(a) > qBlue(b) + 8, "the field-of-view cone tints what is behind it blue");
  }

  void missingAndCorruptMeshesAreReportedNotDrawn() {
    scene::Scenario s = reference();
    scene::ObstacleSpec missing;
    missing.name = "missing";
    missing.shape = scene::ObstacleSpec::Shape::Mesh;
    missing.mesh = "does-not-exist.stl";
    missing.meshResolved =
        QDir(QDir::tempPath()).filePath("cubeplan-does-not-exist.stl").toStdString();
    missing.position = Eigen::Vector3d(0.5, -0.8, 0.0);
    s.obstacles.push_back(missing);
    scene::ObstacleSpec corrupt = missing;
    corrupt.name = "corrupt";
    corrupt.meshResolved = CUBEPLAN_TEST_DATA "/Spider_binary_truncated.stl";
    s.obstacles.push_back(corrupt);

    SceneView view;
    view.resize(800, 560);
    QSignalSpy failed(&view, &SceneView::meshLoadFailed);
    view.setScenario(s);
    QVERIFY(waitForMeshes(view));
    // The two loads fail in either order.
    QCOMPARE(failed.count(), 2);
    const int first = failed.at(0).at(0).toInt() == 5 ? 0 : 1;
    QCOMPARE(failed.at(first).at(0).toInt(), 5);
    QVERIFY(failed.at(first).at(1).toString().contains("cubeplan-does-not-exist.stl"));
    QCOMPARE(failed.at(1 - first).at(0).toInt(), 6);
    QVERIFY(failed.at(1 - first).at(1).toString().contains("Spider_binary_truncated.stl"));
    // An edit does not read the broken files again, nor report them again.
    s.obstacles[0].position.x() += 0.01;
    view.setScenario(s);
    QCOMPARE(view.meshesLoading(), 0);
    QCOMPARE(failed.count(), 2);
    QCOMPARE(view.problems().size(), 2);
    QVERIFY(view.problems().at(0).startsWith("obstacles[5].mesh: "));
    const QImage image = view.renderImage(view.size());
    QVERIFY(!image.isNull());
    savePng(image, "cubeplan-view-missing-mesh.png");
    // The rest of the scene is drawn; nothing is picked where the missing mesh would be.
    QVERIFY(countNear(image, view.project(s.obstacles[0].position), 3, ScenePalette::obstacle) >=
            25);
    QVERIFY(view.objectAt(view.project(missing.position)).isNone() ||
            view.objectAt(view.project(missing.position)).index < 5);
  }

  // The arrow points along the acceleration a body at rest feels at the vehicle: the
  // exact polyhedron field of the crater body plus the centrifugal term of its spin, at
  // the start while editing and at the playback position of a plan.
  void localDownFollowsThePolyhedronField() {
    const scene::Scenario s = scene::loadBuiltinScenario("crater-acsz-polyhedron").scenario;
    SceneView view;
    view.resize(900, 640);
    QVERIFY(!view.localDownShown());
    view.setLocalDownShown(true);
    QSignalSpy built(view.gravityField(), &cubeplan::widgets::GravityFieldBuilder::finished);
    view.setScenario(s);
    QVERIFY(view.gravityField()->busy());  // on a worker thread
    QVERIFY(!view.localGravity().has_value());
    QVERIFY(view.localDownProblem().contains("computing the gravity of 'asteroid'"));
    QVERIFY(built.wait(60000));
    QVERIFY(waitForMeshes(view));
    QVERIFY(!view.gravityField()->busy());
    QVERIFY2(view.gravityField()->problem().empty(), view.gravityField()->problem().c_str());
    QVERIFY(view.localDownProblem().isEmpty());

    // The field built independently, and the acceleration at rest from its definition.
    const auto field = scene::makePolyhedronGravity(s);
    const Eigen::Vector3d w = s.environment.spin;
    auto expected = [&](const Eigen::Vector3d& x) {
      return Eigen::Vector3d(field->acceleration(x) - w.cross(w.cross(x - field->centerOfMass())));
    };
    const std::optional<Eigen::Vector3d> a = view.localGravity();
    QVERIFY(a.has_value());
    const Eigen::Vector3d want = expected(s.start.x);
    QVERIFY((a->normalized() - want.normalized()).norm() < 1e-12);
    QVERIFY(std::abs(a->norm() - want.norm()) < 1e-12 * want.norm());
    // What that is: about 5e-5 m/s², nearly straight down above the crater, less the
    // centrifugal term of the spin (Ω²r ≈ 6e-6 m/s² at 70 m from the axis, upward here).
    QVERIFY(a->norm() > 4e-5 && a->norm() < 7e-5);
    QVERIFY(a->normalized().dot(-Eigen::Vector3d::UnitZ()) > 0.99);
    QVERIFY((*a - field->acceleration(s.start.x)).norm() > 5e-6);
    // The force the planner applies to a vehicle at rest there (the cached field) agrees
    // within the cache's stated error (4e-10 m/s² above 1 m from the surface).
    planner::Environment env = s.environment;
    env.polyhedron = field;
    const Eigen::Vector3d planned = env.force(s.start.x, Eigen::Vector3d::Zero(), 1.0);
    QVERIFY((planned - *a).norm() < 1e-8);

    // A plan shown: the arrow follows the vehicle along it.
    planner::SampledTrajectory t;
    for (int k = 0; k <= 4; ++k) {
      planner::TrajectoryPoint p;
      p.t = 10.0 * k;
      p.state.x = s.start.x + Eigen::Vector3d(0.75 * k, 0.1 * k, -0.7 * k);
      t.points.push_back(p);
    }
    t.commands = Eigen::MatrixXd::Zero(1, 5);
    t.allocationOk.assign(5, 1);
    view.setPlan(t, s.vehicle.layout());
    view.setPlaybackTime(25.0);
    const Eigen::Vector3d x = view.vehiclePose().translation();
    QVERIFY((x - s.start.x).norm() > 1.0);
    const std::optional<Eigen::Vector3d> b = view.localGravity();
    QVERIFY(b.has_value());
    QVERIFY((b->normalized() - expected(x).normalized()).norm() < 1e-12);
    QVERIFY((b->normalized() - a->normalized()).norm() > 1e-4);  // "down" changes with x
    // Painting twice at one position evaluates nothing new: the same value comes back.
    QCOMPARE(*view.localGravity(), *b);

    // An edit that leaves the body alone does not rebuild the field.
    scene::Scenario moved = s;
    moved.goal.position.z() += 0.1;
    const auto before = view.gravityField()->field();
    view.setScenario(moved);
    QVERIFY(waitForMeshes(view));
    QVERIFY(!view.gravityField()->busy());
    QCOMPARE(view.gravityField()->field().get(), before.get());

    const QImage image = view.renderImage(view.size());
    savePng(image, "cubeplan-view-local-down.png");
    QVERIFY(!image.isNull());
  }

  void localDownOfTheOtherModels() {
    scene::Scenario s = reference();  // HCW: no down
    SceneView view;
    view.resize(640, 480);
    view.setLocalDownShown(true);
    view.setScenario(s);
    QVERIFY(waitForMeshes(view));
    QVERIFY(!view.gravityField()->busy());
    QVERIFY(!view.localGravity().has_value());
    QVERIFY(view.localDownProblem().isEmpty());
    s.environment = planner::Environment::none();
    view.setScenario(s);
    QVERIFY(waitForMeshes(view));
    QVERIFY(!view.localGravity().has_value());
    s.environment = planner::Environment::constantGravity(Eigen::Vector3d(1e-4, 0.0, -2e-4));
    view.setScenario(s);
    QVERIFY(waitForMeshes(view));
    QVERIFY(view.localGravity().has_value());
    QCOMPARE(*view.localGravity(), Eigen::Vector3d(1e-4, 0.0, -2e-4));

    // A polyhedron whose body is a box: the view says why there is no arrow.
    s.environment.model = planner::Environment::Model::Polyhedron;
    s.environment.body = s.obstacles[0].name;
    s.environment.density = 2000.0;
    QSignalSpy built(view.gravityField(), &cubeplan::widgets::GravityFieldBuilder::finished);
    view.setScenario(s);
    QVERIFY(waitForMeshes(view));
    QVERIFY(built.count() > 0 || built.wait(30000));
    QVERIFY(!view.localGravity().has_value());
    QCOMPARE(view.gravityField()->problemField(), std::string("environment.body"));
    QVERIFY(view.localDownProblem().contains("not a mesh"));
    view.setLocalDownShown(false);
    QVERIFY(view.localDownProblem().isEmpty());
  }

  void meshObstaclesAreDrawnPickedAndCached() {
    scene::Scenario s = reference();
    s.obstacles.resize(1);
    s.obstacles[0].position = Eigen::Vector3d(0.5, 0.0, 0.0);
    scene::ObstacleSpec rock;
    rock.name = "rock";
    rock.shape = scene::ObstacleSpec::Shape::Mesh;
    rock.mesh = rock.meshResolved = CUBEPLAN_TEST_DATA "/fels.3ds";
    const scene::MeshImport probe = scene::importMesh(rock.meshResolved, 1.0);
    const double across = probe.bounds.sizes().maxCoeff();
    rock.scale = 0.35 / across;  // 35 cm across
    rock.position = Eigen::Vector3d(0.5, -0.75, 0.2) - rock.scale * probe.bounds.center();
    s.obstacles.push_back(rock);

    SceneView view;
    view.resize(900, 600);
    QSignalSpy failed(&view, &SceneView::meshLoadFailed);
    view.setScenario(s);
    QVERIFY(waitForMeshes(view));
    QCOMPARE(failed.count(), 0);
    QCOMPARE(view.meshCache().importCount(), 1);
    s.obstacles[1].position += Eigen::Vector3d(0, 0, 0.05);  // an edit: no new import
    view.setScenario(s);
    QVERIFY(waitForMeshes(view));
    view.setScenario(s);
    QVERIFY(waitForMeshes(view));
    QCOMPARE(view.meshCache().importCount(), 1);
    QCOMPARE(view.meshCache().size(), std::size_t(1));

    const Eigen::Vector3d centre = s.obstacles[1].position + rock.scale * probe.bounds.center();
    const QImage image = view.renderImage(view.size());
    savePng(image, "cubeplan-view-mesh.png");
    QVERIFY(countNear(image, view.project(centre), 3, ScenePalette::obstacle) >= 25);
    QVERIFY(view.objectAt(view.project(centre)) == ObjectRef::obstacle(1));
  }

  // Opening a scenario whose mesh takes long to read: the view draws the rest of the
  // scene at once and says what is loading, the GUI thread goes on processing events
  // while the importer is held, and the mesh is drawn (and framed) when it arrives.
  void theSceneIsDrawnAtOnceAndTheMeshWhenItArrives() {
    HeldImporter importer;
    scene::Scenario s = reference();
    s.obstacles.resize(1);
    s.obstacles[0].position = Eigen::Vector3d(0.5, 0.0, 0.0);
    s.obstacles.push_back(rockObstacle());
    const scene::MeshImport probe = scene::importMesh(s.obstacles[1].meshResolved, 1.0);
    const Eigen::Vector3d rockCentre =
        s.obstacles[1].position + s.obstacles[1].scale * probe.bounds.center();

    SceneView view;
    view.resize(900, 600);
    QSignalSpy loading(&view, &SceneView::meshesLoadingChanged);
    view.setScenario(s);  // returns while the importer is held
    QCOMPARE(view.meshesLoading(), 1);
    QCOMPARE(view.loadingFiles(), QStringList{"fels.3ds"});
    QCOMPARE(loading.count(), 1);
    QCOMPARE(loading.at(0).at(0).toInt(), 1);
    // Events are processed meanwhile (a queued call runs, timers fire).
    bool ran = false;
    QTimer::singleShot(0, &view, [&ran] { ran = true; });
    QTRY_VERIFY(ran);
    QTest::qWait(50);
    QCOMPARE(view.meshesLoading(), 1);  // still held

    const QImage before = view.renderImage(view.size());
    savePng(before, "cubeplan-view-mesh-loading.png");
    QVERIFY(countNear(before, view.project(s.obstacles[0].position), 3, ScenePalette::obstacle) >=
            25);
    QVERIFY(view.objectAt(view.project(rockCentre)) != ObjectRef::obstacle(1));

    importer.release();
    QVERIFY(waitForMeshes(view));
    QCOMPARE(loading.count(), 2);
    QCOMPARE(loading.at(1).at(0).toInt(), 0);
    QVERIFY(view.problems().isEmpty());
    const QImage after = view.renderImage(view.size());
    savePng(after, "cubeplan-view-mesh-arrived.png");
    QVERIFY(countNear(after, view.project(rockCentre), 3, ScenePalette::obstacle) >= 25);
    QVERIFY(view.objectAt(view.project(rockCentre)) == ObjectRef::obstacle(1));
  }

  // The window closing while a mesh is read: nothing waits for the read, and its result,
  // arriving after the view is gone, is dropped.
  void aViewDestroyedWhileAMeshLoadsIsSafe() {
    // The threads of earlier loads end just after posting their results: wait for them.
    QVERIFY(QTest::qWaitFor([] { return cubeplan::widgets::MeshLoader::threadsRunning() == 0; },
                            60000));
    const int before = 0;
    {
      HeldImporter importer;
      scene::Scenario s = reference();
      s.obstacles.push_back(rockObstacle());
      {
        SceneView view;
        view.setScenario(s);
        QCOMPARE(view.meshesLoading(), 1);
      }  // destroyed with the importer held
      QCOMPARE(cubeplan::widgets::MeshLoader::threadsRunning(), before + 1);
      importer.release();
      QVERIFY(QTest::qWaitFor(
          [&] { return cubeplan::widgets::MeshLoader::threadsRunning() == before; }, 60000));
    }
    QCoreApplication::processEvents();  // nothing is delivered to the view that is gone
  }

  // A load whose obstacle is edited away (another scale, another file) is not waited for:
  // only the mesh the scenario now uses is drawn.
  void anEditOvertakesALoad() {
    HeldImporter importer;
    scene::Scenario s = reference();
    s.obstacles.push_back(rockObstacle());
    SceneView view;
    view.setScenario(s);
    s.obstacles.back().scale *= 2.0;
    view.setScenario(s);
    QCOMPARE(view.meshesLoading(), 1);
    importer.release();
    QVERIFY(waitForMeshes(view));
    QCOMPARE(view.meshCache().importCount(), 1);  // the first scale's result was dropped
    QVERIFY(view.problems().isEmpty());
  }
};

QTEST_MAIN(TestSceneView)
#include "test_scene_view.moc"
