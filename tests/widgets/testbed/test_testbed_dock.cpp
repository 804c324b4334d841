// The Testbed dock against an in-process vehicle server (the link rules and a simulated
// puck) over TCP on 127.0.0.1: connect, Up, arm, fly a short plan, fan bars and the
// tracking error, ESTOP, a dead link shown Lost by the 500 ms rule, record and replay,
// and a GUI event loop that never stalls while a connect hangs or fails.
#include <unistd.h>
#include <QCheckBox>
#include <QElapsedTimer>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QTemporaryDir>
#include <QTimer>
#include <QtTest>
#include <algorithm>
#include <atomic>
#include <thread>

#include "planner/planned_motion.hpp"
#include "testbed/link_transport.hpp"
#include "testbed/puck_plant.hpp"
#include "testbed/vehicle_link.hpp"
#include "widgets/testbed/testbed_dock.hpp"

using cubeplan::widgets::TestbedDock;
namespace lk = cubeplan::testbed::link;
namespace pl = cubeplan::planner;

namespace {

// A 4 s plan along +x on the air-table layout: 10 mN (the two +x fans at 5 mN) for 2 s,
// then 10 mN back (the −x fans) for 2 s; 1 kg, so 0.04 m in all.
class BangBang final : public pl::PlannedMotion {
 public:
  double duration() const override { return 4.0; }
  const pl::ThrusterLayout& layout() const override { return layout_; }
  pl::TrajectoryPoint at(double t) const override {
    t = std::clamp(t, 0.0, 4.0);
    pl::TrajectoryPoint p;
    p.t = t;
    const double a = 0.01;
    if (t < 2.0) {
      p.state.x.x() = 0.5 * a * t * t;
      p.state.v.x() = a * t;
      p.wrench.force.x() = a;
    } else {
      const double s = t - 2.0;
      p.state.x.x() = 0.02 + 0.02 * s - 0.5 * a * s * s;
      p.state.v.x() = 0.02 - a * s;
      p.wrench.force.x() = -a;
    }
    p.acceleration = p.wrench.force;
    return p;
  }
  pl::Wrench meanWrench(double t0, double t1) const override {
    const double up = std::max(0.0, std::min(t1, 2.0) - t0);
    const double down = std::max(0.0, t1 - std::max(t0, 2.0));
    pl::Wrench w;
    w.force.x() = 0.01 * (up - down) / (t1 - t0);
    return w;
  }

 private:
  pl::ThrusterLayout layout_ = pl::ThrusterLayout::airTable();
};

// A connection whose close() the server cannot perform: serve() closes its transport
// when it stops, and a vehicle that froze keeps its socket open.
struct HeldOpen final : lk::Transport {
  std::unique_ptr<lk::Transport> inner;
  explicit HeldOpen(std::unique_ptr<lk::Transport> t) : inner(std::move(t)) {}
  bool send(std::span<const std::uint8_t> b) override { return inner->send(b); }
  std::size_t receive(std::span<std::uint8_t> b, std::chrono::milliseconds t) override {
    return inner->receive(b, t);
  }
  bool open() const override { return inner->open(); }
  void close() override {}
  std::string describe() const override { return inner->describe(); }
};

// One simulated puck behind the link server on a TCP port of its own. freeze() stops
// serving but keeps the connection open (a vehicle that went silent: only the link-lost
// rule can tell); the destructor closes everything.
struct InProcessVehicle {
  cubeplan::testbed::PuckPlant plant{
      {cubeplan::testbed::PuckSimulator(cubeplan::testbed::defaultPuckConfig(), {})}};
  lk::VehicleServer server{plant};
  std::unique_ptr<lk::TcpListener> listener;
  std::stop_source serving;
  std::jthread thread;
  std::atomic<bool> connected{false};
  std::atomic<lk::Transport*> heldPtr{nullptr};

  InProcessVehicle() {
    for (int attempt = 0; attempt < 30 && !listener; ++attempt) {
      const auto port = static_cast<std::uint16_t>(21000 + (getpid() * 13 + attempt * 977) % 40000);
      try {
        listener = std::make_unique<lk::TcpListener>(port);
      } catch (const lk::LinkError&) {
      }
    }
    thread = std::jthread([this](std::stop_token st) {
      std::unique_ptr<lk::Transport> held;
      while (!st.stop_requested()) {
        if (held) {
          std::this_thread::sleep_for(std::chrono::milliseconds(10));
          continue;
        }
        auto t = listener->accept(std::chrono::milliseconds(50));
        if (!t) {
          continue;
        }
        connected = true;
        HeldOpen h(std::move(t));
        server.serve(h, serving.get_token());
        held = std::move(h.inner);  // frozen: the socket stays open, nothing is sent
        heldPtr = held.get();
      }
    });
  }
  std::uint16_t port() const { return listener ? listener->port() : 0; }
  QString address() const { return QStringLiteral("127.0.0.1:%1").arg(port()); }
  void freeze() { serving.request_stop(); }
  /// After freeze(): the vehicle's end of the connection goes away.
  bool kill() {
    for (int i = 0; i < 100 && !heldPtr; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (!heldPtr) {
      return false;
    }
    heldPtr.load()->close();
    return true;
  }
};

// Records the largest gap between the ticks of a 10 ms timer: the event loop's stalls.
struct StallMeter : QObject {
  QTimer timer;
  QElapsedTimer clock;
  qint64 last = 0;
  qint64 worst = 0;
  StallMeter() {
    clock.start();
    timer.setInterval(10);
    QObject::connect(&timer, &QTimer::timeout, this, [this] {
      const qint64 now = clock.elapsed();
      worst = std::max(worst, now - last);
      last = now;
    });
    timer.start();
  }
};

bool anyNonZero(const std::vector<std::uint16_t>& v) {
  return std::any_of(v.begin(), v.end(), [](std::uint16_t x) { return x > 0; });
}

}  // namespace

class TestTestbedDock : public QObject {
  Q_OBJECT

 private slots:
  void connectsArmsFliesEstopsAndShowsLost() {
    InProcessVehicle vehicle;
    QVERIFY(vehicle.port() != 0);
    QTemporaryDir dir;
    const QString log = dir.filePath("session.log");

    TestbedDock dock;
    dock.resize(520, 900);
    dock.show();
    auto plan = std::make_shared<BangBang>();
    dock.setPlan(plan);
    int vehicleSignals = 0;
    bool ghost = false;
    QObject::connect(&dock, &TestbedDock::linkVehicleChanged, &dock,
                     [&](bool present, double, double, double) { vehicleSignals += present; });
    QObject::connect(&dock, &TestbedDock::ghostTimeChanged, &dock,
                     [&](bool present, double) { ghost = ghost || present; });
    dock.findChild<QLineEdit*>("testbedAddress")->setText(vehicle.address());
    dock.findChild<QCheckBox*>("testbedRecord")->setChecked(true);
    dock.findChild<QLineEdit*>("testbedRecordPath")->setText(log);
    auto* estop = dock.findChild<QPushButton*>("testbedEstop");
    QVERIFY(!estop->isVisible());  // only while connected

    StallMeter stalls;
    dock.findChild<QPushButton*>("testbedConnect")->click();
    QTRY_COMPARE_WITH_TIMEOUT(dock.linkStateText(), QStringLiteral("Up"), 5000);
    QVERIFY(estop->isVisible());
    QTRY_COMPARE_WITH_TIMEOUT(dock.modeText(), QStringLiteral("SAFE"), 2000);
    QVERIFY(dock.findChild<QLabel*>("testbedQuality")->text().contains("round trip"));

    auto* arm = dock.findChild<QPushButton*>("testbedArm");
    QTRY_VERIFY(arm->isEnabled());
    arm->click();
    QTRY_COMPARE_WITH_TIMEOUT(dock.modeText(), QStringLiteral("ARMED"), 2000);
    auto* fly = dock.findChild<QPushButton*>("testbedFly");
    QTRY_VERIFY(fly->isEnabled());
    fly->click();
    // The fans run (the vehicle applies the +x pair) and the chart fills.
    QTRY_VERIFY_WITH_TIMEOUT(anyNonZero(dock.fanBars()->applied()), 3000);
    QVERIFY(anyNonZero(dock.fanBars()->commanded()));
    QTRY_VERIFY_WITH_TIMEOUT(dock.trackingError().size() >= 10, 3000);
    QVERIFY(dock.lastState()->x > -1e-6);
    QVERIFY(vehicleSignals > 0);
    QVERIFY(ghost);
    // Against a 1 kg puck with 50 ms fan lag the tracking error stays sub-millimetre
    // early in the flight (lag: ≈ a·τ·t = 0.01 · 0.05 · 1 s = 0.5 mm at 1 s).
    for (const QPointF& p : dock.trackingError()) {
      if (p.x() < 1.0) {
        QVERIFY2(p.y() < 2e-3, qPrintable(QString("error %1 m at %2 s").arg(p.y()).arg(p.x())));
      }
    }

    // ESTOP: the vehicle latches ESTOP, fans 0.
    estop->click();
    QTRY_COMPARE_WITH_TIMEOUT(dock.modeText(), QStringLiteral("ESTOP"), 2000);
    QTRY_VERIFY_WITH_TIMEOUT(!anyNonZero(dock.fanBars()->applied()), 2000);
    QVERIFY(vehicle.server.controller(0).mode() == lk::Mode::Estop);
    // Reset, then the shortcut (Space) stops it again.
    auto* reset = dock.findChild<QPushButton*>("testbedReset");
    QTRY_VERIFY(reset->isEnabled());
    reset->click();
    QTRY_COMPARE_WITH_TIMEOUT(dock.modeText(), QStringLiteral("SAFE"), 2000);
    dock.activateWindow();
    QVERIFY(QTest::qWaitForWindowActive(&dock));
    QTest::keyClick(&dock, Qt::Key_Space);
    QTRY_COMPARE_WITH_TIMEOUT(dock.modeText(), QStringLiteral("ESTOP"), 2000);

    // The vehicle goes silent with the socket open: Lost by the 500 ms rule.
    QElapsedTimer sinceFreeze;
    vehicle.freeze();
    sinceFreeze.start();
    QTRY_VERIFY_WITH_TIMEOUT(dock.linkStateText().startsWith("Lost"), 3000);
    const qint64 lostAfter = sinceFreeze.elapsed();
    qInfo(
        "link shown Lost %lld ms after the vehicle went silent (%.0f ms after its last "
        "STATE on the ground clock)",
        static_cast<long long>(lostAfter), dock.msToLost());
    // The link-lost rule: 500 ms without STATE on the ground's clock (its worker wakes
    // every few ms; a generous bound for a busy machine).
    QVERIFY(dock.msToLost() >= 500.0);
    QVERIFY(dock.msToLost() < 1000.0);
    QVERIFY(!dock.findChild<QPushButton*>("testbedArm")->isEnabled());
    QVERIFY(estop->isVisible());  // still there while the socket is open
    // Then its socket closes: still Lost (not closed by us), the ESTOP goes.
    QVERIFY(vehicle.kill());
    QTRY_COMPARE_WITH_TIMEOUT(dock.linkStateText(), QStringLiteral("Lost (the connection closed)"),
                              3000);
    QVERIFY(!estop->isVisible());
    // The GUI never stalled (the poll never waits on the network).
    QVERIFY2(stalls.worst < 250, qPrintable(QString("worst gap %1 ms").arg(stalls.worst)));

    dock.findChild<QPushButton*>("testbedDisconnect")->click();
    QCOMPARE(dock.linkStateText(), QStringLiteral("Closed"));
    QVERIFY(!estop->isVisible());
    QVERIFY(QFile::exists(log));

    // Replay the recorded session through the same display: the flight, then the ESTOP.
    QVERIFY(dock.replayLog(log));
    QVERIFY(dock.replaying());
    QTRY_VERIFY_WITH_TIMEOUT(dock.lastState() && anyNonZero(dock.lastState()->thrust), 10000);
    QVERIFY(anyNonZero(dock.fanBars()->commanded()));  // the log's FAN_CMDs
    QTRY_VERIFY_WITH_TIMEOUT(!dock.trackingError().empty(), 5000);
    QTRY_VERIFY_WITH_TIMEOUT(!dock.replaying(), 15000);
    QCOMPARE(dock.lastState()->mode, lk::Mode::Estop);
    QCOMPARE(dock.linkStateText(), QStringLiteral("Replay finished"));
  }

  void aFailedOrHangingConnectNeverBlocksTheGui() {
    TestbedDock dock;
    dock.show();
    StallMeter stalls;
    // A closed port: refused at once, said in the dock.
    dock.findChild<QLineEdit*>("testbedAddress")->setText("127.0.0.1:1");
    dock.connectToVehicle();
    QTRY_VERIFY_WITH_TIMEOUT(!dock.connecting(), 5000);
    auto* message = dock.findChild<QLabel*>("testbedMessage");
    QVERIFY2(
        message->text().contains("Connection failed") && message->text().contains("127.0.0.1:1"),
        qPrintable(message->text()));
    QVERIFY(!dock.connected());
    // A non-routable address: the connect hangs until its 3 s timeout, or fails at once
    // where no route exists, or (behind a sandbox's proxy) "connects" to a peer that never
    // answers; the event loop keeps running in every case and the dock says what happened.
    dock.findChild<QLineEdit*>("testbedAddress")->setText("10.255.255.1:5760");
    QElapsedTimer t;
    t.start();
    dock.connectToVehicle();
    QVERIFY(dock.connecting());
    QTRY_VERIFY_WITH_TIMEOUT(!dock.connecting(), 8000);
    qInfo("non-routable connect: %s after %lld ms", dock.connected() ? "connected" : "failed",
          static_cast<long long>(t.elapsed()));
    if (dock.connected()) {
      QTRY_VERIFY2_WITH_TIMEOUT(message->text().contains("no STATE") ||
                                    message->text().contains("closed before any STATE"),
                                qPrintable(message->text() + " / " + dock.linkStateText()), 6000);
      dock.disconnectFromVehicle();
    } else {
      QVERIFY2(message->text().contains("Connection failed"), qPrintable(message->text()));
    }
    QVERIFY2(stalls.worst < 250, qPrintable(QString("worst gap %1 ms").arg(stalls.worst)));
    // A malformed address never starts a connect.
    dock.findChild<QLineEdit*>("testbedAddress")->setText("nowhere");
    dock.connectToVehicle();
    QVERIFY(!dock.connecting());
    QVERIFY(message->text().contains("HOST:PORT"));
    // Abandoning a connect in progress is immediate.
    dock.findChild<QLineEdit*>("testbedAddress")->setText("10.255.255.1:5760");
    dock.connectToVehicle();
    dock.disconnectFromVehicle();
    QVERIFY(!dock.connecting());
  }
};

QTEST_MAIN(TestTestbedDock)
#include "test_testbed_dock.moc"
