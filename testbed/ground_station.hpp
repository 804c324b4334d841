#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "testbed/link_frame.hpp"
#include "testbed/link_transport.hpp"

namespace cubeplan::planner {
class PlannedMotion;
}

/// The ground side of the link (Qt-free): connect, arm, stream fan commands, heartbeat,
/// disarm, ESTOP; link quality; a log of every frame that can be replayed.
namespace cubeplan::testbed::link {

inline constexpr std::uint64_t kHeartbeatPeriodUs = 100'000;  ///< 10 Hz
inline constexpr std::uint64_t kLinkLostUs = 500'000;         ///< no STATE for this long: lost
inline constexpr std::uint64_t kPingPeriodUs = 500'000;       ///< round-trip probes, 2 Hz

/// What the ground station streams: fan set-points at a control rate. The real-time
/// re-planner implements this too. Called from the ground station's worker thread only.
class CommandSource {
 public:
  virtual ~CommandSource() = default;
  /// Seconds between commands, > 0.
  virtual double period() const = 0;
  /// The set-points (0.01 mN, one per fan) for the step starting `t` seconds after
  /// streaming began, given the flown vehicle's latest STATE (none before the first);
  /// nullopt when the source is finished.
  virtual std::optional<std::vector<std::uint16_t>> next(double t,
                                                         const std::optional<State>& latest) = 0;
};

/// A fixed sequence, zero-order hold: row k holds from times[k] until times[k + 1]; the
/// source finishes at the last row's time.
class SequenceCommandSource final : public CommandSource {
 public:
  SequenceCommandSource(std::vector<double> times, std::vector<std::vector<std::uint16_t>> thrust);
  /// From the text of a commands.csv (`t,force_x,…,torque_z,<fan names…>`, fan columns in
  /// N): throws planner::InvalidInput("commands.csv", …) naming the line for malformed
  /// rows, a negative thrust, one above 0.65535 N, or fewer than two rows.
  /// `minimumThrust` (N, one per fan, e.g. minimumThrusts(layout)): when given, the rows are
  /// modulated for it (see modulateMinimumThrust).
  static SequenceCommandSource fromCommandsCsv(const std::string& text,
                                               const std::vector<double>& minimumThrust = {});
  /// From a plan in memory, sampled at `rate` Hz (as commands.csv is written); modulated
  /// for `minimumThrust` when given.
  static SequenceCommandSource fromPlannedMotion(const planner::PlannedMotion& motion, double rate,
                                                 const std::vector<double>& minimumThrust = {});
  /// Rewrites the rows for fans that give no thrust below `minimum` (N, one per fan): each
  /// row's set-points pass through a MinimumThrustModulator over the row's duration, so a
  /// sub-minimum set-point is accumulated as impulse and flown as one row at the minimum
  /// once half a row's worth has built up. Each fan's impulse over the sequence stays within
  /// one minimum impulse bit (min × row duration) of the commanded; no set-point is left in
  /// (0, min). Throws planner::InvalidInput("minimum_thrust", …) for a count other than
  /// fanCount() or a negative value.
  void modulateMinimumThrust(const std::vector<double>& minimum);
  double period() const override { return period_; }
  std::optional<std::vector<std::uint16_t>> next(double t,
                                                 const std::optional<State>& latest) override;
  std::size_t fanCount() const { return thrust_.empty() ? 0 : thrust_.front().size(); }
  double duration() const { return times_.back() - times_.front(); }
  const std::vector<double>& times() const { return times_; }
  const std::vector<std::vector<std::uint16_t>>& thrust() const { return thrust_; }

 private:
  std::vector<double> times_;
  std::vector<std::vector<std::uint16_t>> thrust_;
  double period_ = 0.1;
};

enum class LinkState { Connecting, Up, Lost, Closed };
const char* linkStateName(LinkState s);

/// One STATE received, with the ground's receive time.
struct TelemetryRow {
  std::uint64_t groundUs = 0;  ///< ground clock at reception, µs since the station started
  std::uint8_t vehicle = 0;
  State state;
};

/// A read-only snapshot of the link for the CLI and the GUI.
struct GroundStatus {
  LinkState link = LinkState::Connecting;
  std::string peer;
  std::optional<State> latest;  ///< the flown vehicle's last STATE
  std::uint64_t groundUs = 0;
  double rttMs = -1;               ///< last PING round trip; < 0 before the first
  double rttMaxMs = -1;            ///< the largest so far
  double loss = 0;                 ///< fraction of the vehicle's frames missing (gaps in its seq)
  std::uint64_t crcErrors = 0;     ///< ours (frames from the vehicle that failed checks)
  std::uint64_t authFailures = 0;  ///< ours
  std::uint64_t framesIn = 0, framesOut = 0;
  bool streaming = false;  ///< a command source is being flown
  bool finished = false;   ///< the last source ran to its end
  double streamTime = 0;   ///< s into the current source
  /// Ground µs (the clock of TelemetryRow::groundUs) at which the current or last source
  /// began: a STATE received at groundUs is (groundUs − streamStartUs)·1e-6 s into it.
  std::uint64_t streamStartUs = 0;
  std::optional<Ack> lastAck;
  std::uint64_t acksRejected = 0;  ///< ACKs with a non-zero result
  std::string lastError;           ///< e.g. "ARM rejected: wrong mode"
};

struct GroundOptions {
  Key key;                   ///< non-empty: our frames are tagged and the vehicle's must be
  std::uint8_t vehicle = 0;  ///< the vehicle flown (its STATE is `latest`)
  std::string logPath;       ///< non-empty: every frame and telemetry row (see LinkLog)
  /// Lock-step with a simulator run with --lockstep: the ground's clock is virtual and
  /// advances 10 ms per step once the simulator has answered the step's PING.
  bool lockstep = false;
  bool disarmAtEnd = true;  ///< DISARM when a command source finishes
};

/// Runs the link on a worker thread (std::jthread) from construction to destruction or
/// close(): receives and decodes, sends HEARTBEAT at 10 Hz and PING at 2 Hz, streams the
/// current command source, counts the link lost after 500 ms without STATE.
///
/// Thread-safety: every public member may be called from any thread; commands are queued
/// to the worker and never block on the network. The destructor stops the worker (an
/// ARMED vehicle then stops by its watchdog or the connection drop).
class GroundStation {
 public:
  GroundStation(std::unique_ptr<Transport> transport, GroundOptions options = {});
  ~GroundStation();
  GroundStation(const GroundStation&) = delete;
  GroundStation& operator=(const GroundStation&) = delete;

  void arm();
  void disarm();
  void estop();
  void reset();
  /// Streams `source` from now (replacing one being flown).
  void fly(std::shared_ptr<CommandSource> source);
  /// Stops streaming: fans 0 (one FAN_CMD of zeros when ARMED), the vehicle stays ARMED.
  void stopFlying();
  /// Sends any message as the next frame (tests, tools).
  void sendRaw(const Message& m, std::uint8_t vehicle);
  /// Closes the connection and stops the worker.
  void close();

  GroundStatus status() const;
  /// STATE rows received since the last call (all vehicles), oldest first.
  std::vector<TelemetryRow> takeTelemetry();
  /// Blocks the caller until `pred(status())` holds or `timeout` passes (for the CLI and
  /// tests; never call it from a GUI thread). True when it held.
  bool waitFor(const std::function<bool(const GroundStatus&)>& pred,
               std::chrono::milliseconds timeout) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A link log: `F <ground µs> <tx|rx> <hex>` for every frame, `T <ground µs> <vehicle>
/// <t_us> <x> <y> <θ> <vx> <vy> <ω> <mode> <n> <thrust…> <watchdog_trips> <crc_errors>
/// <rejected>` for every STATE, after a `# cubeplan link log 1` line.
struct LinkLogEntry {
  std::uint64_t groundUs = 0;
  bool sent = false;  ///< tx (ground → vehicle) or rx
  std::vector<std::uint8_t> bytes;
};
/// Reads a log's frames back; throws std::runtime_error naming the file and line.
std::vector<LinkLogEntry> readLinkLog(const std::string& path);
/// The STATE rows a log's received frames carry (decoded again), in order.
std::vector<TelemetryRow> telemetryFromLog(const std::vector<LinkLogEntry>& log,
                                           const Key& key = {});

}  // namespace cubeplan::testbed::link
