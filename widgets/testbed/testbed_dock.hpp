#pragma once

#include <QElapsedTimer>
#include <QString>
#include <QWidget>
#include <memory>
#include <optional>
#include <vector>

#include "testbed/ground_station.hpp"

class QChart;
class QCheckBox;
class QLabel;
class QLineEdit;
class QLineSeries;
class QPushButton;
class QShortcut;
class QTimer;
class QValueAxis;

namespace cubeplan::planner {
class PlannedMotion;
}

namespace cubeplan::widgets {

/// Each fan's thrust as two bars: the set-point the ground commands (outline) and the
/// thrust the vehicle applies (filled, from its STATE), against the largest fan maximum.
class FanBars : public QWidget {
  Q_OBJECT
 public:
  explicit FanBars(QWidget* parent = nullptr);
  /// 0.01 mN per fan; `commanded` may be empty (nothing streamed).
  void setThrust(std::vector<std::uint16_t> commanded, std::vector<std::uint16_t> applied);
  void setNames(QStringList names);
  void setFullScale(double centiMilliNewton);
  const std::vector<std::uint16_t>& applied() const { return applied_; }
  const std::vector<std::uint16_t>& commanded() const { return commanded_; }
  QSize sizeHint() const override { return {320, 120}; }

 protected:
  void paintEvent(QPaintEvent* event) override;

 private:
  std::vector<std::uint16_t> commanded_, applied_;
  QStringList names_;
  double fullScale_ = 1000;  // 10 mN
};

/// The Testbed dock (Testbed ▸ Show Testbed Dock): live monitoring of a vehicle (or
/// cubeplan-testbed-sim) over the vehicle link, and replay of a recorded session.
///
/// Connect opens HOST:PORT on a thread of its own (a connect that hangs or fails never
/// blocks the GUI; a failure is shown in the dock, object "testbedMessage"); the dock then
/// runs a testbed::link::GroundStation and polls its non-blocking status() and
/// takeTelemetry() with a 25 Hz QTimer on the GUI thread. It shows the link state (Up,
/// Lost after 500 ms without STATE, Lost as well when the connection closes without
/// Disconnect, Closed after Disconnect), the link quality (round trip and its maximum,
/// loss, CRC errors and authentication failures of both ends, the vehicle's watchdog
/// trips, frames in and out), the vehicle's mode, Arm / Disarm / Reset, a large red ESTOP
/// (shortcut Space while connected), Fly Plan (the plan set with setPlan(), streamed at
/// 10 Hz as commands.csv is written) and Stop, per-fan bars (commanded and applied) and
/// the tracking error (position error of the vehicle against the plan at the same stream
/// time, mm) against time in a chart. Record writes the session's link log
/// (GroundOptions::logPath) to the chosen file; Replay plays a log's telemetry back
/// through the same display at its recorded pace, with no network (the set-points from
/// the log's FAN_CMD frames; the tracking error against the plan set with setPlan()).
///
/// The live vehicle and the plan's ghost at the stream time are reported through
/// linkVehicleChanged() / ghostTimeChanged() (main_window forwards them to the 3-D view).
/// Destroying the dock mid-flight closes the link (the vehicle stops by its watchdog or
/// the dropped connection); a connect still in progress finishes on its own thread and is
/// discarded.
class TestbedDock : public QWidget {
  Q_OBJECT

 public:
  explicit TestbedDock(QWidget* parent = nullptr);
  ~TestbedDock() override;

  /// The plan Fly Plan streams and the tracking error is measured against (null: none).
  void setPlan(std::shared_ptr<const planner::PlannedMotion> plan);
  const std::shared_ptr<const planner::PlannedMotion>& plan() const { return plan_; }

  /// What the Connect button does with the address and key fields (tests call it).
  void connectToVehicle();
  void disconnectFromVehicle();
  /// Plays a recorded link log back (what Replay Log… does after the file dialog); false
  /// with a message when it cannot be read.
  bool replayLog(const QString& path);

  /// What the dock shows, for tests and the status bar.
  QString linkStateText() const;
  QString modeText() const;
  bool connected() const { return station_ != nullptr; }
  bool connecting() const { return pending_ != nullptr; }
  bool replaying() const { return !replayRows_.empty(); }
  /// The ground station's last status (live only).
  std::optional<testbed::link::GroundStatus> lastStatus() const { return lastStatus_; }
  /// The vehicle's last STATE shown (live or replayed).
  std::optional<testbed::link::State> lastState() const { return lastState_; }
  /// Tracking-error samples shown in the chart: (stream time s, position error m).
  const std::vector<QPointF>& trackingError() const { return tracking_; }
  /// Milliseconds, on the ground station's clock, from the last STATE to the status that
  /// first said Lost (< 0 when none has): the link-lost rule makes it just over 500 ms;
  /// the dock shows it at the next poll (≤ 40 ms later).
  double msToLost() const { return msToLost_; }
  FanBars* fanBars() const { return fanBars_; }

 signals:
  /// The vehicle's latest pose on the table (x, y, θ); hidden (false) when no vehicle.
  void linkVehicleChanged(bool present, double x, double y, double theta);
  /// The plan time the ghost is drawn at (the stream time), or hidden (false).
  void ghostTimeChanged(bool present, double t);
  /// A one-line summary of what happened ("link up: tcp 127.0.0.1:5760", "ESTOP sent").
  void message(const QString& text);

 private:
  struct PendingConnect;
  void buildUi();
  void poll();
  double msSinceState(const testbed::link::GroundStatus& s) const;
  void finishConnect();
  void showTelemetry(const std::vector<testbed::link::TelemetryRow>& rows,
                     std::uint64_t streamStartUs, bool streaming);
  void showQuality(const testbed::link::GroundStatus& s);
  void updateButtons();
  void setMessage(const QString& text, bool error);
  void resetDisplay();
  void flyPlan();
  void stopFlying();
  void estop();
  void startReplay(std::vector<testbed::link::TelemetryRow> rows, std::uint64_t streamStartUs);
  void stopReplay();
  void chooseKey();
  void chooseRecord();
  void chooseReplay();

  QLineEdit* address_ = nullptr;
  QLineEdit* keyFile_ = nullptr;
  QCheckBox* record_ = nullptr;
  QLineEdit* recordPath_ = nullptr;
  QPushButton* connect_ = nullptr;
  QPushButton* disconnect_ = nullptr;
  QPushButton* replay_ = nullptr;
  QPushButton* stopReplay_ = nullptr;
  QLabel* state_ = nullptr;
  QLabel* mode_ = nullptr;
  QLabel* quality_ = nullptr;
  QLabel* message_ = nullptr;
  QPushButton* arm_ = nullptr;
  QPushButton* disarm_ = nullptr;
  QPushButton* reset_ = nullptr;
  QPushButton* estop_ = nullptr;
  QShortcut* estopShortcut_ = nullptr;
  QPushButton* fly_ = nullptr;
  QPushButton* stop_ = nullptr;
  QLabel* flyState_ = nullptr;
  FanBars* fanBars_ = nullptr;
  QChart* chart_ = nullptr;
  QLineSeries* series_ = nullptr;
  QValueAxis* axisX_ = nullptr;
  QValueAxis* axisY_ = nullptr;
  QTimer* timer_ = nullptr;

  std::shared_ptr<const planner::PlannedMotion> plan_;
  std::shared_ptr<testbed::link::SequenceCommandSource> source_;  // the plan flown
  std::shared_ptr<PendingConnect> pending_;
  std::unique_ptr<testbed::link::GroundStation> station_;
  bool userClosed_ = false;
  std::optional<testbed::link::GroundStatus> lastStatus_;
  std::optional<testbed::link::State> lastState_;
  std::uint64_t lastStateGroundUs_ = 0;
  QElapsedTimer sinceState_;
  double msToLost_ = -1;
  bool lostShown_ = false;
  bool noStateShown_ = false;
  std::uint64_t chartStreamStartUs_ = 0;
  bool chartActive_ = false;
  std::vector<QPointF> tracking_;

  std::vector<testbed::link::TelemetryRow> replayRows_;
  std::size_t replayNext_ = 0;
  std::uint64_t replayStreamStartUs_ = 0;
  std::vector<std::pair<std::uint64_t, std::vector<std::uint16_t>>> replayCommands_;
  QElapsedTimer replayClock_;
};

}  // namespace cubeplan::widgets
