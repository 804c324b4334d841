#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <stop_token>
#include <vector>

#include "testbed/link_frame.hpp"
#include "testbed/link_transport.hpp"

/// The vehicle side of the link: the rules vehicle firmware runs (docs/link-protocol.md)
/// as a pure state machine with an injected clock, and the server loop that runs it over
/// a transport for one or more simulated (or real) vehicles.
namespace cubeplan::testbed::link {

inline constexpr std::uint64_t kWatchdogUs = 200'000;    ///< no valid FAN_CMD or HEARTBEAT
inline constexpr std::uint64_t kStatePeriodUs = 20'000;  ///< STATE at 50 Hz (≥ 20 Hz required)

/// One vehicle's link state machine: SAFE / ARMED / ESTOP, the replay check, the thrust
/// range check, the 200 ms watchdog and a FAN_CMD's valid_for_ms. Times are the
/// vehicle's monotonic clock in µs, passed in (tests drive it by hand). Not thread-safe.
class VehicleController {
 public:
  /// `maxThrust`: each fan's maximum, 0.01 mN (its size is the fan count).
  explicit VehicleController(std::vector<std::uint16_t> maxThrust);

  /// A new ground connection: SAFE, fans 0, a fresh sequence (any seq is accepted next).
  void connectionOpened(std::uint64_t nowUs);
  /// The connection is gone: fans 0 and SAFE at once (a watchdog trip when ARMED).
  void connectionLost();
  /// Acts on a frame addressed to this vehicle (decoded, CRC and tag already checked by
  /// the FrameDecoder). Returns the ACK for ARM, DISARM, ESTOP, RESET and FAN_CMD
  /// (accepted or the reason not); HEARTBEAT and PING get none (PING is answered with
  /// PONG by the server).
  std::optional<Ack> handle(const Frame& frame, std::uint64_t nowUs);
  /// Runs the watchdog at `nowUs`; true when it tripped (fans 0, SAFE).
  bool tick(std::uint64_t nowUs);

  /// Counts frames dropped before reaching the controller (unauthenticated) as rejected.
  void countRejected(std::uint32_t n) { rejected_ += n; }
  /// Counts frames the connection's decoder dropped (bad magic, version, length, CRC).
  void countCrcErrors(std::uint32_t n) { crcErrors_ += n; }

  Mode mode() const { return mode_; }
  /// The thrust the fans are commanded to now, 0.01 mN.
  const std::vector<std::uint16_t>& appliedThrust() const { return applied_; }
  std::uint32_t lastSeqReceived() const { return lastSeq_; }
  std::uint32_t watchdogTrips() const { return watchdogTrips_; }
  std::uint32_t crcErrors() const { return crcErrors_; }
  std::uint32_t rejected() const { return rejected_; }
  std::size_t fanCount() const { return maxThrust_.size(); }

 private:
  void stopFans();
  Ack reject(const Frame& f, AckResult why);
  std::vector<std::uint16_t> maxThrust_;
  std::vector<std::uint16_t> applied_;
  Mode mode_ = Mode::Safe;
  bool haveSeq_ = false;
  std::uint32_t lastSeq_ = 0;
  std::uint64_t lastFeedUs_ = 0;
  std::optional<std::uint64_t> validUntilUs_;
  std::uint32_t watchdogTrips_ = 0;
  std::uint32_t crcErrors_ = 0;
  std::uint32_t rejected_ = 0;
};

/// The pose and rates a vehicle reports, table frame (m, rad, m/s, rad/s).
struct PlanarPose {
  double x = 0, y = 0, theta = 0, vx = 0, vy = 0, omega = 0;
};

/// What the server drives: the vehicles' bodies (a simulation, or firmware's fan driver
/// and pose estimate). Called from the server's thread only.
class VehiclePlant {
 public:
  virtual ~VehiclePlant() = default;
  virtual int vehicleCount() const = 0;
  /// Each fan's maximum thrust, 0.01 mN.
  virtual std::vector<std::uint16_t> maxThrust(int vehicle) const = 0;
  /// New fan set-points, 0.01 mN (all 0 when the vehicle is SAFE or ESTOP).
  virtual void setThrust(int vehicle, std::span<const std::uint16_t> thrust) = 0;
  /// Advances the bodies to time `tUs` (the server's clock, µs, never decreasing).
  virtual void advanceTo(std::uint64_t tUs) = 0;
  virtual PlanarPose pose(int vehicle) const = 0;
};

struct VehicleServerOptions {
  Key key;  ///< non-empty: only frames with a valid tag are acted on; ours are tagged
  /// Lock-step: the server's clock follows the t_us of the ground's frames (from 0 at the
  /// first one) instead of the wall clock, so a ground station with a virtual clock can
  /// fly faster than real time, identically every run. Simulation only.
  bool lockstep = false;
  std::uint64_t stepUs = 1000;  ///< watchdog and plant step (1 kHz)
};

/// Counters of one served connection, for the program's log line.
struct ServedConnection {
  std::uint64_t framesIn = 0;
  std::uint64_t framesOut = 0;
  std::uint64_t crcErrors = 0;
  std::uint64_t authFailures = 0;
};

/// The link server: on each connection, STATE for every vehicle from the first moment
/// (then at 50 Hz and at once on every mode change), the controllers' rules, ACK and PONG
/// replies. Frames for vehicle 255 go to every vehicle. Each vehicle's controller and
/// counters live as long as the server; each connection starts SAFE with a fresh
/// sequence. Not thread-safe: one thread runs serve().
class VehicleServer {
 public:
  VehicleServer(VehiclePlant& plant, VehicleServerOptions options = {});
  /// Serves `transport` until it closes or `stop` is requested; then fans 0 and SAFE.
  ServedConnection serve(Transport& transport, std::stop_token stop);
  const VehicleController& controller(int vehicle) const { return controllers_.at(vehicle); }
  /// The server's clock now (µs since it was made; in lock-step, the simulated time).
  std::uint64_t nowUs() const { return simUs_; }

 private:
  void advance(std::uint64_t tUs, Transport& t);
  void sendState(int vehicle, Transport& t);
  void send(int vehicle, const Message& m, Transport& t);
  VehiclePlant& plant_;
  VehicleServerOptions options_;
  std::vector<VehicleController> controllers_;
  std::uint64_t simUs_ = 0;
  std::uint64_t nextStateUs_ = 0;
  std::uint32_t seq_ = 0;
  ServedConnection counters_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace cubeplan::testbed::link
