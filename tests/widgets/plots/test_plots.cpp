// The plan plots: what planSeries copies, what every chart shows, and the PNG/SVG files
// renderChart writes (atomically, with clear errors).
#include <Eigen/Geometry>
#include <QDir>
#include <QFile>
#include <QImage>
#include <QSvgRenderer>
#include <QTemporaryDir>
#include <QtCharts/QChartView>
#include <QtCharts/QLineSeries>
#include <QtCharts/QValueAxis>
#include <QtTest/QtTest>
#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>

#include "planner/errors.hpp"
#include "planner/planning.hpp"
#include "scene/atomic_file.hpp"
#include "scene/mesh.hpp"
#include "scene/problem.hpp"
#include "scene/scenario.hpp"
#include "widgets/plots/chart_render.hpp"
#include "widgets/plots/chart_style.hpp"
#include "widgets/plots/outline.hpp"
#include "widgets/plots/plan_charts.hpp"
#include "widgets/plots/plan_series.hpp"
#include "widgets/plots/study_chart.hpp"

namespace cp = cubeplan::planner;
namespace cs = cubeplan::scene;
namespace cw = cubeplan::widgets;

namespace {

QString axisTitle(QChart* chart, Qt::Orientation o) {
  const QList<QAbstractAxis*> axes = chart->axes(o);
  return axes.isEmpty() ? QString() : axes.front()->titleText();
}

int nonWhitePixels(const QImage& image) {
  int n = 0;
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) {
      n += (image.pixel(x, y) & 0xffffff) != 0xffffff ? 1 : 0;
    }
  }
  return n;
}

QLineSeries* lineSeriesNamed(QChart* chart, const QString& name) {
  for (QAbstractSeries* s : chart->series()) {
    if (s->name() == name) {
      return qobject_cast<QLineSeries*>(s);
    }
  }
  return nullptr;
}

// A hand-made plan for T10 (ten thrusters, no ACS): three samples, zero torque.
cp::Plan handMadeT10Plan() {
  const cp::ThrusterLayout t10 = cp::ThrusterLayout::t10();
  cp::Plan plan;
  plan.status = cp::PlanStatus::Planned;
  for (int k = 0; k < 3; ++k) {
    cp::TrajectoryPoint p;
    p.t = 10.0 * k;
    p.state.x = Eigen::Vector3d(0.1 * k, -0.2 * k, 0.05 * k);
    p.state.v = Eigen::Vector3d(0.01, -0.02, 0.005);
    p.state.w = Eigen::Vector3d(0.0, 0.0, 0.001 * k);
    p.wrench.force = Eigen::Vector3d(0.001 * k, 0.0, 0.0);
    plan.trajectory.points.push_back(p);
  }
  plan.trajectory.commands = Eigen::MatrixXd::Zero(t10.actuatorCount(), 3);
  plan.trajectory.commands(3, 1) = 0.004;
  plan.waypoints = Eigen::Matrix3Xd::Zero(3, 1);
  plan.waypoints.col(0) = Eigen::Vector3d(0.1, -0.2, 0.05);
  cp::CrossEntropyStatistics st;
  st.iteration = 0;
  st.bestCost = 2.0;
  st.eliteThreshold = 3.0;
  plan.iterations.push_back(st);
  return plan;
}

}  // namespace

class PlotsTest : public QObject {
  Q_OBJECT

 private:
  cs::Scenario scenario_;
  cp::Plan plan_;
  std::unique_ptr<cp::ThrusterLayout> layout_;
  cw::PlanSeries series_;

 private slots:
  void initTestCase() {
    // A short real plan of the default scenario (ACS+Z, five boxes). Two iterations of 60
    // samples rarely find a feasible plan; the least-violating one still has a trajectory.
    scenario_ = cs::loadBuiltinScenario("reconfiguration-acsz").scenario;
    scenario_.planner.samples = 60;
    scenario_.planner.iterations = 2;
    scenario_.planner.threads = 2;
    const cs::ScenarioProblem sp = cs::makePlanningProblem(scenario_);
    plan_ = cp::plan(sp.problem);
    layout_ = std::make_unique<cp::ThrusterLayout>(sp.problem.layout);
    QVERIFY(!plan_.trajectory.points.empty());
    series_ = cw::planSeries(plan_, *layout_);
  }

  void planSeriesCopiesTheTrajectory() {
    const cp::SampledTrajectory& traj = plan_.trajectory;
    const int n = static_cast<int>(traj.points.size());
    QCOMPARE(series_.sampleCount(), n);
    QCOMPARE(series_.position.cols(), n);
    QCOMPARE(series_.velocity.cols(), n);
    QCOMPARE(series_.omega.cols(), n);
    QCOMPARE(series_.torque.cols(), n);
    QCOMPARE(series_.force.cols(), n);
    QCOMPARE(series_.commands.rows(), layout_->actuatorCount());
    QCOMPARE(series_.commands.cols(), n);
    QCOMPARE(series_.actuatorNames, layout_->actuatorNames());
    QCOMPARE(series_.actuatorNames.front(), std::string("thruster_z"));
    QCOMPARE(series_.thrusterCount, 1);
    QVERIFY(series_.hasAcs());
    QVERIFY(series_.hasTorque());
    QCOMPARE(series_.iterations.size(), std::size_t{2});
    QCOMPARE(series_.waypoints.cols(), 4);
    for (int k : {0, n / 2, n - 1}) {
      const cp::TrajectoryPoint& p = traj.points[k];
      QCOMPARE(series_.t[k], p.t);
      QVERIFY(series_.position.col(k) == p.state.x);
      QVERIFY(series_.velocity.col(k) == p.state.v);
      QVERIFY(series_.omega.col(k) == p.state.w);
      QVERIFY(series_.torque.col(k) == p.wrench.torque);
      QVERIFY(series_.force.col(k) == p.wrench.force);
      QVERIFY(series_.commands.col(k) == traj.commands.col(k));
    }
  }

  void planSeriesRejectsAnotherLayout() {
    QVERIFY_THROWS_EXCEPTION(cp::InvalidInput, cw::planSeries(plan_, cp::ThrusterLayout::t10()));
  }

  void handMadePlanWithoutTorqueHasNoTorquePlot() {
    const cw::PlanSeries s = cw::planSeries(handMadeT10Plan(), cp::ThrusterLayout::t10());
    QCOMPARE(s.thrusterCount, 10);
    QVERIFY(!s.hasAcs());
    QVERIFY(!s.hasTorque());
    const std::vector<cw::PlotKind> kinds = cw::availablePlotKinds(s);
    QVERIFY(std::find(kinds.begin(), kinds.end(), cw::PlotKind::Torque) == kinds.end());
    QCOMPARE(kinds.size(), std::size_t{5});
    std::unique_ptr<QChart> thrust(cw::makeChart(cw::PlotKind::Thrust, s));
    QCOMPARE(thrust->series().size(), 10);
    QLineSeries* t4 = lineSeriesNamed(thrust.get(), "t4");
    QVERIFY(t4 != nullptr);
    QCOMPARE(t4->count(), 3);
    QCOMPARE(t4->at(1), QPointF(10.0, 0.004));
    // The same layout with torque from its thrusters does get a torque plot.
    cp::Plan turning = handMadeT10Plan();
    turning.trajectory.points[1].wrench.torque = Eigen::Vector3d(0.0, 1e-5, 0.0);
    const cw::PlanSeries withTorque = cw::planSeries(turning, cp::ThrusterLayout::t10());
    QVERIFY(withTorque.hasTorque());
    std::unique_ptr<QChart> torque(cw::makeChart(cw::PlotKind::Torque, withTorque));
    QCOMPARE(torque->series().size(), 3);
    QVERIFY(axisTitle(torque.get(), Qt::Vertical).contains("[N·m]"));
  }

  void titlesAndFileNames() {
    QCOMPARE(cw::plotFileName(cw::PlotKind::Path), QString("path.png"));
    QCOMPARE(cw::plotFileName(cw::PlotKind::Thrust), QString("thrust.png"));
    QCOMPARE(cw::plotFileName(cw::PlotKind::Torque), QString("torque.png"));
    QCOMPARE(cw::plotFileName(cw::PlotKind::Velocity), QString("velocity.png"));
    QCOMPARE(cw::plotFileName(cw::PlotKind::AngularVelocity), QString("angular_velocity.png"));
    QCOMPARE(cw::plotFileName(cw::PlotKind::Convergence), QString("convergence.png"));
    for (cw::PlotKind k : cw::allPlotKinds()) {
      QVERIFY(!cw::plotTitle(k).isEmpty());
    }
  }

  void everyKindHasItsSeriesAndAxes() {
    struct Expect {
      cw::PlotKind kind;
      int series;
      QString x;
      QString yUnit;
    };
    int fallback = 0;
    for (const cp::CrossEntropyStatistics& st : plan_.iterations) {
      fallback += st.infeasible ? 1 : 0;
    }
    const Expect expected[] = {
        {cw::PlotKind::Path, 5 + 4, "x [m]", "[m]"},  // 5 box outlines, path, wps, start, goal
        {cw::PlotKind::Thrust, 1, "time [s]", "[N]"},
        {cw::PlotKind::Torque, 3, "time [s]", "[N·m]"},
        {cw::PlotKind::Velocity, 4, "time [s]", "[m/s]"},
        {cw::PlotKind::AngularVelocity, 4, "time [s]", "[rad/s]"},
        {cw::PlotKind::Convergence, fallback > 0 ? 3 : 2, "iteration", "cost"},
    };
    for (const Expect& e : expected) {
      std::unique_ptr<QChart> chart(cw::makeChart(e.kind, series_, &scenario_));
      QVERIFY(chart != nullptr);
      QCOMPARE(chart->series().size(), e.series);
      QCOMPARE(axisTitle(chart.get(), Qt::Horizontal), e.x);
      QVERIFY2(axisTitle(chart.get(), Qt::Vertical).contains(e.yUnit),
               qPrintable(axisTitle(chart.get(), Qt::Vertical)));
      QVERIFY(chart->title().contains("reconfiguration-acsz"));
      QVERIFY(chart->legend()->isVisible());
      QCOMPARE(chart->backgroundBrush().color(), QColor(Qt::white));
    }
    // Without a scenario the path chart has no obstacles.
    std::unique_ptr<QChart> bare(cw::makeChart(cw::PlotKind::Path, series_));
    QCOMPARE(bare->series().size(), 4);
  }

  void seriesValuesAreTheTrajectorys() {
    std::unique_ptr<QChart> thrust(cw::makeChart(cw::PlotKind::Thrust, series_));
    QLineSeries* s = lineSeriesNamed(thrust.get(), "thruster_z");
    QVERIFY(s != nullptr);
    QCOMPARE(s->count(), series_.sampleCount());
    const int k = series_.sampleCount() / 3;
    QCOMPARE(s->at(k).x(), series_.t[k]);
    QCOMPARE(s->at(k).y(), series_.commands(0, k));

    std::unique_ptr<QChart> torque(cw::makeChart(cw::PlotKind::Torque, series_));
    for (int i = 0; i < 3; ++i) {
      QLineSeries* acs =
          lineSeriesNamed(torque.get(), QString::fromStdString(series_.actuatorNames[1 + i]));
      QVERIFY(acs != nullptr);
      QCOMPARE(acs->at(k).y(), series_.commands(1 + i, k));
    }

    std::unique_ptr<QChart> v(cw::makeChart(cw::PlotKind::Velocity, series_));
    QLineSeries* speed = lineSeriesNamed(v.get(), "speed ‖v‖");
    QVERIFY(speed != nullptr);
    QVERIFY(std::abs(speed->at(k).y() - series_.velocity.col(k).norm()) < 1e-15);
    QLineSeries* vy = lineSeriesNamed(v.get(), "y");
    QCOMPARE(vy->at(k).y(), series_.velocity(1, k));

    std::unique_ptr<QChart> path(cw::makePathChart(series_, nullptr, 0, 2));
    QLineSeries* line = lineSeriesNamed(path.get(), "path");
    QCOMPARE(line->at(k), QPointF(series_.position(0, k), series_.position(2, k)));
  }

  void pathProjectionsContainTheStartGoalAxis() {
    const auto p = cw::pathProjections(series_);  // start → goal is 1 m along x
    QCOMPARE(p[0][0], 0);
    QCOMPARE(p[1][0], 0);
    QVERIFY(p[0][1] != p[1][1]);
    QCOMPARE(cw::makePathCharts(series_, nullptr).size(), std::size_t{2});
    for (QChart* c : cw::makePathCharts(series_, nullptr)) {
      delete c;
    }
  }

  void pathChartKeepsOneScaleOnBothAxes() {
    std::unique_ptr<QChart> chart(cw::makePathChart(series_, &scenario_, 0, 1));
    cw::renderChartsData({chart.get()}, QSize(1200, 500), cw::ImageFormat::Png);
    const QRectF area = chart->plotArea();
    auto* ax = qobject_cast<QValueAxis*>(chart->axes(Qt::Horizontal).front());
    auto* ay = qobject_cast<QValueAxis*>(chart->axes(Qt::Vertical).front());
    QVERIFY(ax != nullptr && ay != nullptr);
    const double mx = (ax->max() - ax->min()) / area.width();   // m per pixel
    const double my = (ay->max() - ay->min()) / area.height();  // m per pixel
    QVERIFY2(std::abs(mx / my - 1.0) < 0.01, qPrintable(QString("%1 vs %2").arg(mx).arg(my)));
    // The whole path is in view.
    for (Eigen::Index k = 0; k < series_.position.cols(); ++k) {
      QVERIFY(series_.position(0, k) >= ax->min() && series_.position(0, k) <= ax->max());
      QVERIFY(series_.position(1, k) >= ay->min() && series_.position(1, k) <= ay->max());
    }
  }

  void tickLabelsAreRoundNumbers() {
    std::unique_ptr<QChart> chart(cw::makeChart(cw::PlotKind::Velocity, series_));
    auto* ay = qobject_cast<QCategoryAxis*>(chart->axes(Qt::Vertical).front());
    QVERIFY(ay != nullptr);
    const QStringList labels = ay->categoriesLabels();
    QVERIFY(labels.size() >= 3);
    QVERIFY(labels.contains("0"));  // velocities change sign: a tick at exactly zero
    for (const QString& l : labels) {
      QVERIFY2(!l.contains("e-1"), qPrintable(l));
    }
  }

  void rendersPng() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const QString path = dir.filePath("velocity.png");
    std::unique_ptr<QChart> chart(cw::makeChart(cw::PlotKind::Velocity, series_, &scenario_));
    cw::renderChart(chart.get(), path, QSize(900, 500));
    QImage image;
    QVERIFY(image.load(path, "PNG"));
    QCOMPARE(image.size(), QSize(900, 500));
    QCOMPARE(image.pixel(2, 2) & 0xffffff, 0xffffffu);  // white background
    QVERIFY(nonWhitePixels(image) > 900 * 500 / 100);   // text, axes, lines
    QCOMPARE(QDir(dir.path()).entryList(QDir::Files), QStringList{"velocity.png"});
  }

  void rendersChartsSideBySide() {
    QTemporaryDir dir;
    std::vector<QChart*> charts = cw::makePathCharts(series_, &scenario_);
    const QString path = dir.filePath("path.png");
    cw::renderCharts(charts, path, QSize(1000, 400));
    QImage image(path);
    QCOMPARE(image.size(), QSize(1000, 400));
    // Both halves carry a chart.
    QVERIFY(nonWhitePixels(image.copy(0, 0, 500, 400)) > 500 * 400 / 100);
    QVERIFY(nonWhitePixels(image.copy(500, 0, 500, 400)) > 500 * 400 / 100);
    for (QChart* c : charts) {
      delete c;
    }
  }

  void rendersSvg() {
    QTemporaryDir dir;
    const QString path = dir.filePath("thrust.svg");
    std::unique_ptr<QChart> chart(cw::makeChart(cw::PlotKind::Thrust, series_));
    cw::renderChart(chart.get(), path, QSize(800, 450));
    QFile f(path);
    QVERIFY(f.open(QIODevice::ReadOnly));
    const QByteArray svg = f.readAll();
    QVERIFY(svg.startsWith("<?xml"));
    QVERIFY(svg.contains("<svg"));
    QVERIFY(svg.contains("thruster_z"));  // the legend is text
    QVERIFY(svg.trimmed().endsWith("</svg>"));
    QSvgRenderer renderer(svg);  // Qt reads it back, with the requested size in its view box
    QVERIFY(renderer.isValid());
    QCOMPARE(renderer.viewBox(), QRect(0, 0, 800, 450));
  }

  void renderingIntoAnUnwritableDirectoryFailsCleanly() {
    QTemporaryDir dir;
    // A directory that cannot exist: its parent is a regular file.
    const QString blocker = dir.filePath("not-a-directory");
    {
      QFile f(blocker);
      QVERIFY(f.open(QIODevice::WriteOnly));
      f.write("x");
    }
    const QString path = blocker + "/path.png";
    std::unique_ptr<QChart> chart(cw::makeChart(cw::PlotKind::Velocity, series_));
    try {
      cw::renderChart(chart.get(), path, QSize(400, 300));
      QFAIL("renderChart wrote into a file");
    } catch (const cs::FileWriteError& e) {
      QVERIFY2(QString(e.what()).startsWith(path), e.what());
    }
    QVERIFY(!QFile::exists(path));
    QCOMPARE(QDir(dir.path()).entryList(QDir::Files | QDir::Hidden),
             QStringList{"not-a-directory"});
    // A missing directory is no better.
    QVERIFY_THROWS_EXCEPTION(
        cs::FileWriteError,
        cw::renderChart(chart.get(), dir.filePath("missing/x.png"), QSize(400, 300)));
  }

  void unsupportedSuffixAndSizeAreRefused() {
    QTemporaryDir dir;
    std::unique_ptr<QChart> chart(cw::makeChart(cw::PlotKind::Velocity, series_));
    QVERIFY_THROWS_EXCEPTION(cp::InvalidInput,
                             cw::renderChart(chart.get(), dir.filePath("v.jpg"), QSize(400, 300)));
    QVERIFY_THROWS_EXCEPTION(cp::InvalidInput,
                             cw::renderChart(chart.get(), dir.filePath("v.png"), QSize(0, 300)));
    QVERIFY(QDir(dir.path()).entryList(QDir::Files | QDir::Hidden).isEmpty());
  }

  void aChartShownInAViewGoesBackToIt() {
    std::unique_ptr<QChartView> view =
        std::make_unique<QChartView>(cw::makeChart(cw::PlotKind::Velocity, series_));
    view->resize(640, 400);
    view->show();
    QVERIFY(QTest::qWaitForWindowExposed(view.get()));
    QChart* chart = view->chart();
    QGraphicsScene* scene = chart->scene();
    QVERIFY(scene != nullptr);
    const QRectF before = chart->geometry();
    QCOMPARE(before.size(), QSizeF(640, 400));
    const QByteArray png = cw::renderChartsData({chart}, QSize(300, 200), cw::ImageFormat::Png);
    QVERIFY(QImage::fromData(png, "PNG").size() == QSize(300, 200));
    QCOMPARE(chart->scene(), scene);
    QCOMPARE(chart->geometry(), before);
  }

  void convexHullAndMeshSection() {
    std::vector<Eigen::Vector2d> pts{{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5, 0.5}, {0.2, 0.7}};
    const cw::Polyline2 hull = cw::convexHull(pts);
    QCOMPARE(hull.size(), std::size_t{5});  // 4 corners, closed
    QVERIFY(hull.front() == hull.back());

    // A 2 × 1 × 1 box cut through its middle along z: the 2 × 1 rectangle.
    const cs::TriangleMesh box = cs::makeBoxMesh(Eigen::Vector3d(2.0, 1.0, 1.0));
    const std::vector<cw::Polyline2> cut = cw::meshSection(box, 0, 1, 2, 0.1);
    QCOMPARE(cut.size(), std::size_t{1});
    QVERIFY(cut[0].front().isApprox(cut[0].back()));  // one closed loop
    double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
    for (const Eigen::Vector2d& p : cut[0]) {
      x0 = std::min(x0, p.x());
      x1 = std::max(x1, p.x());
      y0 = std::min(y0, p.y());
      y1 = std::max(y1, p.y());
    }
    QCOMPARE(x0, -1.0);
    QCOMPARE(x1, 1.0);
    QCOMPARE(y0, -0.5);
    QCOMPARE(y1, 0.5);
    QVERIFY(cw::meshSection(box, 0, 1, 2, 0.7).empty());  // above the box
  }

  void obstacleOutlines() {
    cs::ObstacleSpec o;
    o.name = "b";
    o.shape = cs::ObstacleSpec::Shape::Box;
    o.size = Eigen::Vector3d(0.4, 0.2, 0.1);
    o.position = Eigen::Vector3d(1.0, 2.0, 3.0);
    o.orientation =
        Eigen::Quaterniond(Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()));
    const cw::ObstacleOutline top = cw::obstacleOutline(o, 0, 1, 0.0);
    QVERIFY(!top.section);
    QCOMPARE(top.polylines.size(), std::size_t{1});
    double w = 0, h = 0;
    for (const Eigen::Vector2d& p : top.polylines[0]) {
      w = std::max(w, std::abs(p.x() - 1.0));
      h = std::max(h, std::abs(p.y() - 2.0));
    }
    QVERIFY(std::abs(w - 0.1) < 1e-12);  // turned a quarter: the 0.4 m side along y
    QVERIFY(std::abs(h - 0.2) < 1e-12);

    cs::ObstacleSpec m;
    m.name = "missing";
    m.shape = cs::ObstacleSpec::Shape::Mesh;
    m.meshResolved = "/nonexistent/nothing.stl";
    const cw::ObstacleOutline none = cw::obstacleOutline(m, 0, 2, 0.0);
    QVERIFY(none.section);
    QVERIFY(none.polylines.empty());
    QVERIFY(QString::fromStdString(none.problem).contains("nothing.stl"));

    // A section plane that passes under a body (a path below an asteroid): the outline of
    // its projection instead, spanning the body's projected extents.
    cs::ObstacleSpec body;
    body.name = "body";
    body.shape = cs::ObstacleSpec::Shape::Mesh;
    body.meshResolved = CUBEPLAN_TEST_DATA "/Spider_binary.stl";
    body.scale = 0.01;
    body.position = Eigen::Vector3d(0.0, 0.0, 10.0);
    const cs::TriangleMesh mesh = cs::importMesh(body.meshResolved, body.scale).mesh;
    Eigen::AlignedBox3d bounds;
    for (const Eigen::Vector3d& v : mesh.vertices) {
      bounds.extend(v + body.position);
    }
    const double below = bounds.min().y() - 1.0;  // the x–z plane at y = below misses it
    const cw::ObstacleOutline missed = cw::obstacleOutline(body, 0, 2, below);
    QVERIFY(missed.sectionMissed);
    QVERIFY(!missed.section);
    QCOMPARE(missed.polylines.size(), std::size_t{1});
    Eigen::AlignedBox2d hull;
    for (const Eigen::Vector2d& p : missed.polylines[0]) {
      hull.extend(p);
    }
    QVERIFY(std::abs(hull.min().x() - bounds.min().x()) < 1e-9);
    QVERIFY(std::abs(hull.max().x() - bounds.max().x()) < 1e-9);
    QVERIFY(std::abs(hull.min().y() - bounds.min().z()) < 1e-9);
    QVERIFY(std::abs(hull.max().y() - bounds.max().z()) < 1e-9);
    // Through the body: a section as before.
    const cw::ObstacleOutline cut = cw::obstacleOutline(body, 0, 2, bounds.center().y());
    QVERIFY(cut.section && !cut.sectionMissed && !cut.polylines.empty());
  }

  void studyChart() {
    std::vector<cw::CostCurve> curves{{"N = 250", {1, 2, 3}, {0.1, 0.2, 0.3}, {1.5, 1.2, 1.1}},
                                      {"N = 1000", {1, 2, 3}, {0.4, 0.8, 1.2}, {1.3, 1.05, 1.0}}};
    std::unique_ptr<QChart> byIteration(
        cw::makeCostStudyChart(curves, cw::StudyAxis::Iteration, "t", "normalised cost"));
    std::unique_ptr<QChart> byTime(
        cw::makeCostStudyChart(curves, cw::StudyAxis::Runtime, "t", "normalised cost"));
    QCOMPARE(byIteration->series().size(), 2);
    QCOMPARE(axisTitle(byIteration.get(), Qt::Horizontal), QString("iteration"));
    QCOMPARE(axisTitle(byTime.get(), Qt::Horizontal), QString("mean wall time [s]"));
    auto* s = qobject_cast<QLineSeries*>(byTime->series()[1]);
    QCOMPARE(s->name(), QString("N = 1000"));
    QCOMPARE(s->at(2), QPointF(1.2, 1.0));
  }
};

QTEST_MAIN(PlotsTest)
#include "test_plots.moc"
