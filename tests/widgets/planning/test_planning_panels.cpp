// The planning panels on the offscreen platform: planner settings, playback, results and
// convergence.
#include <QApplication>
#include <QChart>
#include <QCheckBox>
#include <QComboBox>
#include <QDir>
#include <QDoubleSpinBox>
#include <QElapsedTimer>
#include <QLabel>
#include <QLegend>
#include <QLegendMarker>
#include <QLineEdit>
#include <QLineSeries>
#include <QLogValueAxis>
#include <QProgressBar>
#include <QPushButton>
#include <QScatterSeries>
#include <QSignalSpy>
#include <QSlider>
#include <QSpinBox>
#include <QTabWidget>
#include <QTableWidget>
#include <QTest>
#include <QValueAxis>
#include <cmath>
#include <limits>
#include <memory>

#include "scene/problem.hpp"
#include "scene/scenario.hpp"
#include "widgets/planning/convergence_chart.hpp"
#include "widgets/planning/planner_panel.hpp"
#include "widgets/planning/planner_runner.hpp"
#include "widgets/planning/playback_bar.hpp"
#include "widgets/planning/results_panel.hpp"

using cubeplan::planner::CrossEntropyStatistics;
using cubeplan::scene::Scenario;
using namespace cubeplan::widgets;

namespace {

constexpr int kPlanTimeoutMs = 120000;

Scenario acsz(int samples, int iterations, std::uint64_t seed = 1) {
  Scenario s = cubeplan::scene::loadBuiltinScenario("reconfiguration-acsz").scenario;
  s.planner.samples = samples;
  s.planner.iterations = iterations;
  s.planner.seed = seed;
  return s;
}

/// A plan computed on this thread, packaged as the runner would.
std::shared_ptr<const PlanResult> planNow(const Scenario& s) {
  const cubeplan::scene::ScenarioProblem sp = cubeplan::scene::makePlanningProblem(s);
  return std::make_shared<const PlanResult>(
      PlanResult{s, cubeplan::planner::plan(sp.problem), sp.problem.layout, sp.warnings, 0.0, {}});
}

/// Saves a picture of `w` when CUBEPLAN_PLANNING_SCREENSHOTS names a directory.
void screenshot(QWidget& w, const char* name) {
  const QString dir = qEnvironmentVariable("CUBEPLAN_PLANNING_SCREENSHOTS");
  if (!dir.isEmpty()) {
    QDir().mkpath(dir);
    QTest::qWait(50);  // deferred layouts and deletions (charts) first
    w.grab().save(dir + QLatin1Char('/') + QLatin1String(name) + QStringLiteral(".png"));
  }
}

template <class T>
T* child(QWidget& w, const char* name) {
  T* c = w.findChild<T*>(QString::fromLatin1(name));
  if (c == nullptr) {
    qFatal("no child %s", name);
  }
  return c;
}

}  // namespace

class PlanningPanelsTest : public QObject {
  Q_OBJECT

 private slots:
  void initTestCase() { registerPlanningMetaTypes(); }

  // setSettings → settings() gives back exactly what was set (fixed and free horizons,
  // fixed K and adaptive, a seed above 2⁶³), without emitting settingsEdited.
  void plannerPanelRoundTripsSettings() {
    PlannerPanel panel;
    QSignalSpy edited(&panel, &PlannerPanel::settingsEdited);
    QVERIFY(panel.settings() == PlannerSettings{});  // starts at the scenario defaults

    PlannerSettings a;
    a.planner.samples = 250;
    a.planner.eliteFraction = 0.15;
    a.planner.waypoints = 6;
    a.planner.components = 3;
    a.planner.maxComponents = 7;
    a.planner.iterations = 11;
    a.planner.klTolerance = 2.5e-5;
    a.planner.smoothing = 0.55;
    a.planner.seed = 18446744073709551557ull;  // the largest 64-bit prime
    a.planner.threads = 3;
    a.planner.controlStep = 0.25;
    a.horizon.free = false;
    a.horizon.duration = 240.5;
    panel.setSettings(a);
    QVERIFY(panel.settings() == a);

    PlannerSettings b = a;
    b.planner.components = 0;  // adaptive
    b.planner.maxComponents = 5;
    b.planner.klTolerance = 0.0;
    b.planner.seed = 0;
    b.horizon.free = true;
    b.horizon.min = 60.0;
    b.horizon.duration = 200.0;
    b.horizon.max = 600.0;
    b.planner.controlStep = 1.5;
    panel.setSettings(b);
    const PlannerSettings got = panel.settings();
    QVERIFY(got == b);
    QCOMPARE(got.horizon.min, 60.0);
    QCOMPARE(got.horizon.max, 600.0);
    QCOMPARE(got.planner.components, 0);
    QVERIFY(child<QCheckBox>(panel, "adaptive")->isChecked());
    QVERIFY(!child<QSpinBox>(panel, "components")->isEnabled());
    QVERIFY(child<QSpinBox>(panel, "maxComponents")->isEnabled());
    QCOMPARE(edited.count(), 0);
    screenshot(panel, "planner-panel-free-horizon");

    panel.setSettings(a);
    QVERIFY(panel.settings() == a);
    QVERIFY(!child<QDoubleSpinBox>(panel, "horizonMin")->isEnabled());
    QCOMPARE(edited.count(), 0);
    screenshot(panel, "planner-panel");
  }

  // A user edit emits settingsEdited once, with the new value; the widgets keep the
  // values the format accepts (K ≤ ⌈ρN⌉, h ≤ T).
  void plannerPanelEditsAreValidated() {
    PlannerPanel panel;
    PlannerSettings s;
    s.planner.samples = 100;
    s.planner.eliteFraction = 0.1;
    s.planner.components = 4;
    s.horizon.duration = 300.0;
    s.planner.controlStep = 0.5;
    panel.setSettings(s);
    QSignalSpy edited(&panel, &PlannerPanel::settingsEdited);

    auto* samples = child<QSpinBox>(panel, "samples");
    samples->setValue(30);  // elite ⌈0.1·30⌉ = 3 < K = 4: K follows
    QCOMPARE(edited.count(), 1);
    PlannerSettings e = edited.last().first().value<PlannerSettings>();
    QCOMPARE(e.planner.samples, 30);
    QCOMPARE(e.planner.components, 3);
    QCOMPARE(child<QSpinBox>(panel, "components")->maximum(), 3);

    child<QDoubleSpinBox>(panel, "duration")->setValue(0.2);  // T below h: h follows
    QCOMPARE(edited.count(), 2);
    e = edited.last().first().value<PlannerSettings>();
    QCOMPARE(e.horizon.duration, 0.2);
    QVERIFY(e.planner.controlStep <= 0.2);

    auto* seed = child<QLineEdit>(panel, "seed");
    int pos = 0;
    QString text = QStringLiteral("18446744073709551616");  // 2⁶⁴: out of range
    QCOMPARE(seed->validator()->validate(text, pos), QValidator::Invalid);
    text = QStringLiteral("-1");
    QCOMPARE(seed->validator()->validate(text, pos), QValidator::Invalid);
    seed->setText(QStringLiteral("42"));
    emit seed->editingFinished();
    QCOMPARE(edited.count(), 3);
    QCOMPARE(edited.last().first().value<PlannerSettings>().planner.seed, 42u);

    auto* kl = child<QDoubleSpinBox>(panel, "klTolerance");
    QCOMPARE(kl->valueFromText(QStringLiteral("1e-05")), 1e-5);
    kl->setValue(1e-3);
    kl->stepBy(-2);  // decades
    QCOMPARE(kl->value(), 1e-5);

    QVERIFY(!child<QSpinBox>(panel, "samples")->toolTip().isEmpty());
    QVERIFY(child<QDoubleSpinBox>(panel, "controlStep")->toolTip().contains(QStringLiteral("s")));
  }

  // Plan and Stop follow the runner; the progress bar and labels show the run.
  void plannerPanelFollowsTheRunner() {
    PlannerRunner runner;
    PlannerPanel panel;
    panel.connectRunner(&runner);
    const Scenario s = acsz(60, 3);
    panel.setSettings({s.planner, s.horizon});
    connect(&panel, &PlannerPanel::planRequested, &runner, [&] { runner.start(s); });
    QSignalSpy finished(&runner, &PlannerRunner::finished);
    auto* plan = child<QPushButton>(panel, "plan");
    auto* stop = child<QPushButton>(panel, "stop");
    QVERIFY(plan->isEnabled());
    QVERIFY(!stop->isEnabled());  // Stop only while running
    QTest::mouseClick(plan, Qt::LeftButton);
    QVERIFY(runner.isRunning());
    QVERIFY(panel.isRunning());
    QVERIFY(!plan->isEnabled());
    QVERIFY(stop->isEnabled());
    QCOMPARE(child<QProgressBar>(panel, "progress")->maximum(), 3);
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, kPlanTimeoutMs);
    const auto r = finished.first().first().value<std::shared_ptr<const PlanResult>>();
    QVERIFY(plan->isEnabled());
    QVERIFY(!stop->isEnabled());
    QCOMPARE(child<QProgressBar>(panel, "progress")->value(),
             static_cast<int>(r->plan.iterations.size()));
    QVERIFY(child<QLabel>(panel, "elapsed")->text().endsWith(QStringLiteral(" s")));
    QVERIFY(child<QLabel>(panel, "feasibleFraction")->text().endsWith(QStringLiteral("%")));
    QVERIFY(!child<QLabel>(panel, "status")->text().isEmpty());
    screenshot(panel, "planner-panel-finished");
  }

  // A failure shows in the status line and as a dialog naming the field.
  void plannerPanelShowsFailures() {
    PlannerRunner runner;
    PlannerPanel panel;
    panel.connectRunner(&runner);
    QSignalSpy failed(&runner, &PlannerRunner::failed);
    QVERIFY(runner.start(
        cubeplan::scene::loadScenario(CUBEPLAN_TEST_DATA "/scenarios/start-inside.json").scenario));
    QTRY_COMPARE_WITH_TIMEOUT(failed.count(), 1, kPlanTimeoutMs);
    QVERIFY(child<QLabel>(panel, "status")->text().contains(QStringLiteral("start.position")));
    auto* box = panel.findChild<QWidget*>(QStringLiteral("planningError"));
    QVERIFY(box != nullptr);
    QVERIFY(box->isVisible());
    QVERIFY(child<QPushButton>(panel, "plan")->isEnabled());
  }

  // Playback: every emitted time is within [0, T]; playing runs to T and stops there.
  void playbackBarStaysWithinThePlan() {
    PlaybackBar bar;
    QSignalSpy times(&bar, &PlaybackBar::timeChanged);
    QVERIFY(!bar.isEnabled());  // nothing to play yet
    QCOMPARE(bar.speed(), 10.0);
    bar.setDuration(30.0);
    QVERIFY(bar.isEnabled());
    bar.setTime(-5.0);
    QCOMPARE(bar.time(), 0.0);
    bar.setTime(1e9);
    QCOMPARE(bar.time(), 30.0);
    bar.setTime(12.5);
    QCOMPARE(bar.time(), 12.5);
    auto* slider = child<QSlider>(bar, "slider");
    slider->setValue(slider->maximum());
    QCOMPARE(bar.time(), 30.0);
    slider->setValue(slider->maximum() / 2);
    QCOMPARE(bar.time(), 15.0);

    bar.setSpeed(100.0);
    QCOMPARE(bar.speed(), 100.0);
    bar.setTime(0.0);
    times.clear();
    bar.play();
    QVERIFY(bar.isPlaying());
    QTRY_VERIFY_WITH_TIMEOUT(!bar.isPlaying(), 30000);  // 30 s at 100×: ~0.3 s
    QVERIFY(times.count() >= 2);
    double previous = 0.0;
    for (const QList<QVariant>& t : times) {
      const double v = t.first().toDouble();
      QVERIFY(v >= 0.0 && v <= 30.0);
      QVERIFY(v >= previous);  // forward only while playing
      previous = v;
    }
    QCOMPARE(times.last().first().toDouble(), 30.0);
    QCOMPARE(bar.time(), 30.0);

    bar.play();  // at the end: starts over
    QVERIFY(bar.time() < 30.0);
    bar.pause();
    QVERIFY(!bar.isPlaying());
    bar.setDuration(10.0);  // a shorter plan: the time moves into it
    QVERIFY(bar.time() >= 0.0 && bar.time() <= 10.0);
    screenshot(bar, "playback-bar");
  }

  // A new result keeps the tab shown; a failed result and an out-of-date one say so
  // above the tabs, in words (a collision with its clearance).
  void resultsPanelKeepsTheTabAndFlagsFailedOrStaleResults() {
    const auto planned = planNow(acsz(60, 2));
    QVERIFY(!planned->plan.trajectory.points.empty());
    PlanResult good = *planned;
    good.plan.status = cubeplan::planner::PlanStatus::Planned;
    good.plan.violation = 0.0;
    PlanResult bad = *planned;
    bad.plan.status = cubeplan::planner::PlanStatus::Cancelled;
    bad.plan.violation = 0.5;
    bad.plan.minClearance = -0.22;
    ResultsPanel panel;
    panel.resize(700, 500);
    auto* tabs = child<QTabWidget>(panel, "tabs");
    auto* banner = child<QLabel>(panel, "banner");
    panel.setResult(std::make_shared<const PlanResult>(good));
    QCOMPARE(tabs->currentIndex(), 0);  // the first plot for a first result
    QVERIFY(banner->isHidden());
    tabs->setCurrentIndex(2);
    const QString shown = tabs->tabText(2);
    panel.setResult(std::make_shared<const PlanResult>(good));  // a re-plan
    QCOMPARE(tabs->tabText(tabs->currentIndex()), shown);

    panel.setStale(true);
    QVERIFY(panel.isStale());
    QVERIFY(!banner->isHidden());
    QVERIFY2(banner->text().startsWith("Out of date"), qPrintable(banner->text()));
    panel.setStale(false);
    QVERIFY(banner->isHidden());

    panel.setResult(std::make_shared<const PlanResult>(bad));
    QCOMPARE(tabs->tabText(tabs->currentIndex()), shown);
    QVERIFY(!banner->isHidden());
    QVERIFY2(banner->text().contains("not a plan to fly"), qPrintable(banner->text()));
    QVERIFY2(banner->text().contains("collides with an obstacle (clearance -0.220 m)"),
             qPrintable(banner->text()));
    QVERIFY(child<QLabel>(panel, "summary")->text().contains("collides"));
    screenshot(panel, "results-failed");
    panel.clear();
    QVERIFY(banner->isHidden());
  }

  // The metrics table holds the plan's values; plots and cursor follow the plan.
  void resultsPanelShowsThePlan() {
    const auto r = planNow(acsz(60, 3));
    QVERIFY(!r->plan.trajectory.points.empty());
    ResultsPanel panel;
    panel.resize(900, 600);
    QElapsedTimer building;
    building.start();
    panel.setResult(r);
    qInfo("setResult (4 charts of %d samples, table) took %lld ms on the GUI thread",
          static_cast<int>(r->plan.trajectory.points.size()), building.elapsed());
    QTableWidget* t = panel.metricsTable();
    const cubeplan::planner::Metrics& m = r->plan.metrics;
    const auto value = [t](int row) { return t->item(row, 0)->data(Qt::UserRole).toDouble(); };
    QCOMPARE(value(ResultsPanel::DeltaV), m.deltaV);
    QCOMPARE(value(ResultsPanel::AngularMomentumChange), m.angularMomentumChange);
    QCOMPARE(value(ResultsPanel::Fuel), m.fuel);
    QCOMPARE(value(ResultsPanel::Duration), m.duration);
    QCOMPARE(value(ResultsPanel::MinClearance), r->plan.minClearance);
    QCOMPARE(value(ResultsPanel::PeakThrust), m.peakThrust);
    QCOMPARE(value(ResultsPanel::PeakTorque), m.peakTorque);
    QCOMPARE(value(ResultsPanel::PeakRate), m.peakRate);
    QCOMPARE(value(ResultsPanel::PeakSpeed), m.peakSpeed);
    QCOMPARE(value(ResultsPanel::Cost), r->plan.cost);
    QCOMPARE(t->item(ResultsPanel::DeltaV, 0)->text(), QString::number(m.deltaV, 'g', 6));
    QVERIFY(t->verticalHeaderItem(ResultsPanel::DeltaV)->text().contains(QStringLiteral("[m/s]")));
    QVERIFY(t->verticalHeaderItem(ResultsPanel::Fuel)->text().contains(QStringLiteral("[N·s]")));

    // ACS+Z: one thruster and the ACS: thrust, torque, velocity, angular velocity.
    const std::vector<QChart*> charts = panel.charts();
    QCOMPARE(static_cast<int>(charts.size()), 4);
    auto* tabs = child<QTabWidget>(panel, "tabs");
    QCOMPARE(tabs->count(), 5);
    QCOMPARE(tabs->tabText(4), QStringLiteral("Metrics"));

    panel.setCursorTime(120.0);
    QCOMPARE(panel.cursorTime(), 120.0);
    for (QChart* c : charts) {
      bool found = false;
      for (QAbstractSeries* s : c->series()) {
        auto* line = qobject_cast<QLineSeries*>(s);
        if (line != nullptr && line->name() == QStringLiteral("playback time")) {
          QCOMPARE(line->count(), 2);
          QCOMPARE(line->at(0).x(), 120.0);
          QCOMPARE(line->at(1).x(), 120.0);
          found = true;
        }
      }
      QVERIFY(found);
    }
    panel.setCursorTime(1e9);  // clamped to the plan
    QCOMPARE(panel.cursorTime(), r->plan.trajectory.points.back().t);
    tabs->setCurrentIndex(0);
    screenshot(panel, "results-thrust");
    tabs->setCurrentIndex(4);
    screenshot(panel, "results-metrics");

    panel.clear();
    QVERIFY(panel.charts().empty());
    QCOMPARE(tabs->count(), 1);
    QCOMPARE(t->item(ResultsPanel::DeltaV, 0)->text(), QStringLiteral("–"));
  }

  // Best cost and elite threshold per iteration; infinite costs are not drawn; the log
  // scale keeps the points.
  // An iteration whose elite was padded with infeasible samples: its γ is not on the γ
  // line (it may lie below the best cost) but a marked point of its own.
  void convergenceChartMarksPaddedElites() {
    ConvergenceChart chart;
    chart.resize(260, 300);  // a narrow dock
    const double best[] = {2.0, 1.5, 1.4};
    const double gamma[] = {0.7, 1.6, 1.45};  // iteration 1 padded: γ below the best cost
    for (int i = 0; i < 3; ++i) {
      CrossEntropyStatistics s;
      s.iteration = i;
      s.bestCost = best[i];
      s.eliteThreshold = gamma[i];
      s.infeasible = i == 0;
      chart.addIteration(s);
    }
    QCOMPARE(chart.eliteSeries()->count(), 2);
    QCOMPARE(chart.paddedSeries()->count(), 1);
    QCOMPARE(chart.paddedSeries()->at(0), QPointF(1.0, 0.7));
    QCOMPARE(chart.chart()->series().size(), 3);  // shown, with its legend entry
    QVERIFY(chart.paddedSeries()->name().contains("padded"));
    chart.setIterations(chart.iterations());  // rebuilt the same way
    QCOMPARE(chart.paddedSeries()->count(), 1);
    // Cost labels short enough for a narrow dock.
    auto* axis = qobject_cast<QValueAxis*>(chart.chart()->axes(Qt::Vertical).first());
    QCOMPARE(axis->labelFormat(), QStringLiteral("%.3g"));
    screenshot(chart, "convergence-padded-narrow");
    chart.setLogScale(true);  // the markers follow the new axis
    QCOMPARE(chart.paddedSeries()->attachedAxes().size(), 2);
    chart.setLogScale(false);
    chart.clear();
    QCOMPARE(chart.paddedSeries()->count(), 0);
    QCOMPARE(chart.chart()->series().size(), 2);
  }

  void convergenceChartDrawsIterations() {
    ConvergenceChart chart;
    chart.resize(500, 350);
    PlannerRunner runner;
    chart.connectRunner(&runner);
    const double inf = std::numeric_limits<double>::infinity();
    const double best[] = {inf, inf, 0.8, 0.5, 0.3, 0.29};
    const double elite[] = {1.2, 1.0, 0.9, 0.6, 0.35, 0.3};
    for (int i = 0; i < 6; ++i) {
      CrossEntropyStatistics s;
      s.iteration = i;
      s.bestCost = best[i];
      s.eliteThreshold = elite[i];
      chart.addIteration(s);
    }
    QCOMPARE(static_cast<int>(chart.iterations().size()), 6);
    auto series = chart.chart()->series();
    QCOMPARE(series.size(), 2);  // best, γ (no padded iteration)
    auto* bestSeries = qobject_cast<QLineSeries*>(series[0]);
    auto* eliteSeries = qobject_cast<QLineSeries*>(series[1]);
    QCOMPARE(bestSeries->count(), 4);  // iterations 3…6
    QCOMPARE(bestSeries->at(0), QPointF(3.0, 0.8));
    QCOMPARE(eliteSeries->count(), 6);
    screenshot(chart, "convergence-linear");

    chart.setLogScale(true);
    QVERIFY(child<QCheckBox>(chart, "logScale")->isChecked());
    QVERIFY(qobject_cast<QLogValueAxis*>(chart.chart()->axes(Qt::Vertical).first()) != nullptr);
    QCOMPARE(bestSeries->count(), 4);
    auto* axis = qobject_cast<QLogValueAxis*>(chart.chart()->axes(Qt::Vertical).first());
    QVERIFY(axis->min() <= 0.29 && axis->max() >= 1.2);
    screenshot(chart, "convergence-log");
    chart.setLogScale(false);
    QVERIFY(qobject_cast<QValueAxis*>(chart.chart()->axes(Qt::Vertical).first()) != nullptr);
    chart.clear();
    QCOMPARE(bestSeries->count(), 0);

    // Live: a run starts afresh and appends every iteration.
    QSignalSpy finished(&runner, &PlannerRunner::finished);
    chart.addIteration(CrossEntropyStatistics{});
    QVERIFY(runner.start(acsz(60, 3)));
    QVERIFY(chart.iterations().empty());
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, kPlanTimeoutMs);
    const auto r = finished.first().first().value<std::shared_ptr<const PlanResult>>();
    QCOMPARE(chart.iterations().size(), r->plan.iterations.size());
    screenshot(chart, "convergence-live");
  }
};

QTEST_MAIN(PlanningPanelsTest)
#include "test_planning_panels.moc"
