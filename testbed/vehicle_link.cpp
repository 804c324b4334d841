#include "testbed/vehicle_link.hpp"

#include <algorithm>
#include <array>

namespace cubeplan::testbed::link {

VehicleController::VehicleController(std::vector<std::uint16_t> maxThrust)
    : maxThrust_(std::move(maxThrust)), applied_(maxThrust_.size(), 0) {}

void VehicleController::stopFans() {
  std::fill(applied_.begin(), applied_.end(), 0);
}

void VehicleController::connectionOpened(std::uint64_t nowUs) {
  stopFans();
  mode_ = Mode::Safe;
  haveSeq_ = false;
  lastSeq_ = 0;
  lastFeedUs_ = nowUs;
  validUntilUs_.reset();
}

void VehicleController::connectionLost() {
  if (mode_ == Mode::Armed) {
    ++watchdogTrips_;
    mode_ = Mode::Safe;
  }
  stopFans();
  validUntilUs_.reset();
}

Ack VehicleController::reject(const Frame& f, AckResult why) {
  ++rejected_;
  return Ack{f.type, f.seq, why};
}

std::optional<Ack> VehicleController::handle(const Frame& f, std::uint64_t nowUs) {
  const bool acked = f.type == MessageType::Arm || f.type == MessageType::Disarm ||
                     f.type == MessageType::Estop || f.type == MessageType::Reset ||
                     f.type == MessageType::FanCmd;
  const bool fromGround = acked || f.type == MessageType::Heartbeat || f.type == MessageType::Ping;
  if (!fromGround) {
    ++rejected_;  // STATE, ACK, PONG or an unknown type: not for a vehicle
    return std::nullopt;
  }
  // ESTOP is the one frame acted on even when its seq is stale: stopping is always safe.
  const bool fresh = !haveSeq_ || f.seq > lastSeq_;
  if (!fresh && f.type != MessageType::Estop) {
    if (acked) {
      return reject(f, AckResult::Replay);
    }
    ++rejected_;
    return std::nullopt;
  }
  if (fresh) {
    haveSeq_ = true;
    lastSeq_ = f.seq;
  }
  const auto message = decodePayload(f.type, f.payload);
  if (!message) {
    if (acked) {
      return reject(f, AckResult::Malformed);
    }
    ++rejected_;
    return std::nullopt;
  }
  switch (f.type) {
    case MessageType::Heartbeat:
      lastFeedUs_ = nowUs;
      return std::nullopt;
    case MessageType::Ping:
      return std::nullopt;
    case MessageType::Arm:
      if (mode_ != Mode::Safe) {
        return reject(f, AckResult::WrongMode);
      }
      mode_ = Mode::Armed;
      stopFans();
      lastFeedUs_ = nowUs;
      validUntilUs_.reset();
      break;
    case MessageType::Disarm:
      if (mode_ == Mode::Estop) {
        return reject(f, AckResult::WrongMode);
      }
      mode_ = Mode::Safe;
      stopFans();
      break;
    case MessageType::Estop:
      mode_ = Mode::Estop;
      stopFans();
      break;
    case MessageType::Reset:
      if (mode_ != Mode::Estop) {
        return reject(f, AckResult::WrongMode);
      }
      mode_ = Mode::Safe;
      break;
    case MessageType::FanCmd: {
      const auto& cmd = std::get<FanCmd>(*message);
      if (mode_ != Mode::Armed) {
        return reject(f, AckResult::WrongMode);
      }
      if (cmd.thrust.size() != maxThrust_.size()) {
        return reject(f, AckResult::WrongFanCount);
      }
      for (std::size_t i = 0; i < cmd.thrust.size(); ++i) {
        if (cmd.thrust[i] > maxThrust_[i]) {
          return reject(f, AckResult::OverRange);
        }
      }
      applied_ = cmd.thrust;
      lastFeedUs_ = nowUs;
      validUntilUs_.reset();
      if (cmd.validForMs > 0) {
        validUntilUs_ = nowUs + 1000ull * cmd.validForMs;
      }
      break;
    }
    default:
      break;
  }
  return Ack{f.type, f.seq, AckResult::Accepted};
}

bool VehicleController::tick(std::uint64_t nowUs) {
  if (mode_ != Mode::Armed) {
    return false;
  }
  const bool starved = nowUs >= lastFeedUs_ + kWatchdogUs;
  const bool expired = validUntilUs_ && nowUs >= *validUntilUs_;
  if (!starved && !expired) {
    return false;
  }
  ++watchdogTrips_;
  mode_ = Mode::Safe;
  stopFans();
  validUntilUs_.reset();
  return true;
}

VehicleServer::VehicleServer(VehiclePlant& plant, VehicleServerOptions options)
    : plant_(plant), options_(std::move(options)) {
  for (int v = 0; v < plant_.vehicleCount(); ++v) {
    controllers_.emplace_back(plant_.maxThrust(v));
  }
}

void VehicleServer::send(int vehicle, const Message& m, Transport& t) {
  if (t.send(encodeMessage(static_cast<std::uint8_t>(vehicle), ++seq_, simUs_, m, options_.key))) {
    ++counters_.framesOut;
  }
}

void VehicleServer::sendState(int vehicle, Transport& t) {
  const VehicleController& c = controllers_[static_cast<std::size_t>(vehicle)];
  const PlanarPose p = plant_.pose(vehicle);
  State s;
  s.tUs = simUs_;
  s.x = p.x;
  s.y = p.y;
  s.theta = p.theta;
  s.vx = p.vx;
  s.vy = p.vy;
  s.omega = p.omega;
  s.mode = c.mode();
  s.thrust = c.appliedThrust();
  s.watchdogTrips = c.watchdogTrips();
  s.crcErrors = c.crcErrors();
  s.rejected = c.rejected();
  send(vehicle, s, t);
}

void VehicleServer::advance(std::uint64_t tUs, Transport& t) {
  while (simUs_ < tUs) {
    simUs_ = std::min(tUs, simUs_ + options_.stepUs);
    plant_.advanceTo(simUs_);
    for (int v = 0; v < static_cast<int>(controllers_.size()); ++v) {
      auto& c = controllers_[static_cast<std::size_t>(v)];
      if (c.tick(simUs_)) {
        plant_.setThrust(v, c.appliedThrust());
        sendState(v, t);
      }
    }
    if (simUs_ >= nextStateUs_) {
      for (int v = 0; v < static_cast<int>(controllers_.size()); ++v) {
        sendState(v, t);
      }
      nextStateUs_ = simUs_ + kStatePeriodUs;
    }
  }
}

ServedConnection VehicleServer::serve(Transport& transport, std::stop_token stop) {
  counters_ = {};
  FrameDecoder decoder(options_.key);
  const auto wallUs = [this] {
    return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                          std::chrono::steady_clock::now() - start_)
                                          .count());
  };
  if (!options_.lockstep) {
    advance(wallUs(), transport);
  }
  for (auto& c : controllers_) {
    c.connectionOpened(simUs_);
  }
  for (int v = 0; v < static_cast<int>(controllers_.size()); ++v) {
    plant_.setThrust(v, controllers_[static_cast<std::size_t>(v)].appliedThrust());
    sendState(v, transport);
  }
  nextStateUs_ = simUs_ + kStatePeriodUs;
  std::optional<std::int64_t> lockstepOffset;
  std::array<std::uint8_t, 4096> buffer{};
  std::uint64_t authSeen = 0;
  std::uint64_t crcSeen = 0;
  while (!stop.stop_requested() && transport.open()) {
    const std::size_t n = transport.receive(buffer, std::chrono::milliseconds(1));
    decoder.feed(std::span(buffer.data(), n));
    while (auto frame = decoder.next()) {
      ++counters_.framesIn;
      if (options_.lockstep) {
        if (!lockstepOffset) {
          lockstepOffset =
              static_cast<std::int64_t>(simUs_) - static_cast<std::int64_t>(frame->tUs);
        }
        const std::int64_t target = static_cast<std::int64_t>(frame->tUs) + *lockstepOffset;
        if (target > static_cast<std::int64_t>(simUs_)) {
          advance(static_cast<std::uint64_t>(target), transport);
        }
      } else {
        advance(wallUs(), transport);
      }
      for (int v = 0; v < static_cast<int>(controllers_.size()); ++v) {
        if (frame->vehicle != kAllVehicles && frame->vehicle != v) {
          continue;
        }
        auto& c = controllers_[static_cast<std::size_t>(v)];
        const Mode before = c.mode();
        const auto ack = c.handle(*frame, simUs_);
        plant_.setThrust(v, c.appliedThrust());
        if (ack) {
          send(v, *ack, transport);
        }
        if (frame->type == MessageType::Ping && decodePayload(frame->type, frame->payload)) {
          send(v, Pong{frame->seq, frame->tUs}, transport);
        }
        if (c.mode() != before) {
          sendState(v, transport);
        }
      }
    }
    const std::uint64_t auth = decoder.authFailures();
    const std::uint64_t crc = decoder.crcErrors();
    for (auto& c : controllers_) {
      c.countCrcErrors(static_cast<std::uint32_t>(crc - crcSeen));
      c.countRejected(static_cast<std::uint32_t>(auth - authSeen));
    }
    authSeen = auth;
    crcSeen = crc;
    if (!options_.lockstep) {
      advance(wallUs(), transport);
    }
  }
  for (int v = 0; v < static_cast<int>(controllers_.size()); ++v) {
    auto& c = controllers_[static_cast<std::size_t>(v)];
    c.connectionLost();
    plant_.setThrust(v, c.appliedThrust());
  }
  transport.close();
  counters_.crcErrors = decoder.crcErrors();
  counters_.authFailures = decoder.authFailures();
  return counters_;
}

}  // namespace cubeplan::testbed::link
