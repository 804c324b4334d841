// The vehicle's link rules (VehicleController, driven by a hand-set clock) and the server
// loop on the in-process loopback.
#include <gtest/gtest.h>

#include <thread>

#include "testbed/vehicle_link.hpp"

using namespace cubeplan::testbed::link;

namespace {

constexpr std::uint16_t kMax = 1000;  // 10 mN

Frame frame(const Message& m, std::uint32_t seq, std::uint8_t vehicle = 0) {
  Frame f;
  f.type = messageType(m);
  f.vehicle = vehicle;
  f.seq = seq;
  f.payload = encodePayload(m);
  return f;
}

FanCmd fans(std::uint16_t v, std::uint16_t validForMs = 0) {
  return FanCmd{std::vector<std::uint16_t>(6, v), validForMs};
}

std::vector<std::uint16_t> zeros() {
  return std::vector<std::uint16_t>(6, 0);
}

struct Controller : ::testing::Test {
  VehicleController c{std::vector<std::uint16_t>(6, kMax)};
  std::uint32_t seq = 0;
  std::optional<Ack> send(const Message& m, std::uint64_t nowUs) {
    return c.handle(frame(m, ++seq), nowUs);
  }
  void SetUp() override { c.connectionOpened(0); }
};

}  // namespace

TEST_F(Controller, FanCmdBeforeArmNeverActuates) {
  const auto ack = send(fans(500), 1000);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->result, AckResult::WrongMode);
  EXPECT_EQ(c.appliedThrust(), zeros());
  EXPECT_EQ(c.mode(), Mode::Safe);
  EXPECT_EQ(c.rejected(), 1u);
}

TEST_F(Controller, ArmThenFanCmdActuates) {
  EXPECT_EQ(send(Arm{}, 0)->result, AckResult::Accepted);
  EXPECT_EQ(c.mode(), Mode::Armed);
  EXPECT_EQ(c.appliedThrust(), zeros());  // arming alone runs no fan
  EXPECT_EQ(send(fans(500), 10'000)->result, AckResult::Accepted);
  EXPECT_EQ(c.appliedThrust(), std::vector<std::uint16_t>(6, 500));
  EXPECT_EQ(send(Arm{}, 20'000)->result, AckResult::WrongMode);  // ARM only in SAFE
}

TEST_F(Controller, ReplayedAndOutOfOrderFanCmdsNeverActuate) {
  c.handle(frame(Arm{}, 10), 0);
  c.handle(frame(fans(100), 12), 1000);
  // The same frame again (a replay), and an older one delivered late.
  const auto replay = c.handle(frame(fans(900), 12), 2000);
  const auto older = c.handle(frame(fans(900), 11), 3000);
  ASSERT_TRUE(replay && older);
  EXPECT_EQ(replay->result, AckResult::Replay);
  EXPECT_EQ(older->result, AckResult::Replay);
  EXPECT_EQ(c.appliedThrust(), std::vector<std::uint16_t>(6, 100));
  EXPECT_EQ(c.rejected(), 2u);
  // A replayed HEARTBEAT does not feed the watchdog either.
  c.handle(frame(Heartbeat{}, 5), 150'000);
  EXPECT_TRUE(c.tick(201'000));
}

TEST_F(Controller, OverRangeThrustIsRejectedNotClipped) {
  send(Arm{}, 0);
  send(fans(200), 1000);
  FanCmd over = fans(200);
  over.thrust[3] = kMax + 1;
  EXPECT_EQ(send(over, 2000)->result, AckResult::OverRange);
  EXPECT_EQ(c.appliedThrust(), std::vector<std::uint16_t>(6, 200));
  EXPECT_EQ(send(FanCmd{{1, 2, 3}, 0}, 3000)->result, AckResult::WrongFanCount);
  Frame bad = frame(fans(1), ++seq);
  bad.payload.pop_back();
  EXPECT_EQ(c.handle(bad, 4000)->result, AckResult::Malformed);
  EXPECT_EQ(c.appliedThrust(), std::vector<std::uint16_t>(6, 200));
}

TEST_F(Controller, WatchdogStopsTheFans200msAfterTheLastValidCommand) {
  send(Arm{}, 0);
  send(fans(300), 50'000);
  EXPECT_FALSE(c.tick(249'999));
  EXPECT_EQ(c.mode(), Mode::Armed);
  EXPECT_TRUE(c.tick(250'000));
  EXPECT_EQ(c.mode(), Mode::Safe);
  EXPECT_EQ(c.appliedThrust(), zeros());
  EXPECT_EQ(c.watchdogTrips(), 1u);
  // Leaving SAFE needs a new ARM: a FAN_CMD now is rejected.
  EXPECT_EQ(send(fans(300), 260'000)->result, AckResult::WrongMode);
  EXPECT_EQ(c.appliedThrust(), zeros());
  EXPECT_FALSE(c.tick(1'000'000));  // no second trip while SAFE
  EXPECT_EQ(c.watchdogTrips(), 1u);
}

TEST_F(Controller, HeartbeatsKeepItArmedButValidForMsStillRunsOut) {
  send(Arm{}, 0);
  for (std::uint64_t t = 100'000; t <= 1'000'000; t += 100'000) {
    send(Heartbeat{Mode::Armed, 0}, t);
    EXPECT_FALSE(c.tick(t + 50'000));
  }
  EXPECT_EQ(c.mode(), Mode::Armed);
  send(fans(400, 120), 1'000'000);
  send(Heartbeat{}, 1'100'000);
  EXPECT_FALSE(c.tick(1'119'999));
  EXPECT_TRUE(c.tick(1'120'000));  // valid_for_ms = 120 ran out despite the heartbeat
  EXPECT_EQ(c.appliedThrust(), zeros());
  EXPECT_EQ(c.mode(), Mode::Safe);
}

TEST_F(Controller, EstopIsLatchedUntilReset) {
  send(Arm{}, 0);
  send(fans(500), 1000);
  EXPECT_EQ(send(Estop{}, 2000)->result, AckResult::Accepted);
  EXPECT_EQ(c.mode(), Mode::Estop);
  EXPECT_EQ(c.appliedThrust(), zeros());
  EXPECT_EQ(send(Arm{}, 3000)->result, AckResult::WrongMode);
  EXPECT_EQ(send(Disarm{}, 3500)->result, AckResult::WrongMode);
  EXPECT_EQ(send(fans(500), 4000)->result, AckResult::WrongMode);
  EXPECT_EQ(send(Reset{}, 5000)->result, AckResult::Accepted);
  EXPECT_EQ(c.mode(), Mode::Safe);
  EXPECT_EQ(send(Reset{}, 6000)->result, AckResult::WrongMode);
  // A stale ESTOP (seq not fresh) still stops: stopping is always safe.
  send(Arm{}, 7000);
  send(fans(500), 8000);
  EXPECT_EQ(c.handle(frame(Estop{}, 1), 9000)->result, AckResult::Accepted);
  EXPECT_EQ(c.mode(), Mode::Estop);
}

TEST_F(Controller, ANewConnectionStartsSafeWithAFreshSequence) {
  c.handle(frame(Arm{}, 1000), 0);
  c.handle(frame(fans(500), 1001), 1000);
  c.connectionLost();
  EXPECT_EQ(c.mode(), Mode::Safe);
  EXPECT_EQ(c.appliedThrust(), zeros());
  EXPECT_EQ(c.watchdogTrips(), 1u);
  c.connectionOpened(5000);
  EXPECT_EQ(c.handle(frame(Arm{}, 1), 6000)->result, AckResult::Accepted);
  EXPECT_EQ(c.handle(frame(fans(100), 2), 7000)->result, AckResult::Accepted);
}

TEST_F(Controller, VehicleMessagesFromTheGroundAreRejected) {
  EXPECT_FALSE(send(State{}, 0));
  EXPECT_FALSE(send(Ack{}, 0));
  EXPECT_EQ(c.rejected(), 2u);
}

// ---- the server on the loopback -----------------------------------------------------

namespace {

// Records the set-points the server gives the fans.
struct RecordingPlant : VehiclePlant {
  int vehicleCount() const override { return 2; }
  std::vector<std::uint16_t> maxThrust(int) const override {
    return std::vector<std::uint16_t>(6, kMax);
  }
  void setThrust(int vehicle, std::span<const std::uint16_t> t) override {
    thrust[static_cast<std::size_t>(vehicle)].assign(t.begin(), t.end());
  }
  void advanceTo(std::uint64_t tUs) override { now = tUs; }
  PlanarPose pose(int vehicle) const override { return {0.1 * vehicle, 0, 0, 0, 0, 0}; }
  std::vector<std::uint16_t> thrust[2];
  std::uint64_t now = 0;
};

struct Received {
  std::vector<Frame> frames;
  FrameDecoder decoder;
  explicit Received(Key key = {}) : decoder(std::move(key)) {}
  void pump(Transport& t, std::chrono::milliseconds wait) {
    std::array<std::uint8_t, 4096> buf{};
    const auto end = std::chrono::steady_clock::now() + wait;
    while (std::chrono::steady_clock::now() < end) {
      const std::size_t n = t.receive(buf, std::chrono::milliseconds(2));
      decoder.feed(std::span(buf.data(), n));
      while (auto f = decoder.next()) {
        frames.push_back(*f);
      }
    }
  }
  std::vector<State> states(std::uint8_t vehicle) const {
    std::vector<State> out;
    for (const auto& f : frames) {
      if (f.type == MessageType::State && f.vehicle == vehicle) {
        out.push_back(std::get<State>(*decodePayload(f.type, f.payload)));
      }
    }
    return out;
  }
  std::vector<Ack> acks() const {
    std::vector<Ack> out;
    for (const auto& f : frames) {
      if (f.type == MessageType::Ack) {
        out.push_back(std::get<Ack>(*decodePayload(f.type, f.payload)));
      }
    }
    return out;
  }
};

}  // namespace

TEST(VehicleServer, SendsStateFromTheMomentAGroundConnectsForEveryVehicle) {
  RecordingPlant plant;
  VehicleServer server(plant);
  auto [ground, vehicle] = makeLoopbackPair();
  std::jthread serving([&, v = vehicle.get()](std::stop_token st) { server.serve(*v, st); });
  Received r;
  r.pump(*ground, std::chrono::milliseconds(300));  // nothing sent by the ground
  const auto s0 = r.states(0);
  const auto s1 = r.states(1);
  ASSERT_GE(s0.size(), 6u);  // 50 Hz: about 15 in 300 ms; ≥ 20 Hz required
  ASSERT_GE(s1.size(), 6u);
  EXPECT_DOUBLE_EQ(s1.front().x, 0.1);
  EXPECT_EQ(s0.front().mode, Mode::Safe);
  // The vehicle's sequence is strictly increasing.
  for (std::size_t i = 1; i < r.frames.size(); ++i) {
    EXPECT_GT(r.frames[i].seq, r.frames[i - 1].seq);
  }
  // The STATE times are 20 ms apart (the server's clock).
  EXPECT_NEAR(static_cast<double>(s0[3].tUs - s0[2].tUs), 20'000.0, 1000.0);
  ground->close();
}

TEST(VehicleServer, KeyedServerActsOnlyOnTaggedFramesAndCountsTheRest) {
  RecordingPlant plant;
  const Key key{'k', 'e', 'y'};
  VehicleServerOptions o;
  o.key = key;
  VehicleServer server(plant, o);
  auto [ground, vehicle] = makeLoopbackPair();
  std::jthread serving([&, v = vehicle.get()](std::stop_token st) { server.serve(*v, st); });
  ground->send(encodeMessage(0, 1, 0, Arm{}));         // untagged
  ground->send(encodeMessage(0, 2, 0, Arm{}, {'x'}));  // wrong key
  ground->send(encodeMessage(kAllVehicles, 3, 0, Ping{}, key));
  Received r(key);
  r.pump(*ground, std::chrono::milliseconds(100));
  EXPECT_EQ(server.controller(0).mode(), Mode::Safe);
  bool pong = false;
  for (const auto& f : r.frames) {
    pong = pong || f.type == MessageType::Pong;
  }
  EXPECT_TRUE(pong);
  EXPECT_EQ(r.decoder.authFailures(), 0u);  // everything the vehicle sent is tagged
  ASSERT_FALSE(r.states(0).empty());
  EXPECT_EQ(r.states(0).back().rejected, 2u);
  ground->send(encodeMessage(0, 4, 0, Arm{}, key));
  r.pump(*ground, std::chrono::milliseconds(50));
  EXPECT_EQ(r.states(0).back().mode, Mode::Armed);
  ground->close();
}

TEST(VehicleServer, ConnectionDropStopsTheFansAtOnce) {
  RecordingPlant plant;
  VehicleServer server(plant);
  auto [ground, vehicle] = makeLoopbackPair();
  std::jthread serving([&, v = vehicle.get()](std::stop_token st) { server.serve(*v, st); });
  ground->send(encodeMessage(0, 1, 0, Arm{}));
  ground->send(encodeMessage(0, 2, 0, fans(700)));
  Received r;
  r.pump(*ground, std::chrono::milliseconds(50));
  ASSERT_EQ(r.acks().size(), 2u);
  EXPECT_EQ(plant.thrust[0], std::vector<std::uint16_t>(6, 700));
  EXPECT_EQ(plant.thrust[1], zeros());  // addressed to vehicle 0 only
  ground->close();
  serving.join();
  EXPECT_EQ(plant.thrust[0], zeros());
  EXPECT_EQ(server.controller(0).mode(), Mode::Safe);
  EXPECT_EQ(server.controller(0).watchdogTrips(), 1u);
}
