// cubeplan-testbed-sim: simulated air-table vehicles behind the link server, on
// 127.0.0.1 — the same state machine, watchdog and frames as vehicle firmware.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <thread>
#include <vector>

#include "testbed/link_transport.hpp"
#include "testbed/puck_plant.hpp"
#include "testbed/vehicle_link.hpp"

namespace lk = cubeplan::testbed::link;
namespace tb = cubeplan::testbed;

namespace {

const char* kUsage =
    R"(usage: cubeplan-testbed-sim --port P [--vehicles N] [--key FILE] [--lockstep]
                             [--start X,Y,THETA]

Listens on 127.0.0.1:P and simulates N air-table pucks (default 1; ids 0..N-1) with the
six-fan layout (1 kg, J_z 0.006 kg m^2, fans 1..10 mN, lag 50 ms), running the vehicle
link's rules: SAFE/ARMED/ESTOP, strictly increasing seq, over-range thrust rejected, the
200 ms watchdog, STATE at 50 Hz from the moment a ground station connects. One ground
station at a time; each connection starts SAFE.
  --key FILE     pre-shared key: only frames with a valid HMAC tag are acted on
  --lockstep     the simulated clock follows the ground's frame times (t_us) instead of
                 the wall clock (for a ground station in lock-step; simulation only)
  --start X,Y,THETA  vehicle 0's start on the table (m, m, rad; default 0,0,0);
                 vehicle i starts 0.3 m further along y
Runs in real time until interrupted (Ctrl-C). Exit codes: 0 stopped, 2 bad command
line, 3 invalid input (key file, cannot listen).
)";

std::atomic<bool> g_stop{false};
void onSignal(int) {
  g_stop = true;
}

long parseInt(const char* text, const char* option, long lo, long hi) {
  char* end = nullptr;
  const long v = std::strtol(text, &end, 10);
  if (end == text || *end != '\0' || v < lo || v > hi) {
    std::fprintf(stderr, "cubeplan-testbed-sim: %s: expected an integer in %ld..%ld, got '%s'\n",
                 option, lo, hi, text);
    std::exit(2);
  }
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  int port = 0;
  int vehicles = 1;
  std::string keyFile;
  bool lockstep = false;
  double start[3] = {0, 0, 0};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "cubeplan-testbed-sim: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--port") {
      port = static_cast<int>(parseInt(value(), "--port", 1, 65535));
    } else if (a == "--vehicles") {
      vehicles = static_cast<int>(parseInt(value(), "--vehicles", 1, 254));
    } else if (a == "--key") {
      keyFile = value();
    } else if (a == "--lockstep") {
      lockstep = true;
    } else if (a == "--start") {
      const char* text = value();
      if (std::sscanf(text, "%lf,%lf,%lf", &start[0], &start[1], &start[2]) != 3) {
        std::fprintf(stderr, "cubeplan-testbed-sim: --start: expected X,Y,THETA, got '%s'\n", text);
        return 2;
      }
    } else {
      std::fprintf(stderr, "cubeplan-testbed-sim: unknown option '%s'\n%s", a.c_str(), kUsage);
      return 2;
    }
  }
  if (port == 0) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  lk::VehicleServerOptions options;
  options.lockstep = lockstep;
  if (!keyFile.empty()) {
    try {
      options.key = lk::readKeyFile(keyFile);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "cubeplan-testbed-sim: invalid input: %s\n", e.what());
      return 3;
    }
  }
  std::vector<tb::PuckSimulator> pucks;
  for (int v = 0; v < vehicles; ++v) {
    tb::PuckConfig c = tb::defaultPuckConfig();
    c.seed = static_cast<std::uint64_t>(v + 1);
    tb::PuckState s;
    s.x = start[0];
    s.y = start[1] + 0.3 * v;
    s.theta = start[2];
    pucks.emplace_back(c, s);
  }
  tb::PuckPlant plant(std::move(pucks));
  lk::VehicleServer server(plant, options);
  std::unique_ptr<lk::TcpListener> listener;
  try {
    listener = std::make_unique<lk::TcpListener>(static_cast<std::uint16_t>(port));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cubeplan-testbed-sim: invalid input: %s\n", e.what());
    return 3;
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  std::printf("cubeplan-testbed-sim: %d vehicle(s) listening on 127.0.0.1:%d%s%s\n", vehicles, port,
              options.key.empty() ? "" : ", key set", lockstep ? ", lock-step clock" : "");
  std::fflush(stdout);
  // serve() polls a stop_token; the signal handler only sets g_stop, a watcher forwards it.
  std::stop_source stopSource;
  std::jthread watcher([&stopSource](std::stop_token st) {
    while (!st.stop_requested() && !g_stop) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    stopSource.request_stop();
  });
  while (!g_stop) {
    auto transport = listener->accept(std::chrono::milliseconds(200));
    if (!transport) {
      continue;
    }
    std::printf("connected: %s\n", transport->describe().c_str());
    std::fflush(stdout);
    const lk::ServedConnection c = server.serve(*transport, stopSource.get_token());
    std::printf("disconnected: %llu frames in, %llu out, %llu CRC errors, %llu unauthenticated;",
                static_cast<unsigned long long>(c.framesIn),
                static_cast<unsigned long long>(c.framesOut),
                static_cast<unsigned long long>(c.crcErrors),
                static_cast<unsigned long long>(c.authFailures));
    for (int v = 0; v < vehicles; ++v) {
      const auto& vc = server.controller(v);
      std::printf(" vehicle %d %s, watchdog trips %u, rejected %u;", v, lk::modeName(vc.mode()),
                  vc.watchdogTrips(), vc.rejected());
    }
    std::printf("\n");
    std::fflush(stdout);
  }
  std::printf("cubeplan-testbed-sim: stopped\n");
  return 0;
}
