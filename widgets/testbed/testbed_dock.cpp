#include "widgets/testbed/testbed_dock.hpp"

#include <QChart>
#include <QChartView>
#include <QCheckBox>
#include <QFileDialog>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QLineSeries>
#include <QPainter>
#include <QPushButton>
#include <QShortcut>
#include <QTimer>
#include <QVBoxLayout>
#include <QValueAxis>
#include <algorithm>
#include <cmath>
#include <mutex>
#include <numbers>
#include <thread>

#include "planner/planned_motion.hpp"
#include "testbed/minimum_thrust_modulator.hpp"

namespace cubeplan::widgets {

namespace lk = testbed::link;

namespace {

constexpr int kPollMs = 40;              // 25 Hz
constexpr double kFlyRate = 10.0;        // Hz, as commands.csv is written
constexpr double kTrackAfterEndS = 2.0;  // the chart goes on this long after a flight
constexpr qint64 kNoStateMs = 3000;      // connected, but no STATE: say so
constexpr auto kConnectTimeout = std::chrono::milliseconds(3000);

QString fmtCount(std::uint64_t n) {
  return QString::number(static_cast<qulonglong>(n));
}

// The plan's table pose at plan time t: x, y and the rotation about z.
struct TablePose {
  double x = 0, y = 0, theta = 0;
};
TablePose planPose(const planner::PlannedMotion& plan, double t) {
  const planner::State s = plan.at(t).state;
  return {s.x.x(), s.x.y(), std::atan2(s.R(1, 0), s.R(0, 0))};
}

}  // namespace

// ---- fan bars ---------------------------------------------------------------------

FanBars::FanBars(QWidget* parent) : QWidget(parent) {
  setMinimumHeight(100);
}

void FanBars::setThrust(std::vector<std::uint16_t> commanded, std::vector<std::uint16_t> applied) {
  commanded_ = std::move(commanded);
  applied_ = std::move(applied);
  update();
}

void FanBars::setNames(QStringList names) {
  names_ = std::move(names);
  update();
}

void FanBars::setFullScale(double centiMilliNewton) {
  fullScale_ = std::max(1.0, centiMilliNewton);
  update();
}

void FanBars::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.setRenderHint(QPainter::Antialiasing);
  const std::size_t n = std::max(commanded_.size(), applied_.size());
  const QRectF area = QRectF(rect()).adjusted(4, 4, -4, -4);
  p.fillRect(area, palette().base());
  if (n == 0) {
    p.setPen(palette().color(QPalette::PlaceholderText));
    p.drawText(area, Qt::AlignCenter, tr("no fan telemetry"));
    return;
  }
  const double labelH = fontMetrics().height() + 2;
  const double slot = area.width() / static_cast<double>(n);
  const double barH = area.height() - 2 * labelH;
  for (std::size_t i = 0; i < n; ++i) {
    const double x0 = area.left() + slot * static_cast<double>(i);
    const QRectF bar(x0 + 0.2 * slot, area.top() + labelH, 0.6 * slot, barH);
    p.setPen(palette().color(QPalette::Mid));
    p.setBrush(Qt::NoBrush);
    p.drawRect(bar);
    const auto height = [&](std::uint16_t v) {
      return std::clamp(static_cast<double>(v) / fullScale_, 0.0, 1.0) * bar.height();
    };
    if (i < applied_.size()) {
      const double h = height(applied_[i]);
      p.fillRect(QRectF(bar.left(), bar.bottom() - h, bar.width(), h), QColor(40, 170, 230));
    }
    if (i < commanded_.size()) {
      const double h = height(commanded_[i]);
      p.setPen(QPen(QColor(240, 150, 40), 2));
      p.drawLine(QPointF(bar.left() - 3, bar.bottom() - h),
                 QPointF(bar.right() + 3, bar.bottom() - h));
    }
    p.setPen(palette().color(QPalette::Text));
    const QString name = i < static_cast<std::size_t>(names_.size())
                             ? names_[static_cast<int>(i)]
                             : QStringLiteral("fan %1").arg(i);
    p.drawText(QRectF(x0, area.bottom() - labelH, slot, labelH), Qt::AlignCenter, name);
    const double mN = i < applied_.size() ? 1e-2 * applied_[i] : 0.0;
    p.drawText(QRectF(x0, area.top(), slot, labelH), Qt::AlignCenter, QString::number(mN, 'f', 1));
  }
}

// ---- the dock ---------------------------------------------------------------------

// A connect in progress on its own thread: the GUI polls `done`; an abandoned one (the
// dock went away, or Disconnect) finishes and its transport is dropped with it.
struct TestbedDock::PendingConnect {
  std::mutex mutex;
  bool done = false;
  std::unique_ptr<lk::Transport> transport;
  QString error;
  QString address;
  lk::GroundOptions options;
};

TestbedDock::TestbedDock(QWidget* parent) : QWidget(parent) {
  buildUi();
  timer_ = new QTimer(this);
  timer_->setInterval(kPollMs);
  connect(timer_, &QTimer::timeout, this, &TestbedDock::poll);
  timer_->start();
  updateButtons();
}

TestbedDock::~TestbedDock() {
  // The ground station's destructor stops its worker (the vehicle then stops by its
  // watchdog or the dropped connection); a pending connect finishes on its own.
  station_.reset();
}

void TestbedDock::buildUi() {
  auto* layout = new QVBoxLayout(this);

  auto* link = new QGroupBox(tr("Link"), this);
  auto* form = new QFormLayout(link);
  address_ = new QLineEdit(QStringLiteral("127.0.0.1:5760"), link);
  address_->setObjectName("testbedAddress");
  address_->setToolTip(tr("HOST:PORT of the vehicle or cubeplan-testbed-sim"));
  form->addRow(tr("Address"), address_);
  auto* keyRow = new QHBoxLayout;
  keyFile_ = new QLineEdit(link);
  keyFile_->setObjectName("testbedKeyFile");
  keyFile_->setPlaceholderText(tr("none (frames untagged)"));
  keyFile_->setToolTip(tr("Pre-shared key file: frames are tagged with HMAC-SHA256"));
  auto* keyBrowse = new QPushButton(tr("…"), link);
  keyBrowse->setMaximumWidth(32);
  connect(keyBrowse, &QPushButton::clicked, this, &TestbedDock::chooseKey);
  keyRow->addWidget(keyFile_);
  keyRow->addWidget(keyBrowse);
  form->addRow(tr("Key file"), keyRow);
  auto* recordRow = new QHBoxLayout;
  record_ = new QCheckBox(tr("Record"), link);
  record_->setObjectName("testbedRecord");
  record_->setToolTip(tr("Write every frame and STATE of the session to a link log"));
  recordPath_ = new QLineEdit(link);
  recordPath_->setObjectName("testbedRecordPath");
  recordPath_->setPlaceholderText(tr("session.log"));
  auto* recordBrowse = new QPushButton(tr("…"), link);
  recordBrowse->setMaximumWidth(32);
  connect(recordBrowse, &QPushButton::clicked, this, &TestbedDock::chooseRecord);
  recordRow->addWidget(record_);
  recordRow->addWidget(recordPath_);
  recordRow->addWidget(recordBrowse);
  form->addRow(tr("Log"), recordRow);
  auto* buttons = new QHBoxLayout;
  connect_ = new QPushButton(tr("&Connect"), link);
  connect_->setObjectName("testbedConnect");
  disconnect_ = new QPushButton(tr("&Disconnect"), link);
  disconnect_->setObjectName("testbedDisconnect");
  replay_ = new QPushButton(tr("Replay Log…"), link);
  replay_->setObjectName("testbedReplay");
  replay_->setToolTip(tr("Play a recorded link log back through this display (no network)"));
  stopReplay_ = new QPushButton(tr("Stop Replay"), link);
  stopReplay_->setObjectName("testbedStopReplay");
  connect(connect_, &QPushButton::clicked, this, &TestbedDock::connectToVehicle);
  connect(disconnect_, &QPushButton::clicked, this, &TestbedDock::disconnectFromVehicle);
  connect(replay_, &QPushButton::clicked, this, &TestbedDock::chooseReplay);
  connect(stopReplay_, &QPushButton::clicked, this, &TestbedDock::stopReplay);
  buttons->addWidget(connect_);
  buttons->addWidget(disconnect_);
  buttons->addWidget(replay_);
  buttons->addWidget(stopReplay_);
  form->addRow(buttons);
  state_ = new QLabel(tr("Closed"), link);
  state_->setObjectName("testbedLinkState");
  QFont bold = state_->font();
  bold.setBold(true);
  state_->setFont(bold);
  form->addRow(tr("State"), state_);
  quality_ = new QLabel(tr("—"), link);
  quality_->setObjectName("testbedQuality");
  quality_->setWordWrap(true);
  quality_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  form->addRow(tr("Quality"), quality_);
  message_ = new QLabel(link);
  message_->setObjectName("testbedMessage");
  message_->setWordWrap(true);
  message_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  form->addRow(message_);
  layout->addWidget(link);

  auto* vehicle = new QGroupBox(tr("Vehicle"), this);
  auto* grid = new QGridLayout(vehicle);
  mode_ = new QLabel(tr("—"), vehicle);
  mode_->setObjectName("testbedMode");
  mode_->setFont(bold);
  grid->addWidget(new QLabel(tr("Mode"), vehicle), 0, 0);
  grid->addWidget(mode_, 0, 1, 1, 3);
  arm_ = new QPushButton(tr("&Arm"), vehicle);
  arm_->setObjectName("testbedArm");
  disarm_ = new QPushButton(tr("Disarm"), vehicle);
  disarm_->setObjectName("testbedDisarm");
  reset_ = new QPushButton(tr("Reset"), vehicle);
  reset_->setObjectName("testbedReset");
  reset_->setToolTip(tr("Leave ESTOP for SAFE"));
  grid->addWidget(arm_, 1, 0);
  grid->addWidget(disarm_, 1, 1);
  grid->addWidget(reset_, 1, 2);
  fly_ = new QPushButton(tr("Fl&y Plan"), vehicle);
  fly_->setObjectName("testbedFly");
  fly_->setToolTip(tr("Stream the current plan's fan commands at 10 Hz (arm first)"));
  stop_ = new QPushButton(tr("Stop"), vehicle);
  stop_->setObjectName("testbedStop");
  stop_->setToolTip(tr("Stop streaming: fans 0, the vehicle stays armed"));
  grid->addWidget(fly_, 2, 0);
  grid->addWidget(stop_, 2, 1);
  flyState_ = new QLabel(vehicle);
  flyState_->setObjectName("testbedFlyState");
  grid->addWidget(flyState_, 2, 2, 1, 2);
  estop_ = new QPushButton(tr("ESTOP  (Space)"), vehicle);
  estop_->setObjectName("testbedEstop");
  estop_->setMinimumHeight(64);
  estop_->setToolTip(tr("Emergency stop: fans 0, the vehicle latches ESTOP (shortcut Space)"));
  estop_->setStyleSheet(QStringLiteral(
      "QPushButton { background: #d01818; color: white; font-size: 20pt; font-weight: bold; "
      "border: 3px solid #700; border-radius: 6px; } QPushButton:pressed { background: #900; }"));
  grid->addWidget(estop_, 3, 0, 1, 4);
  connect(arm_, &QPushButton::clicked, this, [this] {
    if (station_) {
      station_->arm();
      setMessage(tr("ARM sent"), false);
    }
  });
  connect(disarm_, &QPushButton::clicked, this, [this] {
    if (station_) {
      station_->disarm();
      setMessage(tr("DISARM sent"), false);
    }
  });
  connect(reset_, &QPushButton::clicked, this, [this] {
    if (station_) {
      station_->reset();
      setMessage(tr("RESET sent"), false);
    }
  });
  connect(fly_, &QPushButton::clicked, this, &TestbedDock::flyPlan);
  connect(stop_, &QPushButton::clicked, this, &TestbedDock::stopFlying);
  connect(estop_, &QPushButton::clicked, this, &TestbedDock::estop);
  // Space anywhere in the application while connected (a text field keeps its spaces).
  estopShortcut_ = new QShortcut(QKeySequence(Qt::Key_Space), this);
  estopShortcut_->setContext(Qt::ApplicationShortcut);
  connect(estopShortcut_, &QShortcut::activated, this, &TestbedDock::estop);
  layout->addWidget(vehicle);

  auto* fans = new QGroupBox(tr("Fans (mN; bar applied, line commanded)"), this);
  auto* fansLayout = new QVBoxLayout(fans);
  fanBars_ = new FanBars(fans);
  fanBars_->setObjectName("testbedFanBars");
  fansLayout->addWidget(fanBars_);
  layout->addWidget(fans);

  chart_ = new QChart;
  chart_->setTitle(tr("Tracking error"));
  chart_->setToolTip(tr("Position error of the vehicle against the plan at the same stream time"));
  chart_->legend()->hide();
  series_ = new QLineSeries(chart_);
  chart_->addSeries(series_);
  axisX_ = new QValueAxis(chart_);
  axisX_->setTitleText(tr("stream time (s)"));
  axisX_->setRange(0, 10);
  axisY_ = new QValueAxis(chart_);
  axisY_->setTitleText(tr("mm"));
  axisY_->setRange(0, 10);
  chart_->addAxis(axisX_, Qt::AlignBottom);
  chart_->addAxis(axisY_, Qt::AlignLeft);
  series_->attachAxis(axisX_);
  series_->attachAxis(axisY_);
  auto* chartView = new QChartView(chart_, this);
  chartView->setObjectName("testbedTrackingChart");
  chartView->setRenderHint(QPainter::Antialiasing);
  chartView->setMinimumHeight(200);
  layout->addWidget(chartView, 1);
}

void TestbedDock::setPlan(std::shared_ptr<const planner::PlannedMotion> plan) {
  plan_ = std::move(plan);
  source_.reset();
  if (plan_) {
    QStringList names;
    double full = 0;
    for (const planner::Thruster& t : plan_->layout().thrusters()) {
      names << QString::fromStdString(t.name).remove(QStringLiteral("fan_"));
      full = std::max(full, t.maxThrust / 1e-5);
    }
    fanBars_->setNames(names);
    if (full > 0) {
      fanBars_->setFullScale(full);
    }
  }
  updateButtons();
}

void TestbedDock::setMessage(const QString& text, bool error) {
  message_->setText(text);
  message_->setStyleSheet(error ? QStringLiteral("color: #d02020;") : QString());
  emit message(text);
}

void TestbedDock::resetDisplay() {
  lastStatus_.reset();
  lastState_.reset();
  lostShown_ = false;
  msToLost_ = -1;
  chartActive_ = false;
  tracking_.clear();
  series_->clear();
  fanBars_->setThrust({}, {});
  mode_->setText(tr("—"));
  quality_->setText(tr("—"));
  flyState_->clear();
  emit linkVehicleChanged(false, 0, 0, 0);
  emit ghostTimeChanged(false, 0);
}

void TestbedDock::connectToVehicle() {
  if (station_ || pending_ || replaying()) {
    if (station_ && lastStatus_ && (lastStatus_->link == lk::LinkState::Closed)) {
      station_.reset();  // the old link ended on its own: connect again
    } else {
      return;
    }
  }
  std::pair<std::string, std::uint16_t> hp;
  auto job = std::make_shared<PendingConnect>();
  try {
    hp = lk::parseHostPort(address_->text().trimmed().toStdString());
    if (!keyFile_->text().trimmed().isEmpty()) {
      job->options.key = lk::readKeyFile(keyFile_->text().trimmed().toStdString());
    }
  } catch (const std::exception& e) {
    setMessage(tr("Cannot connect: %1").arg(QString::fromStdString(e.what())), true);
    return;
  }
  if (record_->isChecked()) {
    const QString path = recordPath_->text().trimmed();
    if (path.isEmpty()) {
      setMessage(tr("Cannot connect: Record is on but no log file is chosen"), true);
      return;
    }
    job->options.logPath = path.toStdString();
  }
  resetDisplay();
  userClosed_ = false;
  job->address = address_->text().trimmed();
  pending_ = job;
  state_->setText(tr("Connecting"));
  setMessage(tr("Connecting to %1…").arg(job->address), false);
  std::thread([job, host = hp.first, port = hp.second] {
    std::unique_ptr<lk::Transport> t;
    QString error;
    try {
      t = lk::connectTcp(host, port, kConnectTimeout);
    } catch (const std::exception& e) {
      error = QString::fromStdString(e.what());
    }
    std::lock_guard lock(job->mutex);
    job->transport = std::move(t);
    job->error = error;
    job->done = true;
  }).detach();
  updateButtons();
}

void TestbedDock::finishConnect() {
  const std::shared_ptr<PendingConnect> job = pending_;
  std::unique_ptr<lk::Transport> transport;
  QString error;
  {
    std::lock_guard lock(job->mutex);
    if (!job->done) {
      return;
    }
    transport = std::move(job->transport);
    error = job->error;
  }
  pending_.reset();
  if (!transport) {
    state_->setText(tr("Closed"));
    setMessage(tr("Connection failed: %1").arg(error), true);
    updateButtons();
    return;
  }
  try {
    station_ = std::make_unique<lk::GroundStation>(std::move(transport), job->options);
  } catch (const std::exception& e) {
    state_->setText(tr("Closed"));
    setMessage(tr("Cannot start the link: %1").arg(QString::fromStdString(e.what())), true);
    updateButtons();
    return;
  }
  sinceState_.start();
  setMessage(
      tr("Connected to %1%2")
          .arg(job->address,
               job->options.logPath.empty()
                   ? QString()
                   : tr("; recording to %1").arg(QString::fromStdString(job->options.logPath))),
      false);
  updateButtons();
}

void TestbedDock::disconnectFromVehicle() {
  if (pending_) {
    pending_.reset();  // the connect finishes on its thread; its transport is dropped
    state_->setText(tr("Closed"));
    setMessage(tr("Connect abandoned"), false);
  }
  if (station_) {
    userClosed_ = true;
    if (lastStatus_ && lastStatus_->streaming) {
      station_->stopFlying();
    }
    station_->close();  // joins the worker: it wakes every few ms
    station_.reset();
    state_->setText(tr("Closed"));
    setMessage(tr("Disconnected"), false);
  }
  estopShortcut_->setEnabled(false);
  updateButtons();
}

void TestbedDock::flyPlan() {
  if (!station_ || !plan_) {
    return;
  }
  try {
    auto flown =
        std::make_shared<lk::SequenceCommandSource>(lk::SequenceCommandSource::fromPlannedMotion(
            *plan_, kFlyRate, testbed::minimumThrusts(plan_->layout())));
    source_ = std::make_shared<lk::SequenceCommandSource>(*flown);
    if (lastState_ && lastState_->thrust.size() != flown->fanCount()) {
      setMessage(tr("Cannot fly: the plan has %1 fans, the vehicle %2")
                     .arg(flown->fanCount())
                     .arg(lastState_->thrust.size()),
                 true);
      return;
    }
    station_->fly(flown);
  } catch (const std::exception& e) {
    setMessage(tr("Cannot fly the plan: %1").arg(QString::fromStdString(e.what())), true);
    return;
  }
  chartActive_ = false;  // the next status with the new stream start begins the chart
  setMessage(tr("Flying the plan (%1 s)").arg(plan_->duration(), 0, 'f', 1), false);
}

void TestbedDock::stopFlying() {
  if (station_) {
    station_->stopFlying();
    setMessage(tr("Stopped streaming: fans 0"), false);
  }
}

void TestbedDock::estop() {
  if (!station_ || (lastStatus_ && lastStatus_->link == lk::LinkState::Closed)) {
    return;
  }
  station_->estop();
  setMessage(tr("ESTOP sent"), true);
}

QString TestbedDock::linkStateText() const {
  return state_->text();
}

QString TestbedDock::modeText() const {
  return mode_->text();
}

void TestbedDock::showQuality(const lk::GroundStatus& s) {
  QStringList q;
  q << (s.rttMs < 0
            ? tr("round trip —")
            : tr("round trip %1 ms (max %2)").arg(s.rttMs, 0, 'f', 2).arg(s.rttMaxMs, 0, 'f', 2));
  q << tr("loss %1 %").arg(100.0 * s.loss, 0, 'f', 1);
  const lk::State* st = s.latest ? &*s.latest : nullptr;
  q << tr("CRC errors %1 (ground) %2 (vehicle)")
           .arg(fmtCount(s.crcErrors), st ? fmtCount(st->crcErrors) : tr("—"));
  q << tr("auth failures %1, rejected %2")
           .arg(fmtCount(s.authFailures), st ? fmtCount(st->rejected) : tr("—"));
  q << tr("watchdog trips %1").arg(st ? fmtCount(st->watchdogTrips) : tr("—"));
  q << tr("frames in %1 / out %2").arg(fmtCount(s.framesIn), fmtCount(s.framesOut));
  quality_->setText(q.join(QStringLiteral("\n")));
}

void TestbedDock::showTelemetry(const std::vector<lk::TelemetryRow>& rows,
                                std::uint64_t streamStartUs, bool streaming) {
  const std::uint8_t flown = 0;
  if (streaming && (!chartActive_ || streamStartUs != chartStreamStartUs_)) {
    chartActive_ = true;
    chartStreamStartUs_ = streamStartUs;
    tracking_.clear();
    series_->clear();
  }
  const lk::TelemetryRow* last = nullptr;
  QList<QPointF> added;
  for (const lk::TelemetryRow& r : rows) {
    if (r.vehicle != flown) {
      continue;
    }
    last = &r;
    if (!chartActive_ || !plan_ || r.groundUs < chartStreamStartUs_) {
      continue;
    }
    const double t = 1e-6 * static_cast<double>(r.groundUs - chartStreamStartUs_);
    if (t > plan_->duration() + kTrackAfterEndS) {
      continue;
    }
    const TablePose p = planPose(*plan_, t);
    const double e = std::hypot(r.state.x - p.x, r.state.y - p.y);
    tracking_.emplace_back(t, e);
    added << QPointF(t, 1e3 * e);
  }
  if (!added.isEmpty()) {
    series_->append(added);
    double yMax = 1.0;
    for (const QPointF& p : tracking_) {
      yMax = std::max(yMax, 1e3 * p.y());
    }
    axisY_->setRange(0, 1.15 * yMax);
    axisY_->applyNiceNumbers();
    axisX_->setRange(0, std::max(plan_->duration(), tracking_.back().x()));
    axisX_->applyNiceNumbers();
  }
  if (!last) {
    return;
  }
  lastState_ = last->state;
  lastStateGroundUs_ = last->groundUs;
  sinceState_.start();
  lostShown_ = false;
  const lk::State& s = last->state;
  mode_->setText(QString::fromLatin1(lk::modeName(s.mode)).toUpper());
  const QString modeStyle = s.mode == lk::Mode::Estop   ? QStringLiteral("color: #d02020;")
                            : s.mode == lk::Mode::Armed ? QStringLiteral("color: #c07000;")
                                                        : QString();
  mode_->setStyleSheet(modeStyle);
  std::vector<std::uint16_t> commanded;
  double streamT = -1;
  if (chartActive_ && last->groundUs >= chartStreamStartUs_) {
    streamT = 1e-6 * static_cast<double>(last->groundUs - chartStreamStartUs_);
  }
  if (replaying()) {
    // The set-point the log's ground had sent last (its FAN_CMD frames).
    const auto it = std::upper_bound(replayCommands_.begin(), replayCommands_.end(), last->groundUs,
                                     [](std::uint64_t t, const auto& c) { return t < c.first; });
    if (it != replayCommands_.begin()) {
      commanded = std::prev(it)->second;
    }
  } else if (streaming && source_ && streamT >= 0) {
    if (auto c = source_->next(streamT, std::nullopt)) {
      commanded = *c;
    }
  }
  fanBars_->setThrust(std::move(commanded), s.thrust);
  emit linkVehicleChanged(true, s.x, s.y, s.theta);
  if (plan_ && streamT >= 0 && streamT <= plan_->duration() + kTrackAfterEndS) {
    emit ghostTimeChanged(true, std::min(streamT, plan_->duration()));
    const TablePose p = planPose(*plan_, streamT);
    const double dTheta = std::remainder(s.theta - p.theta, 2.0 * std::numbers::pi);
    flyState_->setText(tr("t %1 s, error %2 mm, %3°")
                           .arg(streamT, 0, 'f', 1)
                           .arg(1e3 * std::hypot(s.x - p.x, s.y - p.y), 0, 'f', 1)
                           .arg(dTheta * 180 / std::numbers::pi, 0, 'f', 1));
  }
}

double TestbedDock::msSinceState(const lk::GroundStatus& s) const {
  // On the ground station's clock: its status time against the last STATE's reception.
  return s.groundUs > lastStateGroundUs_
             ? 1e-3 * static_cast<double>(s.groundUs - lastStateGroundUs_)
             : 0.0;
}

void TestbedDock::poll() {
  if (pending_) {
    finishConnect();
  }
  if (station_) {
    const lk::GroundStatus s = station_->status();
    const bool wasEnded = lastStatus_ && lastStatus_->link == lk::LinkState::Closed;
    const bool wasStreaming = lastStatus_ && lastStatus_->streaming;
    lastStatus_ = s;
    showTelemetry(station_->takeTelemetry(), s.streamStartUs, s.streaming || s.finished);
    showQuality(s);
    QString text;
    switch (s.link) {
      case lk::LinkState::Connecting:
        text = tr("Connecting");
        break;
      case lk::LinkState::Up:
        text = tr("Up");
        break;
      case lk::LinkState::Lost:
        text = tr("Lost (no STATE for %1 ms)").arg(msSinceState(s), 0, 'f', 0);
        break;
      case lk::LinkState::Closed:
        text = userClosed_ ? tr("Closed") : tr("Lost (the connection closed)");
        break;
    }
    if (s.link == lk::LinkState::Lost || (s.link == lk::LinkState::Closed && !userClosed_)) {
      if (!lostShown_) {
        lostShown_ = true;
        if (lastState_) {
          msToLost_ = msSinceState(s);
          setMessage(tr("Link lost %1 ms after the last STATE: the vehicle stops by its watchdog")
                         .arg(msToLost_, 0, 'f', 0),
                     true);
        } else {
          setMessage(tr("The connection to %1 closed before any STATE came: is it a vehicle?")
                         .arg(QString::fromStdString(s.peer)),
                     true);
        }
      }
    }
    if (s.link == lk::LinkState::Connecting && !noStateShown_ &&
        sinceState_.elapsed() > kNoStateMs) {
      noStateShown_ = true;
      setMessage(tr("Connected to %1 but no STATE from vehicle 0 within %2 s: is it a vehicle?")
                     .arg(QString::fromStdString(s.peer))
                     .arg(kNoStateMs / 1000),
                 true);
    }
    if (s.link == lk::LinkState::Closed && !wasEnded) {
      emit linkVehicleChanged(false, 0, 0, 0);
    }
    state_->setText(text);
    state_->setStyleSheet(s.link == lk::LinkState::Up ? QStringLiteral("color: #109030;")
                          : s.link == lk::LinkState::Connecting
                              ? QString()
                              : QStringLiteral("color: #d02020;"));
    if (wasStreaming && !s.streaming && s.finished) {
      QString end;
      if (!tracking_.empty()) {
        end = tr("; tracking error at the end %1 mm").arg(1e3 * tracking_.back().y(), 0, 'f', 1);
      }
      setMessage(tr("Flight finished: the plan's %1 s flown, the vehicle disarmed%2")
                     .arg(plan_ ? plan_->duration() : s.streamTime, 0, 'f', 1)
                     .arg(end),
                 false);
    }
    if (s.streaming) {
      fly_->setText(tr("Flying…"));
    } else {
      fly_->setText(tr("Fl&y Plan"));
      if (s.finished && !s.lastError.empty()) {
        flyState_->setText(QString::fromStdString(s.lastError));
      }
    }
  }
  if (replaying()) {
    const auto now = static_cast<std::uint64_t>(replayClock_.nsecsElapsed() / 1000);
    const std::uint64_t t0 = replayRows_.front().groundUs;
    std::vector<lk::TelemetryRow> due;
    while (replayNext_ < replayRows_.size() && replayRows_[replayNext_].groundUs - t0 <= now) {
      due.push_back(replayRows_[replayNext_++]);
    }
    showTelemetry(due, replayStreamStartUs_, replayStreamStartUs_ > 0);
    if (!due.empty()) {
      const lk::State& st = due.back().state;
      quality_->setText(tr("replay: watchdog trips %1, CRC errors %2 (vehicle), rejected %3")
                            .arg(st.watchdogTrips)
                            .arg(st.crcErrors)
                            .arg(st.rejected));
    }
    state_->setText(
        tr("Replay %1 / %2 s")
            .arg(1e-6 * static_cast<double>(now), 0, 'f', 1)
            .arg(1e-6 * static_cast<double>(replayRows_.back().groundUs - t0), 0, 'f', 1));
    if (replayNext_ >= replayRows_.size()) {
      replayRows_.clear();
      state_->setText(tr("Replay finished"));
      setMessage(tr("Replay finished"), false);
    }
  }
  updateButtons();
}

bool TestbedDock::replayLog(const QString& path) {
  if (station_ || pending_) {
    setMessage(tr("Disconnect before replaying a log"), true);
    return false;
  }
  std::vector<lk::LinkLogEntry> log;
  lk::Key key;
  try {
    if (!keyFile_->text().trimmed().isEmpty()) {
      key = lk::readKeyFile(keyFile_->text().trimmed().toStdString());
    }
    log = lk::readLinkLog(path.toStdString());
  } catch (const std::exception& e) {
    setMessage(tr("Cannot replay: %1").arg(QString::fromStdString(e.what())), true);
    return false;
  }
  std::vector<lk::TelemetryRow> rows = lk::telemetryFromLog(log, key);
  if (rows.empty()) {
    setMessage(tr("Cannot replay: %1 holds no STATE").arg(path), true);
    return false;
  }
  // The ground's FAN_CMDs: the set-points shown, and the flight began with the first.
  std::uint64_t streamStart = 0;
  std::vector<std::pair<std::uint64_t, std::vector<std::uint16_t>>> commands;
  lk::FrameDecoder d(key);
  for (const lk::LinkLogEntry& e : log) {
    if (!e.sent) {
      continue;
    }
    d.feed(e.bytes);
    while (auto f = d.next()) {
      if (f->type != lk::MessageType::FanCmd) {
        continue;
      }
      if (auto m = lk::decodePayload(f->type, f->payload)) {
        if (commands.empty()) {
          streamStart = e.groundUs;
        }
        commands.emplace_back(e.groundUs, std::get<lk::FanCmd>(*m).thrust);
      }
    }
  }
  startReplay(std::move(rows), streamStart);
  replayCommands_ = std::move(commands);
  setMessage(tr("Replaying %1").arg(path), false);
  return true;
}

void TestbedDock::startReplay(std::vector<lk::TelemetryRow> rows, std::uint64_t streamStartUs) {
  resetDisplay();
  replayRows_ = std::move(rows);
  replayNext_ = 0;
  replayStreamStartUs_ = streamStartUs;
  replayCommands_.clear();
  replayClock_.start();
  updateButtons();
}

void TestbedDock::stopReplay() {
  if (replaying()) {
    replayRows_.clear();
    state_->setText(tr("Replay stopped"));
    setMessage(tr("Replay stopped"), false);
    updateButtons();
  }
}

void TestbedDock::chooseKey() {
  const QString f = QFileDialog::getOpenFileName(this, tr("Pre-shared Key File"));
  if (!f.isEmpty()) {
    keyFile_->setText(f);
  }
}

void TestbedDock::chooseRecord() {
  const QString f = QFileDialog::getSaveFileName(this, tr("Record the Session to"), QString(),
                                                 tr("Link logs (*.log);;All files (*)"));
  if (!f.isEmpty()) {
    recordPath_->setText(f);
    record_->setChecked(true);
  }
}

void TestbedDock::chooseReplay() {
  const QString f = QFileDialog::getOpenFileName(this, tr("Replay a Link Log"), QString(),
                                                 tr("Link logs (*.log);;All files (*)"));
  if (!f.isEmpty()) {
    replayLog(f);
  }
}

void TestbedDock::updateButtons() {
  const bool ended = lastStatus_ && lastStatus_->link == lk::LinkState::Closed;
  const bool live = station_ && !ended;
  const bool up = live && lastStatus_ && lastStatus_->link == lk::LinkState::Up;
  const lk::Mode mode = lastState_ ? lastState_->mode : lk::Mode::Safe;
  const bool streaming = live && lastStatus_ && lastStatus_->streaming;
  connect_->setEnabled(!live && !pending_ && !replaying());
  disconnect_->setEnabled(station_ || pending_);
  replay_->setEnabled(!live && !pending_ && !replaying());
  stopReplay_->setVisible(replaying());
  address_->setEnabled(!live && !pending_);
  keyFile_->setEnabled(!live && !pending_);
  record_->setEnabled(!live && !pending_);
  recordPath_->setEnabled(!live && !pending_);
  arm_->setEnabled(up && lastState_ && mode == lk::Mode::Safe);
  disarm_->setEnabled(up && mode == lk::Mode::Armed);
  reset_->setEnabled(up && mode == lk::Mode::Estop);
  fly_->setEnabled(up && mode == lk::Mode::Armed && plan_ && !streaming);
  fly_->setToolTip(!plan_ ? tr("No plan: plan the scenario first (F5)")
                          : tr("Stream the current plan's fan commands at 10 Hz (arm first)"));
  stop_->setEnabled(streaming);
  estop_->setVisible(live);
  estopShortcut_->setEnabled(live);
}

}  // namespace cubeplan::widgets
