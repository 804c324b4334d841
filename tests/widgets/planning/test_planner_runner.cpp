// PlannerRunner: planning on a worker thread while the GUI thread keeps running.
#include <QElapsedTimer>
#include <QFile>
#include <QSignalSpy>
#include <QTest>
#include <QThread>
#include <QTimer>
#include <algorithm>
#include <memory>

#include "scene/scenario.hpp"
#include "widgets/planning/planner_runner.hpp"

using cubeplan::planner::CrossEntropyStatistics;
using cubeplan::planner::IterationPaths;
using cubeplan::planner::PlanStatus;
using cubeplan::scene::Scenario;
using cubeplan::widgets::PlannerRunner;
using cubeplan::widgets::PlanResult;

namespace {

constexpr int kPlanTimeoutMs = 120000;  // generous: the machine may be shared

Scenario acsz(int samples, int iterations, std::uint64_t seed = 1) {
  Scenario s = cubeplan::scene::loadBuiltinScenario("reconfiguration-acsz").scenario;
  s.planner.samples = samples;
  s.planner.iterations = iterations;
  s.planner.seed = seed;
  return s;
}

/// The calling thread's scheduler statistics (Linux /proc/thread-self/schedstat): time
/// on a CPU and time runnable but waiting for one, ns; -1 where unavailable.
struct SchedStat {
  qint64 running = -1;
  qint64 waiting = -1;
};
SchedStat schedStat() {
  QFile f(QStringLiteral("/proc/thread-self/schedstat"));
  if (!f.open(QIODevice::ReadOnly)) {
    return {};
  }
  const QList<QByteArray> fields = f.readAll().simplified().split(' ');
  bool ok1 = false, ok2 = false;
  if (fields.size() < 2) {
    return {};
  }
  const qint64 running = fields[0].toLongLong(&ok1);
  const qint64 waiting = fields[1].toLongLong(&ok2);
  return ok1 && ok2 ? SchedStat{running, waiting} : SchedStat{};
}

std::shared_ptr<const PlanResult> resultOf(const QSignalSpy& finished) {
  return finished.first().first().value<std::shared_ptr<const PlanResult>>();
}

}  // namespace

class PlannerRunnerTest : public QObject {
  Q_OBJECT

 private slots:
  void initTestCase() { cubeplan::widgets::registerPlanningMetaTypes(); }

  // The signal flow of one small run: started, progress for every iteration, at least
  // one iteration with the samples as trajectories, then finished with the plan.
  void smallRunDeliversIterationsAndFinishes() {
    PlannerRunner runner;
    QSignalSpy started(&runner, &PlannerRunner::started);
    QSignalSpy progress(&runner, &PlannerRunner::progress);
    QSignalSpy iteration(&runner, &PlannerRunner::iteration);
    QSignalSpy finished(&runner, &PlannerRunner::finished);
    QSignalSpy failed(&runner, &PlannerRunner::failed);
    const Scenario s = acsz(60, 3);
    QVERIFY(runner.start(s));
    QCOMPARE(started.count(), 1);
    QVERIFY(runner.isRunning());
    QTRY_COMPARE_WITH_TIMEOUT(finished.count() + failed.count(), 1, kPlanTimeoutMs);
    QCOMPARE(failed.count(), 0);
    QVERIFY(!runner.isRunning());
    const auto r = resultOf(finished);
    QVERIFY(r);
    QVERIFY(r->plan.status != PlanStatus::Cancelled);
    QCOMPARE(static_cast<int>(r->plan.iterations.size()), progress.count());
    QVERIFY(progress.count() >= 1 && progress.count() <= 3);
    QVERIFY(iteration.count() >= 1);
    const auto paths = iteration.last().first().value<std::shared_ptr<const IterationPaths>>();
    QVERIFY(paths);
    QCOMPARE(static_cast<int>(paths->samples.size()), 60);
    // Each sample drawn as the trajectory its waypoints produce: the position curve from
    // the start to the goal at kIterationPathPoints times, through the sample's waypoints.
    QCOMPARE(paths->samples.front().cols(), PlannerRunner::kIterationPathPoints);
    QCOMPARE(paths->best.cols(), PlannerRunner::kIterationPathPoints);
    for (const Eigen::Matrix3Xd& p : paths->samples) {
      QVERIFY((p.col(0) - s.start.x).norm() < 1e-9);
      QVERIFY((p.col(p.cols() - 1) - s.goal.position).norm() < 1e-9);
    }
    QCOMPARE(paths->statistics.iteration, progress.count() - 1);  // the latest one
    QVERIFY(!r->plan.trajectory.points.empty());
    QCOMPARE(r->layout.name(), s.vehicle.layout().name());
    QCOMPARE(r->scenario.planner.samples, 60);
  }

  // Settings that plan this scenario (those of the CLI test plan_reconfiguration_acsz):
  // the runner gives the same Planned result as the engine.
  void plansBuiltinScenario() {
    PlannerRunner runner;
    QSignalSpy iteration(&runner, &PlannerRunner::iteration);
    QSignalSpy finished(&runner, &PlannerRunner::finished);
    QVERIFY(runner.start(acsz(300, 6, 3)));
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, kPlanTimeoutMs);
    const auto r = resultOf(finished);
    QCOMPARE(r->plan.status, PlanStatus::Planned);
    QVERIFY(iteration.count() >= 1);
    QVERIFY(std::isfinite(r->plan.cost));
    QVERIFY(r->plan.minClearance >= r->scenario.constraints.clearance);
  }

  // Stop during a run: finished() arrives long before the iteration limit, with the
  // best plan so far (status Cancelled, or Planned when the optimizer had just ended).
  void stopReturnsBestSoFar() {
    PlannerRunner runner;
    QSignalSpy progress(&runner, &PlannerRunner::progress);
    QSignalSpy finished(&runner, &PlannerRunner::finished);
    Scenario s = acsz(400, 200);
    s.planner.klTolerance = 0.0;  // never converges by itself
    QVERIFY(runner.start(s));
    QTRY_VERIFY_WITH_TIMEOUT(progress.count() >= 2, kPlanTimeoutMs);
    QVERIFY(runner.isRunning());
    QElapsedTimer latency;
    qint64 latencyMs = -1;
    connect(&runner, &PlannerRunner::finished, this, [&] { latencyMs = latency.elapsed(); });
    latency.start();
    runner.stop();
    QVERIFY(runner.stopRequested());
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, kPlanTimeoutMs);
    qInfo("finished() arrived %lld ms after stop()", latencyMs);
    const auto r = resultOf(finished);
    QVERIFY(r->plan.status == PlanStatus::Cancelled || r->plan.status == PlanStatus::Planned);
    QVERIFY(static_cast<int>(r->plan.iterations.size()) < 200);
    QVERIFY(r->plan.iterations.size() >= 2);
    QVERIFY(!r->plan.trajectory.points.empty());  // samples were evaluated: a best exists
    QVERIFY(!runner.isRunning());
  }

  // A GUI that falls behind gets the latest iteration, not a queue of stale copies, and
  // still every iteration's statistics, in order.
  void slowGuiGetsOnlyTheLatestIteration() {
    PlannerRunner runner;
    QSignalSpy progress(&runner, &PlannerRunner::progress);
    QSignalSpy iteration(&runner, &PlannerRunner::iteration);
    QSignalSpy finished(&runner, &PlannerRunner::finished);
    Scenario s = acsz(60, 6);
    s.planner.klTolerance = 0.0;
    QVERIFY(runner.start(s));
    // The GUI thread is busy (no events processed) until the worker is done.
    QElapsedTimer busy;
    busy.start();
    while (runner.iterationsCompleted() < 6 && busy.elapsed() < kPlanTimeoutMs) {
      QThread::msleep(5);
    }
    QCOMPARE(runner.iterationsCompleted(), 6);
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, kPlanTimeoutMs);
    QCOMPARE(iteration.count(), 1);  // five intermediate copies were dropped
    const auto paths = iteration.first().first().value<std::shared_ptr<const IterationPaths>>();
    QCOMPARE(paths->statistics.iteration, 5);
    QCOMPARE(progress.count(), 6);
    for (int i = 0; i < progress.count(); ++i) {
      QCOMPARE(progress.at(i).first().value<CrossEntropyStatistics>().iteration, i);
    }
  }

  // Issue 4: every event is handled within 50 ms while planning. A 10 ms timer on the
  // GUI thread must never see a gap above 50 ms during a larger run, not counting the
  // time the GUI thread was ready to run but waited for a CPU (the kernel's run-queue
  // delay, /proc/thread-self/schedstat): on a shared, overloaded machine that delay is
  // other processes' doing, while this test is about the application never keeping its
  // own GUI thread from the event loop (blocking on the planner, copying in slots, …).
  void guiThreadStaysResponsive() {
    PlannerRunner runner;
    QSignalSpy iteration(&runner, &PlannerRunner::iteration);
    QSignalSpy finished(&runner, &PlannerRunner::finished);
    Scenario s = acsz(400, 20);
    s.planner.klTolerance = 0.0;
    QTimer timer;
    timer.setTimerType(Qt::PreciseTimer);
    timer.setInterval(10);
    QElapsedTimer clock;
    qint64 last = -1;
    SchedStat lastStat;
    qint64 maxGap = 0, maxOwnGap = 0, maxWait = 0, maxBusy = 0;
    int ticks = 0;
    connect(&timer, &QTimer::timeout, this, [&] {
      const qint64 now = clock.nsecsElapsed();
      const SchedStat stat = schedStat();
      if (last >= 0 && runner.isRunning()) {
        const qint64 gap = now - last;
        const bool known = stat.waiting >= 0 && lastStat.waiting >= 0;
        const qint64 waited = known ? stat.waiting - lastStat.waiting : 0;
        maxGap = std::max(maxGap, gap);
        maxWait = std::max(maxWait, waited);
        maxOwnGap = std::max(maxOwnGap, gap - waited);
        maxBusy = std::max(maxBusy, known ? stat.running - lastStat.running : 0);
        ++ticks;
      }
      last = now;
      lastStat = stat;
    });
    clock.start();
    timer.start();
    QVERIFY(runner.start(s));
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, kPlanTimeoutMs);
    timer.stop();
    qInfo(
        "planning took %.2f s, %d timer events while running, largest gap %.1f ms (wall), "
        "%.1f ms without run-queue delay (largest run-queue delay %.1f ms, largest CPU time "
        "of the GUI thread between two events %.2f ms), %d iteration signals",
        resultOf(finished)->elapsedSeconds, ticks, maxGap / 1e6, maxOwnGap / 1e6, maxWait / 1e6,
        maxBusy / 1e6, int(iteration.count()));
    QVERIFY(ticks >= 10);
    QVERIFY2(maxOwnGap <= 50'000'000,
             qPrintable(QStringLiteral("the GUI thread was kept from its event loop for %1 ms")
                            .arg(maxOwnGap / 1e6)));
  }

  // start() takes a copy: editing the scenario afterwards does not change the run.
  void editingTheSceneDuringARunDoesNotChangeIt() {
    Scenario edited = acsz(60, 3, 7);
    const Scenario untouched = edited;
    PlannerRunner a;
    QSignalSpy finishedA(&a, &PlannerRunner::finished);
    QVERIFY(a.start(edited));
    edited.planner.seed = 99;
    edited.planner.samples = 2;
    edited.goal.position.x() = -3.0;
    edited.obstacles.clear();
    QTRY_COMPARE_WITH_TIMEOUT(finishedA.count(), 1, kPlanTimeoutMs);

    PlannerRunner b;
    QSignalSpy finishedB(&b, &PlannerRunner::finished);
    QVERIFY(b.start(untouched));
    QTRY_COMPARE_WITH_TIMEOUT(finishedB.count(), 1, kPlanTimeoutMs);

    const auto ra = resultOf(finishedA);
    const auto rb = resultOf(finishedB);
    QCOMPARE(ra->plan.cost, rb->plan.cost);  // same seed, same problem: identical
    QCOMPARE(ra->plan.status, rb->plan.status);
    QCOMPARE(ra->scenario.obstacles.size(), untouched.obstacles.size());
    QCOMPARE(ra->scenario.goal.position.x(), untouched.goal.position.x());
  }

  // A start pose inside an obstacle: failed() names start.position; no finished().
  void invalidScenarioFailsNamingTheField() {
    const Scenario s =
        cubeplan::scene::loadScenario(CUBEPLAN_TEST_DATA "/scenarios/start-inside.json").scenario;
    PlannerRunner runner;
    QSignalSpy finished(&runner, &PlannerRunner::finished);
    QSignalSpy failed(&runner, &PlannerRunner::failed);
    QVERIFY(runner.start(s));
    QTRY_COMPARE_WITH_TIMEOUT(failed.count(), 1, kPlanTimeoutMs);
    const QString message = failed.first().first().toString();
    QVERIFY2(message.startsWith(QStringLiteral("start.position: ")), qPrintable(message));
    QVERIFY2(message.contains(QStringLiteral("intersects obstacle 'block' by 0.25 m")),
             qPrintable(message));
    QCOMPARE(finished.count(), 0);
    QVERIFY(!runner.isRunning());
  }

  // An edited scene that breaks a format rule is refused with the file's field path.
  void editedSceneBreakingARuleFailsNamingTheField() {
    Scenario s = acsz(60, 3);
    s.goal.positionTolerance = 0.0;  // must be > 0
    PlannerRunner runner;
    QSignalSpy failed(&runner, &PlannerRunner::failed);
    QVERIFY(runner.start(s));
    QTRY_COMPARE_WITH_TIMEOUT(failed.count(), 1, kPlanTimeoutMs);
    const QString message = failed.first().first().toString();
    QVERIFY2(message.startsWith(QStringLiteral("goal.position_tolerance: ")), qPrintable(message));

    s = acsz(60, 3);
    s.planner.components = 50;  // more than the elite ⌈ρN⌉ = 6
    QVERIFY(runner.start(s));
    QTRY_COMPARE_WITH_TIMEOUT(failed.count(), 2, kPlanTimeoutMs);
    const QString second = failed.last().first().toString();
    QVERIFY2(second.startsWith(QStringLiteral("planner.components: ")), qPrintable(second));
  }

  // One run at a time; after it ends, the runner can be started again.
  void startWhileRunningIsRefused() {
    PlannerRunner runner;
    QSignalSpy started(&runner, &PlannerRunner::started);
    QSignalSpy finished(&runner, &PlannerRunner::finished);
    QVERIFY(runner.start(acsz(60, 2)));
    QVERIFY(!runner.start(acsz(60, 2)));
    QCOMPARE(started.count(), 1);
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, kPlanTimeoutMs);
    QVERIFY(runner.start(acsz(60, 1)));
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 2, kPlanTimeoutMs);
    QCOMPARE(started.count(), 2);
  }

  // Destroying a runner mid-run stops the planner and joins it (no crash, no leak of
  // signals into a dead object).
  void destroyingARunningRunnerStopsIt() {
    auto runner = std::make_unique<PlannerRunner>();
    QSignalSpy progress(runner.get(), &PlannerRunner::progress);
    Scenario s = acsz(400, 200);
    s.planner.klTolerance = 0.0;
    QVERIFY(runner->start(s));
    QTRY_VERIFY_WITH_TIMEOUT(progress.count() >= 1, kPlanTimeoutMs);
    runner.reset();
    QCoreApplication::processEvents();  // nothing queued may reach the destroyed runner
  }
};

QTEST_GUILESS_MAIN(PlannerRunnerTest)
#include "test_planner_runner.moc"
