#include "testbed/ground_station.hpp"

#include <algorithm>
#include <array>
#include <cinttypes>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "planner/errors.hpp"
#include "planner/export.hpp"
#include "planner/planned_motion.hpp"
#include "testbed/minimum_thrust_modulator.hpp"

namespace cubeplan::testbed::link {

namespace {

constexpr std::uint64_t kLockstepStepUs = 10'000;
constexpr std::size_t kMaxQueuedTelemetry = 100'000;

std::string hex(std::span<const std::uint8_t> bytes) {
  static const char* digits = "0123456789abcdef";
  std::string s;
  s.reserve(bytes.size() * 2);
  for (std::uint8_t b : bytes) {
    s.push_back(digits[b >> 4]);
    s.push_back(digits[b & 15]);
  }
  return s;
}

std::vector<std::uint16_t> zerosLike(std::size_t n) {
  return std::vector<std::uint16_t>(n, 0);
}

}  // namespace

const char* linkStateName(LinkState s) {
  switch (s) {
    case LinkState::Connecting:
      return "connecting";
    case LinkState::Up:
      return "up";
    case LinkState::Lost:
      return "lost";
    case LinkState::Closed:
      return "closed";
  }
  return "?";
}

// ---- command sources --------------------------------------------------------------

SequenceCommandSource::SequenceCommandSource(std::vector<double> times,
                                             std::vector<std::vector<std::uint16_t>> thrust)
    : times_(std::move(times)), thrust_(std::move(thrust)) {
  if (times_.size() < 2 || times_.size() != thrust_.size()) {
    throw planner::InvalidInput("commands", "need at least two rows of times and thrusts");
  }
  for (std::size_t k = 1; k < times_.size(); ++k) {
    if (!(times_[k] > times_[k - 1])) {
      throw planner::InvalidInput("commands",
                                  "row " + std::to_string(k + 1) + ": times must increase");
    }
    if (thrust_[k].size() != thrust_[0].size()) {
      throw planner::InvalidInput("commands",
                                  "row " + std::to_string(k + 1) + ": a different number of fans");
    }
  }
  period_ = times_[1] - times_[0];
}

SequenceCommandSource SequenceCommandSource::fromCommandsCsv(
    const std::string& text, const std::vector<double>& minimumThrust) {
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line)) {
    throw planner::InvalidInput("commands.csv", "is empty");
  }
  const std::size_t columns =
      static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1;
  if (line.rfind("t,force_x,force_y,force_z,torque_x,torque_y,torque_z,", 0) != 0 || columns < 8) {
    throw planner::InvalidInput("commands.csv",
                                "line 1: expected t,force_x,…,torque_z and one column per fan");
  }
  // Fan columns: those after the wrench and before any PWM on-time columns.
  std::vector<std::string> names;
  {
    std::istringstream h(line);
    std::string name;
    while (std::getline(h, name, ',')) {
      names.push_back(name);
    }
  }
  std::size_t fans = 0;
  for (std::size_t c = 7; c < names.size() && names[c].find("_on_time") == std::string::npos; ++c) {
    ++fans;
  }
  std::vector<double> times;
  std::vector<std::vector<std::uint16_t>> thrust;
  int lineNo = 1;
  while (std::getline(in, line)) {
    ++lineNo;
    if (line.empty()) {
      continue;
    }
    std::vector<double> v;
    const char* p = line.c_str();
    for (;;) {
      char* end = nullptr;
      const double x = std::strtod(p, &end);
      if (end == p || !std::isfinite(x)) {
        throw planner::InvalidInput("commands.csv", "line " + std::to_string(lineNo) +
                                                        ": expected a number in column " +
                                                        std::to_string(v.size() + 1));
      }
      v.push_back(x);
      if (*end != ',') {
        break;
      }
      p = end + 1;
    }
    if (v.size() != names.size()) {
      throw planner::InvalidInput(
          "commands.csv", "line " + std::to_string(lineNo) + ": " + std::to_string(v.size()) +
                              " columns, expected " + std::to_string(names.size()));
    }
    std::vector<std::uint16_t> row;
    for (std::size_t f = 0; f < fans; ++f) {
      const double centiMilliNewton = std::round(v[7 + f] / 1e-5);
      if (centiMilliNewton < 0 || centiMilliNewton > 65535) {
        throw planner::InvalidInput("commands.csv", "line " + std::to_string(lineNo) + ": " +
                                                        names[7 + f] +
                                                        ": a fan thrust must be in [0, 0.65535] N");
      }
      row.push_back(static_cast<std::uint16_t>(centiMilliNewton));
    }
    times.push_back(v[0]);
    thrust.push_back(std::move(row));
  }
  if (times.size() < 2) {
    throw planner::InvalidInput("commands.csv", "needs at least two rows");
  }
  SequenceCommandSource source(std::move(times), std::move(thrust));
  if (!minimumThrust.empty()) {
    source.modulateMinimumThrust(minimumThrust);
  }
  return source;
}

SequenceCommandSource SequenceCommandSource::fromPlannedMotion(
    const planner::PlannedMotion& motion, double rate, const std::vector<double>& minimumThrust) {
  return fromCommandsCsv(planner::commandsCsv(motion, rate), minimumThrust);
}

void SequenceCommandSource::modulateMinimumThrust(const std::vector<double>& minimum) {
  if (minimum.size() != fanCount()) {
    throw planner::InvalidInput("minimum_thrust", std::to_string(minimum.size()) + " values for " +
                                                      std::to_string(fanCount()) + " fans");
  }
  constexpr double kUnit = 1e-5;  // N per set-point count (0.01 mN)
  MinimumThrustModulator modulator(minimum, std::vector<double>(minimum.size(), 65535 * kUnit),
                                   period_);
  std::vector<double> n(fanCount());
  for (std::size_t k = 0; k + 1 < times_.size(); ++k) {
    for (std::size_t i = 0; i < n.size(); ++i) {
      n[i] = kUnit * thrust_[k][i];
    }
    const std::vector<double> u = modulator.next(n, times_[k + 1] - times_[k]);
    for (std::size_t i = 0; i < n.size(); ++i) {
      // Up to the next count when rounding would take a firing fan below its minimum.
      double c = std::round(u[i] / kUnit);
      if (u[i] > 0.0 && c * kUnit < minimum[i]) {
        c = std::ceil(minimum[i] / kUnit - 1e-9);
      }
      thrust_[k][i] = static_cast<std::uint16_t>(std::clamp(c, 0.0, 65535.0));
    }
  }
}

std::optional<std::vector<std::uint16_t>> SequenceCommandSource::next(double t,
                                                                      const std::optional<State>&) {
  const double at = times_.front() + t;
  if (at >= times_.back() - 1e-9) {
    return std::nullopt;
  }
  const auto it = std::upper_bound(times_.begin(), times_.end(), at + 1e-9);
  const std::size_t k =
      static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, it - times_.begin() - 1));
  return thrust_[k];
}

// ---- the ground station -----------------------------------------------------------

struct GroundStation::Impl {
  enum class Op { Arm, Disarm, Estop, Reset, Fly, StopFlying, Raw };
  struct Request {
    Op op;
    std::shared_ptr<CommandSource> source;
    Message raw;
    std::uint8_t vehicle = 0;
  };

  std::unique_ptr<Transport> transport;
  GroundOptions options;
  FrameDecoder decoder;
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();

  mutable std::mutex mutex;  // guards status, telemetry, requests
  mutable std::condition_variable changed;
  GroundStatus status;
  std::deque<TelemetryRow> telemetry;
  std::deque<Request> requests;

  // Worker-only state.
  std::uint32_t seq = 0;
  std::uint64_t virtualUs = 0;
  std::uint64_t lastStateUs = 0;
  bool haveState = false;
  std::uint32_t lastVehicleSeq = 0;
  std::uint32_t firstVehicleSeq = 0;
  std::uint64_t vehicleFrames = 0;
  std::map<std::uint32_t, std::chrono::steady_clock::time_point> pings;
  std::shared_ptr<CommandSource> source;
  std::uint64_t sourceStartUs = 0;
  std::uint64_t nextCommandUs = 0;
  std::size_t fanCount = 0;
  std::ofstream log;
  std::string logPart;
  std::jthread worker;

  Impl(std::unique_ptr<Transport> t, GroundOptions o)
      : transport(std::move(t)), options(std::move(o)), decoder(options.key) {
    status.peer = transport->describe();
    if (!options.logPath.empty()) {
      logPart = options.logPath + ".part";
      log.open(logPart, std::ios::trunc);
      if (!log) {
        throw std::runtime_error(options.logPath + ": cannot write the link log");
      }
      log << "# cubeplan link log 1\n";
    }
  }

  std::uint64_t wallUs() const {
    return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                          std::chrono::steady_clock::now() - start)
                                          .count());
  }
  std::uint64_t nowUs() const { return options.lockstep ? virtualUs : wallUs(); }

  void logFrame(bool sent, std::span<const std::uint8_t> bytes) {
    if (log.is_open()) {
      log << "F " << nowUs() << (sent ? " tx " : " rx ") << hex(bytes) << '\n';
    }
  }

  std::uint32_t send(const Message& m, std::uint8_t vehicle) {
    const std::uint32_t s = ++seq;
    const auto bytes = encodeMessage(vehicle, s, nowUs(), m, options.key);
    logFrame(true, bytes);
    if (transport->send(bytes)) {
      std::lock_guard lock(mutex);
      ++status.framesOut;
    }
    return s;
  }

  Mode believedMode() {
    std::lock_guard lock(mutex);
    return status.latest ? status.latest->mode : Mode::Safe;
  }

  void handleFrame(const Frame& f) {
    // Gaps in the vehicle's sequence are frames lost on the way.
    if (vehicleFrames == 0) {
      firstVehicleSeq = f.seq;
    }
    lastVehicleSeq = std::max(lastVehicleSeq, f.seq);
    ++vehicleFrames;
    const auto m = decodePayload(f.type, f.payload);
    std::unique_lock lock(mutex);
    ++status.framesIn;
    const double expected = static_cast<double>(lastVehicleSeq - firstVehicleSeq) + 1.0;
    status.loss = std::max(0.0, 1.0 - static_cast<double>(vehicleFrames) / expected);
    if (!m) {
      return;
    }
    if (const auto* s = std::get_if<State>(&*m)) {
      TelemetryRow row{nowUs(), f.vehicle, *s};
      if (log.is_open()) {
        log << "T " << row.groundUs << ' ' << int(f.vehicle) << ' ' << s->tUs << ' ' << s->x << ' '
            << s->y << ' ' << s->theta << ' ' << s->vx << ' ' << s->vy << ' ' << s->omega << ' '
            << int(s->mode) << ' ' << s->thrust.size();
        for (auto v : s->thrust) {
          log << ' ' << v;
        }
        log << ' ' << s->watchdogTrips << ' ' << s->crcErrors << ' ' << s->rejected << '\n';
      }
      if (f.vehicle == options.vehicle) {
        status.latest = *s;
        fanCount = s->thrust.size();
        lastStateUs = nowUs();
        haveState = true;
        status.link = LinkState::Up;
      }
      telemetry.push_back(std::move(row));
      if (telemetry.size() > kMaxQueuedTelemetry) {
        telemetry.pop_front();
      }
    } else if (const auto* a = std::get_if<Ack>(&*m)) {
      status.lastAck = *a;
      if (a->result != AckResult::Accepted) {
        ++status.acksRejected;
        status.lastError = std::string(messageTypeName(a->type)) + " (seq " +
                           std::to_string(a->seq) + ") rejected: " + ackResultName(a->result);
      }
    } else if (const auto* p = std::get_if<Pong>(&*m)) {
      const auto it = pings.find(p->seq);
      if (it != pings.end()) {
        const double ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - it->second)
                .count();
        status.rttMs = ms;
        status.rttMaxMs = std::max(status.rttMaxMs, ms);
        pings.erase(pings.begin(), std::next(it));
      }
    }
  }

  // Reads what is there (waiting up to `timeout`); returns whether anything came.
  bool pump(std::chrono::milliseconds timeout) {
    std::array<std::uint8_t, 4096> buffer{};
    const std::size_t n = transport->receive(buffer, timeout);
    if (n > 0) {
      decoder.feed(std::span(buffer.data(), n));
      while (auto f = decoder.next()) {
        logFrame(false, encodeFrame(*f, options.key));
        handleFrame(*f);
      }
    }
    std::lock_guard lock(mutex);
    status.crcErrors = decoder.crcErrors();
    status.authFailures = decoder.authFailures();
    status.groundUs = nowUs();
    if (!transport->open()) {
      status.link = LinkState::Closed;
    } else if (haveState && nowUs() > lastStateUs + kLinkLostUs) {
      status.link = LinkState::Lost;
    }
    changed.notify_all();
    return n > 0;
  }

  void handleRequests() {
    std::deque<Request> todo;
    {
      std::lock_guard lock(mutex);
      todo.swap(requests);
    }
    for (auto& r : todo) {
      switch (r.op) {
        case Op::Arm:
          send(Arm{}, options.vehicle);
          break;
        case Op::Disarm:
          send(Disarm{}, options.vehicle);
          break;
        case Op::Estop:
          source.reset();
          send(Estop{}, options.vehicle);
          setStreaming(false, false);
          break;
        case Op::Reset:
          send(Reset{}, options.vehicle);
          break;
        case Op::Fly:
          source = r.source;
          sourceStartUs = nowUs();
          nextCommandUs = sourceStartUs;
          setStreaming(true, false);
          {
            std::lock_guard lock(mutex);
            status.streamStartUs = sourceStartUs;
          }
          break;
        case Op::StopFlying:
          if (source) {
            source.reset();
            if (believedMode() == Mode::Armed && fanCount > 0) {
              send(FanCmd{zerosLike(fanCount), 0}, options.vehicle);
            }
            setStreaming(false, false);
          }
          break;
        case Op::Raw:
          send(r.raw, r.vehicle);
          break;
      }
    }
  }

  void setStreaming(bool on, bool finished) {
    std::lock_guard lock(mutex);
    status.streaming = on;
    status.finished = finished;
    if (on) {
      status.streamTime = 0;
    }
  }

  void stream() {
    if (!source || nowUs() < nextCommandUs) {
      return;
    }
    const double t = static_cast<double>(nextCommandUs - sourceStartUs) * 1e-6;
    std::optional<State> latest;
    {
      std::lock_guard lock(mutex);
      latest = status.latest;
      status.streamTime = t;
    }
    const auto cmd = source->next(t, latest);
    if (!cmd) {
      source.reset();
      if (options.disarmAtEnd) {
        send(Disarm{}, options.vehicle);
      }
      setStreaming(false, true);
      return;
    }
    const double periodMs = source->period() * 1000.0;
    // Valid for two periods: one late command does not stop the fans, a dead ground does.
    const auto validFor =
        static_cast<std::uint16_t>(std::clamp(std::ceil(2.0 * periodMs), 1.0, 65535.0));
    send(FanCmd{*cmd, validFor}, options.vehicle);
    nextCommandUs += static_cast<std::uint64_t>(std::llround(source->period() * 1e6));
  }

  void runRealTime(std::stop_token stop) {
    std::uint64_t nextHeartbeat = 0;
    std::uint64_t nextPing = 0;
    while (!stop.stop_requested() && transport->open()) {
      handleRequests();
      const std::uint64_t now = nowUs();
      if (now >= nextHeartbeat) {
        send(Heartbeat{believedMode(), lastVehicleSeq}, options.vehicle);
        nextHeartbeat = now + kHeartbeatPeriodUs;
      }
      if (now >= nextPing) {
        const std::uint32_t s = send(Ping{}, options.vehicle);
        pings[s] = std::chrono::steady_clock::now();
        nextPing = now + kPingPeriodUs;
      }
      stream();
      std::uint64_t wake = std::min(nextHeartbeat, nextPing);
      if (source) {
        wake = std::min(wake, nextCommandUs);
      }
      const std::uint64_t n = nowUs();
      const auto waitMs = wake > n ? std::min<std::uint64_t>(5, (wake - n) / 1000) : 0;
      pump(std::chrono::milliseconds(waitMs));
    }
  }

  void runLockstep(std::stop_token stop) {
    std::uint64_t nextHeartbeat = 0;
    while (!stop.stop_requested() && transport->open()) {
      handleRequests();
      if (virtualUs >= nextHeartbeat) {
        send(Heartbeat{believedMode(), lastVehicleSeq}, options.vehicle);
        nextHeartbeat = virtualUs + kHeartbeatPeriodUs;
      }
      stream();
      const std::uint32_t s = send(Ping{}, options.vehicle);
      pings[s] = std::chrono::steady_clock::now();
      // Wait (wall clock) for the simulator to answer: it has then advanced to virtualUs.
      const auto deadline =
          std::chrono::steady_clock::now() + std::chrono::microseconds(kLinkLostUs);
      bool answered = false;
      while (!answered && !stop.stop_requested() && transport->open()) {
        pump(std::chrono::milliseconds(2));
        answered = !pings.contains(s);
        if (!answered && std::chrono::steady_clock::now() > deadline) {
          std::lock_guard lock(mutex);
          status.link = LinkState::Lost;
          changed.notify_all();
        }
      }
      if (answered) {
        virtualUs += kLockstepStepUs;
      }
    }
  }

  void finish() {
    {
      std::lock_guard lock(mutex);
      status.link = LinkState::Closed;
      status.streaming = false;
      changed.notify_all();
    }
    transport->close();
    if (log.is_open()) {
      log.close();
      std::error_code ec;
      std::filesystem::rename(logPart, options.logPath, ec);
    }
  }
};

GroundStation::GroundStation(std::unique_ptr<Transport> transport, GroundOptions options)
    : impl_(std::make_unique<Impl>(std::move(transport), std::move(options))) {
  Impl* impl = impl_.get();
  impl_->worker = std::jthread([impl](std::stop_token stop) {
    if (impl->options.lockstep) {
      impl->runLockstep(stop);
    } else {
      impl->runRealTime(stop);
    }
    impl->finish();
  });
}

GroundStation::~GroundStation() {
  close();
}

void GroundStation::close() {
  if (impl_->worker.joinable()) {
    impl_->worker.request_stop();
    impl_->worker.join();
  }
}

void GroundStation::arm() {
  std::lock_guard lock(impl_->mutex);
  impl_->requests.push_back({Impl::Op::Arm, nullptr, Ping{}, 0});
}
void GroundStation::disarm() {
  std::lock_guard lock(impl_->mutex);
  impl_->requests.push_back({Impl::Op::Disarm, nullptr, Ping{}, 0});
}
void GroundStation::estop() {
  std::lock_guard lock(impl_->mutex);
  impl_->requests.push_back({Impl::Op::Estop, nullptr, Ping{}, 0});
}
void GroundStation::reset() {
  std::lock_guard lock(impl_->mutex);
  impl_->requests.push_back({Impl::Op::Reset, nullptr, Ping{}, 0});
}
void GroundStation::fly(std::shared_ptr<CommandSource> source) {
  std::lock_guard lock(impl_->mutex);
  impl_->requests.push_back({Impl::Op::Fly, std::move(source), Ping{}, 0});
}
void GroundStation::stopFlying() {
  std::lock_guard lock(impl_->mutex);
  impl_->requests.push_back({Impl::Op::StopFlying, nullptr, Ping{}, 0});
}
void GroundStation::sendRaw(const Message& m, std::uint8_t vehicle) {
  std::lock_guard lock(impl_->mutex);
  impl_->requests.push_back({Impl::Op::Raw, nullptr, m, vehicle});
}

GroundStatus GroundStation::status() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->status;
}

std::vector<TelemetryRow> GroundStation::takeTelemetry() {
  std::lock_guard lock(impl_->mutex);
  std::vector<TelemetryRow> rows(impl_->telemetry.begin(), impl_->telemetry.end());
  impl_->telemetry.clear();
  return rows;
}

bool GroundStation::waitFor(const std::function<bool(const GroundStatus&)>& pred,
                            std::chrono::milliseconds timeout) const {
  std::unique_lock lock(impl_->mutex);
  return impl_->changed.wait_for(lock, timeout, [&] { return pred(impl_->status); });
}

// ---- the log ----------------------------------------------------------------------

std::vector<LinkLogEntry> readLinkLog(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw std::runtime_error(path + ": cannot read the link log");
  }
  std::vector<LinkLogEntry> out;
  std::string line;
  int lineNo = 0;
  while (std::getline(in, line)) {
    ++lineNo;
    if (lineNo == 1) {
      if (line != "# cubeplan link log 1") {
        throw std::runtime_error(path + ":1: not a cubeplan link log");
      }
      continue;
    }
    if (line.empty() || line[0] != 'F') {
      continue;  // telemetry rows are derived from the frames
    }
    std::istringstream s(line);
    char tag = 0;
    LinkLogEntry e;
    std::string dir, h;
    if (!(s >> tag >> e.groundUs >> dir >> h) || (dir != "tx" && dir != "rx") ||
        h.size() % 2 != 0) {
      throw std::runtime_error(path + ":" + std::to_string(lineNo) + ": malformed frame line");
    }
    e.sent = dir == "tx";
    for (std::size_t i = 0; i < h.size(); i += 2) {
      const auto nibble = [&](char c) -> int {
        if (c >= '0' && c <= '9')
          return c - '0';
        if (c >= 'a' && c <= 'f')
          return c - 'a' + 10;
        throw std::runtime_error(path + ":" + std::to_string(lineNo) + ": malformed hex");
      };
      e.bytes.push_back(static_cast<std::uint8_t>(nibble(h[i]) * 16 + nibble(h[i + 1])));
    }
    out.push_back(std::move(e));
  }
  return out;
}

std::vector<TelemetryRow> telemetryFromLog(const std::vector<LinkLogEntry>& log, const Key& key) {
  std::vector<TelemetryRow> rows;
  FrameDecoder d(key);
  for (const auto& e : log) {
    if (e.sent) {
      continue;
    }
    d.feed(e.bytes);
    while (auto f = d.next()) {
      if (f->type != MessageType::State) {
        continue;
      }
      if (auto m = decodePayload(f->type, f->payload)) {
        rows.push_back({e.groundUs, f->vehicle, std::get<State>(*m)});
      }
    }
  }
  return rows;
}

}  // namespace cubeplan::testbed::link
