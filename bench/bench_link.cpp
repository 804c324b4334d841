// The vehicle link's round trip: PING → PONG through the vehicle server (simulated puck),
// over TCP on 127.0.0.1 (MRPT sockets, TCP_NODELAY) and over the in-process loopback.
// Reports the median and the 99th percentile of the round trips of each run.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <thread>
#include <vector>

#include "testbed/link_transport.hpp"
#include "testbed/puck_plant.hpp"
#include "testbed/vehicle_link.hpp"

namespace lk = cubeplan::testbed::link;
namespace tb = cubeplan::testbed;

namespace {

void roundTrips(benchmark::State& state, lk::Transport& ground) {
  lk::FrameDecoder decoder;
  std::array<std::uint8_t, 4096> buffer{};
  std::uint32_t seq = 0;
  std::vector<double> rtt;
  for (auto _ : state) {
    const std::uint32_t s = ++seq;
    const auto start = std::chrono::steady_clock::now();
    ground.send(lk::encodeMessage(0, s, 0, lk::Ping{}));
    bool answered = false;
    while (!answered) {
      const std::size_t n = ground.receive(buffer, std::chrono::milliseconds(100));
      decoder.feed(std::span(buffer.data(), n));
      while (auto f = decoder.next()) {
        if (f->type == lk::MessageType::Pong) {
          answered =
              answered || std::get<lk::Pong>(*lk::decodePayload(f->type, f->payload)).seq == s;
        }
      }
      if (n == 0 && !ground.open()) {
        state.SkipWithError("connection closed");
        return;
      }
    }
    rtt.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
            .count());
  }
  std::sort(rtt.begin(), rtt.end());
  if (!rtt.empty()) {
    state.counters["p50_ms"] = rtt[rtt.size() / 2];
    state.counters["p99_ms"] = rtt[std::min(rtt.size() - 1, rtt.size() * 99 / 100)];
    state.counters["max_ms"] = rtt.back();
  }
}

tb::PuckPlant onePuck() {
  std::vector<tb::PuckSimulator> pucks;
  pucks.emplace_back(tb::defaultPuckConfig(), tb::PuckState{});
  return tb::PuckPlant(std::move(pucks));
}

void BM_LinkRoundTripTcp(benchmark::State& state) {
  tb::PuckPlant plant = onePuck();
  lk::VehicleServer server(plant);
  std::unique_ptr<lk::TcpListener> listener;
  for (std::uint16_t port = 47311; !listener && port < 47411; ++port) {
    try {
      listener = std::make_unique<lk::TcpListener>(port);
    } catch (const lk::LinkError&) {
    }
  }
  if (!listener) {
    state.SkipWithError("no free port");
    return;
  }
  std::jthread vehicle([&](std::stop_token st) {
    auto t = listener->accept(std::chrono::milliseconds(2000));
    if (t) {
      server.serve(*t, st);
    }
  });
  auto ground = lk::connectTcp("127.0.0.1", listener->port(), std::chrono::milliseconds(1000));
  roundTrips(state, *ground);
  ground->close();
}
BENCHMARK(BM_LinkRoundTripTcp)->Unit(benchmark::kMicrosecond)->Iterations(2000)->Repetitions(3);

void BM_LinkRoundTripInProcess(benchmark::State& state) {
  tb::PuckPlant plant = onePuck();
  lk::VehicleServer server(plant);
  auto [ground, vehicleEnd] = lk::makeLoopbackPair();
  std::jthread vehicle([&, v = vehicleEnd.get()](std::stop_token st) { server.serve(*v, st); });
  roundTrips(state, *ground);
  ground->close();
}
BENCHMARK(BM_LinkRoundTripInProcess)
    ->Unit(benchmark::kMicrosecond)
    ->Iterations(2000)
    ->Repetitions(3);

}  // namespace
