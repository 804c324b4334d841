// The link's acceptance tests against the real cubeplan-testbed-sim program on loopback
// TCP (127.0.0.1), and a flight of a hand-built command sequence through the link.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>
#include <vector>

#include "scene/scenario.hpp"
#include "testbed/ground_station.hpp"
#include "testbed/minimum_thrust_modulator.hpp"
#include "testbed/puck_plant.hpp"
#include "testbed/vehicle_link.hpp"

extern char** environ;

using namespace cubeplan::testbed;
using namespace cubeplan::testbed::link;
using Clock = std::chrono::steady_clock;

namespace {
double msBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}
}  // namespace

namespace {

pid_t spawn(const std::vector<std::string>& argv) {
  std::vector<char*> args;
  for (const auto& a : argv) {
    args.push_back(const_cast<char*>(a.c_str()));
  }
  args.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, args[0], nullptr, nullptr, args.data(), environ) != 0) {
    return -1;
  }
  return pid;
}

// A cubeplan-testbed-sim process on a port of its own; killed at the end of the test.
struct SimProcess {
  pid_t pid = -1;
  std::uint16_t port = 0;
  explicit SimProcess(std::vector<std::string> extra = {}) {
    for (int attempt = 0; attempt < 20 && pid < 0; ++attempt) {
      port = static_cast<std::uint16_t>(20000 + (getpid() * 7 + attempt * 131) % 40000);
      std::vector<std::string> argv{CUBEPLAN_TESTBED_SIM, "--port", std::to_string(port)};
      argv.insert(argv.end(), extra.begin(), extra.end());
      const pid_t p = spawn(argv);
      // Ready when it accepts a connection; gone when the port was taken.
      for (int i = 0; i < 100; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        int status = 0;
        if (waitpid(p, &status, WNOHANG) == p) {
          break;  // exited: try another port
        }
        try {
          connectTcp("127.0.0.1", port, std::chrono::milliseconds(200))->close();
          pid = p;
          break;
        } catch (const LinkError&) {
        }
      }
    }
  }
  ~SimProcess() {
    if (pid > 0) {
      kill(pid, SIGTERM);
      for (int i = 0; i < 100 && waitpid(pid, nullptr, WNOHANG) != pid; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        if (i == 99) {
          kill(pid, SIGKILL);  // it must stop within 2 s; never leave it behind
          waitpid(pid, nullptr, 0);
        }
      }
    }
  }
};

// A raw ground: frames in and out by hand, with the time each one came.
struct RawGround {
  std::unique_ptr<Transport> t;
  FrameDecoder decoder;
  std::uint32_t seq = 0;
  struct In {
    Frame frame;
    Message message;
    Clock::time_point at;
  };
  std::vector<In> in;
  explicit RawGround(std::uint16_t port)
      : t(connectTcp("127.0.0.1", port, std::chrono::milliseconds(1000))) {}
  Clock::time_point send(const Message& m, std::optional<std::uint32_t> s = std::nullopt) {
    const auto now = Clock::now();
    t->send(encodeMessage(0, s ? *s : ++seq, 0, m));
    return now;
  }
  void pumpFor(std::chrono::milliseconds d) {
    const auto end = Clock::now() + d;
    std::array<std::uint8_t, 4096> buf{};
    while (Clock::now() < end && t->open()) {
      const std::size_t n = t->receive(buf, std::chrono::milliseconds(1));
      decoder.feed(std::span(buf.data(), n));
      while (auto f = decoder.next()) {
        in.push_back({*f, *decodePayload(f->type, f->payload), Clock::now()});
      }
    }
  }
  std::vector<const In*> states() const {
    std::vector<const In*> out;
    for (const auto& i : in) {
      if (i.frame.type == MessageType::State && i.frame.vehicle == 0) {
        out.push_back(&i);
      }
    }
    return out;
  }
  const In* lastAck(MessageType type) const {
    for (auto it = in.rbegin(); it != in.rend(); ++it) {
      if (it->frame.type == MessageType::Ack && std::get<Ack>(it->message).type == type) {
        return &*it;
      }
    }
    return nullptr;
  }
};

bool fansZero(const State& s) {
  return std::all_of(s.thrust.begin(), s.thrust.end(), [](std::uint16_t v) { return v == 0; });
}

FanCmd fans(std::uint16_t v) {
  return FanCmd{std::vector<std::uint16_t>(6, v), 0};
}

// A puck plant served in lock-step over the in-process loopback with a ground station on
// the other end, armed once the first telemetry arrived: what the open-loop flights through
// the link share. Members are destroyed ground first, then the serving thread (joined),
// then the link end it used, the server and the plant.
class ArmedLockstepLink {
 public:
  explicit ArmedLockstepLink(std::vector<PuckSimulator> pucks)
      : plant_(std::move(pucks)), server_(plant_, lockstep()) {
    auto [groundEnd, vehicleEnd] = makeLoopbackPair();
    vehicleEnd_ = std::move(vehicleEnd);
    serving_ =
        std::jthread([this, v = vehicleEnd_.get()](std::stop_token st) { server_.serve(*v, st); });
    GroundOptions go;
    go.lockstep = true;
    ground_.emplace(std::move(groundEnd), go);
  }
  /// Waits for telemetry and arms; false when either took more than 2 s.
  bool arm() {
    if (!ground_->waitFor([](const GroundStatus& s) { return s.latest.has_value(); },
                          std::chrono::seconds(2))) {
      return false;
    }
    ground_->arm();
    return ground_->waitFor(
        [](const GroundStatus& s) { return s.latest && s.latest->mode == Mode::Armed; },
        std::chrono::seconds(2));
  }
  GroundStation& ground() { return *ground_; }

 private:
  static VehicleServerOptions lockstep() {
    VehicleServerOptions vo;
    vo.lockstep = true;
    return vo;
  }
  PuckPlant plant_;
  VehicleServer server_;
  std::unique_ptr<Transport> vehicleEnd_;
  std::jthread serving_;
  std::optional<GroundStation> ground_;
};

}  // namespace

TEST(LinkAcceptance, FansStopWithin210msWhenTheGroundStopsSending) {
  SimProcess sim;
  ASSERT_GT(sim.pid, 0);
  RawGround g(sim.port);
  g.pumpFor(std::chrono::milliseconds(60));
  ASSERT_FALSE(g.states().empty());  // STATE before anything was sent
  g.send(Arm{});
  const auto lastCommand = g.send(fans(500));
  g.pumpFor(std::chrono::milliseconds(400));
  const RawGround::In* ack = g.lastAck(MessageType::FanCmd);
  ASSERT_TRUE(ack);
  ASSERT_EQ(std::get<Ack>(ack->message).result, AckResult::Accepted);
  // The first STATE with the fans at 0 after the command was accepted.
  const RawGround::In* stopped = nullptr;
  bool ran = false;
  for (const RawGround::In* s : g.states()) {
    const auto& st = std::get<State>(s->message);
    if (s->frame.tUs >= ack->frame.tUs && !fansZero(st)) {
      ran = true;
    }
    if (ran && fansZero(st)) {
      stopped = s;
      break;
    }
  }
  ASSERT_TRUE(ran);
  ASSERT_TRUE(stopped);
  const auto& st = std::get<State>(stopped->message);
  EXPECT_EQ(st.mode, Mode::Safe);
  EXPECT_EQ(st.watchdogTrips, 1u);
  // On the vehicle's clock: from accepting the command to the fans at 0.
  const double vehicleMs = 1e-3 * static_cast<double>(stopped->frame.tUs - ack->frame.tUs);
  EXPECT_GE(vehicleMs, 199.0);
  EXPECT_LE(vehicleMs, 210.0);
  // As the ground sees it (sending the command to receiving the STATE), which adds the
  // loopback both ways and the scheduling of two processes on a shared machine.
  const double groundMs = msBetween(lastCommand, stopped->at);
  EXPECT_LE(groundMs, 230.0);
  RecordProperty("vehicle_ms", std::to_string(vehicleMs));
  RecordProperty("ground_ms", std::to_string(groundMs));
}

TEST(LinkAcceptance, FansStopWhenTheConnectionDrops) {
  SimProcess sim;
  ASSERT_GT(sim.pid, 0);
  {
    RawGround g(sim.port);
    g.send(Arm{});
    g.send(fans(800));
    g.pumpFor(std::chrono::milliseconds(60));
    ASSERT_FALSE(fansZero(std::get<State>(g.states().back()->message)));
    g.t->close();
  }
  const auto dropped = Clock::now();
  // Reconnect at once: the vehicle has stopped (a watchdog trip counted for the drop).
  RawGround g(sim.port);
  g.pumpFor(std::chrono::milliseconds(30));
  ASSERT_FALSE(g.states().empty());
  const RawGround::In* first = g.states().front();
  const auto& st = std::get<State>(first->message);
  EXPECT_TRUE(fansZero(st));
  EXPECT_EQ(st.mode, Mode::Safe);
  EXPECT_EQ(st.watchdogTrips, 1u);
  EXPECT_LE(msBetween(dropped, first->at), 210.0);
}

TEST(LinkAcceptance, ReplayedOutOfOrderAndUnarmedFanCmdsNeverActuate) {
  SimProcess sim;
  ASSERT_GT(sim.pid, 0);
  RawGround g(sim.port);
  g.send(fans(600), 5);  // before ARM
  g.pumpFor(std::chrono::milliseconds(50));
  EXPECT_EQ(std::get<Ack>(g.lastAck(MessageType::FanCmd)->message).result, AckResult::WrongMode);
  g.send(Arm{}, 10);
  g.send(fans(100), 12);
  g.send(fans(900), 12);  // replay
  g.send(fans(900), 11);  // out of order
  g.send(Heartbeat{}, 13);
  g.pumpFor(std::chrono::milliseconds(80));
  int replays = 0;
  for (const auto& i : g.in) {
    if (i.frame.type == MessageType::Ack && std::get<Ack>(i.message).result == AckResult::Replay) {
      ++replays;
    }
  }
  EXPECT_EQ(replays, 2);
  for (const RawGround::In* s : g.states()) {
    for (std::uint16_t v : std::get<State>(s->message).thrust) {
      EXPECT_NE(v, 600);
      EXPECT_NE(v, 900);
    }
  }
  const auto& last = std::get<State>(g.states().back()->message);
  EXPECT_EQ(last.thrust, std::vector<std::uint16_t>(6, 100));
  EXPECT_EQ(last.rejected, 3u);
}

TEST(LinkAcceptance, AKilledGroundProcessLeavesTheVehicleSafe) {
  SimProcess sim;
  ASSERT_GT(sim.pid, 0);
  // A long hand-built flight, flown by the command line, killed mid-flight.
  const auto dir =
      std::filesystem::temp_directory_path() / ("cubeplan-kill-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  {
    std::ofstream csv(dir / "commands.csv");
    csv << "t,force_x,force_y,force_z,torque_x,torque_y,torque_z,a,b,c,d,e,f\n";
    for (int k = 0; k <= 600; ++k) {
      csv << 0.1 * k << ",0,0,0,0,0,0," << (k < 600 ? "0.002,0.002,0,0,0,0" : "0,0,0,0,0,0")
          << "\n";
    }
  }
  const pid_t ground =
      spawn({CUBEPLAN_CLI, "testbed", "fly", dir.string(), "--connect",
             "127.0.0.1:" + std::to_string(sim.port), "--out", (dir / "out").string()});
  ASSERT_GT(ground, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  kill(ground, SIGKILL);
  waitpid(ground, nullptr, 0);
  const auto killed = Clock::now();
  RawGround g(sim.port);  // accepted once the vehicle has handled the dead connection
  g.pumpFor(std::chrono::milliseconds(30));
  ASSERT_FALSE(g.states().empty());
  const RawGround::In* first = g.states().front();
  const auto& st = std::get<State>(first->message);
  EXPECT_EQ(st.mode, Mode::Safe);
  EXPECT_TRUE(fansZero(st));
  EXPECT_EQ(st.watchdogTrips, 1u);  // it was flying (ARMED) when the ground died
  EXPECT_LE(msBetween(killed, first->at), 210.0);
  std::filesystem::remove_all(dir);
}

// A command sequence flown open loop through the link (in process, lock-step clock, so
// it runs faster than real time and the same every time) ends where the same sequence
// executed directly on an identical puck ends (the fan lag, minimum thrust and quantum
// included), and within what the fan lag explains of the lag-free execution that
// `cubeplan-cli replay` does.
TEST(LinkAcceptance, OpenLoopFlightThroughTheLinkEndsWhereTheCommandsLead) {
  // Accelerate along +x and turn, coast, brake: 5 mN per fan for 4 s, 6 s coast, 4 s back.
  std::vector<double> times;
  std::vector<std::vector<std::uint16_t>> rows;
  for (int k = 0; k <= 140; ++k) {
    const double t = 0.1 * k;
    std::vector<std::uint16_t> u(6, 0);
    if (t < 4.0) {
      u[0] = u[1] = 500;  // fan_px_l, fan_px_r
      u[4] = 300;         // fan_py
    } else if (t >= 10.0 && t < 14.0) {
      u[2] = u[3] = 500;  // fan_mx_l, fan_mx_r
      u[5] = 300;         // fan_my
    }
    times.push_back(t);
    rows.push_back(u);
  }
  const auto source = std::make_shared<SequenceCommandSource>(times, rows);
  const PuckConfig config = defaultPuckConfig();

  // Reference 1: the same set-points straight into an identical puck (fan lag included).
  PuckSimulator lagged(config, PuckState{});
  // Reference 2: no lag (what `replay` integrates: the commands as ideal forces).
  PuckConfig ideal = config;
  ideal.fanTimeConstant = 0;
  PuckSimulator direct(ideal, PuckState{});
  for (std::size_t k = 0; k + 1 < times.size(); ++k) {
    std::vector<double> n(6);
    for (int i = 0; i < 6; ++i) {
      n[static_cast<std::size_t>(i)] = 1e-5 * rows[k][static_cast<std::size_t>(i)];
    }
    lagged.step(times[k + 1] - times[k], n);
    direct.step(times[k + 1] - times[k], n);
  }
  std::vector<double> zero(6, 0.0);
  lagged.step(0.5, zero);  // the lag settles after the last row, as in flight
  direct.step(0.5, zero);

  ArmedLockstepLink link({PuckSimulator(config, PuckState{})});
  ASSERT_TRUE(link.arm());
  GroundStation& ground = link.ground();
  ground.fly(source);
  ASSERT_TRUE(
      ground.waitFor([](const GroundStatus& s) { return s.finished; }, std::chrono::seconds(30)));
  const double endT = ground.status().streamTime;
  // Coast 0.5 s (virtual) for the lag to settle, as the references did.
  ASSERT_TRUE(ground.waitFor(
      [&](const GroundStatus& s) {
        return s.latest && s.latest->mode == Mode::Safe && s.streamTime >= endT && s.groundUs > 0;
      },
      std::chrono::seconds(2)));
  const std::uint64_t until = ground.status().groundUs + 500'000;
  ASSERT_TRUE(ground.waitFor([&](const GroundStatus& s) { return s.groundUs >= until; },
                             std::chrono::seconds(5)));
  const State flown = *ground.status().latest;
  ground.close();

  const PuckState& a = lagged.state();
  const PuckState& b = direct.state();
  const double lagExplains = std::hypot(a.x - b.x, a.y - b.y);
  const double vsLagged = std::hypot(flown.x - a.x, flown.y - a.y);
  const double vsIdeal = std::hypot(flown.x - b.x, flown.y - b.y);
  // The flight went somewhere (≈ 0.36 m along x) ...
  EXPECT_GT(std::hypot(b.x, b.y), 0.3);
  // ... and matches the lagged execution to within one control step of timing (the
  // link starts the sequence on the 10 ms lock-step grid): |Δv|·10 ms ≈ 1 mm.
  EXPECT_LT(vsLagged, 2e-3);
  EXPECT_LT(std::abs(flown.theta - a.theta), 1e-2);
  // Against the lag-free execution: within the lag's own effect plus that step.
  EXPECT_LT(vsIdeal, lagExplains + 2e-3);
  RecordProperty("lag_explains_m", std::to_string(lagExplains));
  RecordProperty("flown_vs_lagged_m", std::to_string(vsLagged));
  RecordProperty("flown_vs_ideal_m", std::to_string(vsIdeal));
  std::printf(
      "open loop through the link: %.3e m from the lagged puck, %.3e m from the lag-free one (lag "
      "explains %.3e m)\n",
      vsLagged, vsIdeal, lagExplains);
}

namespace {

// Runs a command line, returns its output (stdout and stderr) and exit code.
std::string runCapture(const std::string& command, int& exitCode) {
  std::string out;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) {
    exitCode = -1;
    return out;
  }
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) {
    out.append(buf, n);
  }
  const int status = pclose(p);
  exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

std::string readText(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The same commands straight into a puck (no link), zero-order hold, ending at the last
// row's time as the link's stream does.
PuckState executeDirect(const PuckConfig& config, const PuckState& start,
                        const SequenceCommandSource& commands) {
  PuckSimulator puck(config, start);
  const auto& times = commands.times();
  const auto& rows = commands.thrust();
  for (std::size_t k = 0; k + 1 < times.size(); ++k) {
    std::vector<double> n(rows[k].size());
    for (std::size_t i = 0; i < n.size(); ++i) {
      n[i] = 1e-5 * rows[k][i];
    }
    puck.step(times[k + 1] - times[k], n);
  }
  return puck.state();
}

}  // namespace

// A real air-table plan (`cubeplan-cli plan airtable-docking`) flown open loop through the
// link in simulation, lock-step, against the default simulated vehicle (cubeplan-testbed-sim's
// puck: 50 ms fan lag, 1 mN minimum thrust, a set-point below it gives no thrust). Most of
// this fuel-optimal plan's set-points are below 1 mN: flown as they are, the plan misses its
// goal by 0.88 m (printed below as "unmodulated"). The ground therefore flies them
// modulated for the fans' minimum (MinimumThrustModulator: sub-minimum set-points are
// accumulated as impulse and flown as one 100 ms row at 1 mN). The final error at the end of
// the commands is bounded by the tolerance `cubeplan-cli replay` reports for the plan (the
// goal's position tolerance, 0.01 m; replay itself ends micrometres from the goal) plus two
// measured allowances, each from the same commands executed directly on the puck (no link):
// - modulation: the modulated commands on the ideal puck (no lag) against the plan's own
//   commands on it (the replay): the impulse is kept to within one minimum impulse bit
//   (1 mN × 0.1 s) per fan, but part of it is delivered later than commanded;
// - lag: the modulated commands on the default puck against the ideal one.
// Measured (RelWithDebInfo, --threads 1): the plan's own commands on the ideal puck end
// 3.0 mm from the goal (the 0.01 mN quantum; replay 3.3 µm); modulation 3.0 mm, lag 0.11 mm,
// so the bound is 13.1 mm; flown through the link 5.5 mm from the goal (within the goal's
// tolerance alone), 2·10⁻¹⁵ m from the direct execution, and `testbed fly` against
// cubeplan-testbed-sim the same 5.5 mm. Unmodulated on the same puck: 0.88 m.
TEST(LinkAcceptance, AnAirTablePlanFlownOpenLoopEndsWithinReplaysToleranceAndTheLag) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("cubeplan-fly-plan-" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  const std::string cli = CUBEPLAN_CLI;
  int code = 0;
  const std::string planned = runCapture(
      cli + " plan airtable-docking --out " + dir.string() + " --threads 1 --no-plots", code);
  ASSERT_EQ(code, 0) << planned;
  const std::string replayed = runCapture(cli + " replay " + dir.string(), code);
  ASSERT_EQ(code, 0) << replayed;
  double replayError = 0, replayTolerance = 0;
  const auto at = replayed.find("final position ");
  ASSERT_NE(at, std::string::npos) << replayed;
  ASSERT_EQ(std::sscanf(replayed.c_str() + at, "final position %lf m from the goal (tolerance %lf)",
                        &replayError, &replayTolerance),
            2)
      << replayed;

  const auto loaded = cubeplan::scene::loadBuiltinScenario("airtable-docking");
  const auto& sc = loaded.scenario;
  const std::string csv = readText(dir / "commands.csv");
  const SequenceCommandSource plain = SequenceCommandSource::fromCommandsCsv(csv);
  const auto commands = std::make_shared<SequenceCommandSource>(
      SequenceCommandSource::fromCommandsCsv(csv, minimumThrusts(sc.vehicle.layout())));
  const PuckState start{sc.start.x.x(), sc.start.x.y(), 0, 0, 0, 0};
  const Eigen::Vector2d goal(sc.goal.position.x(), sc.goal.position.y());
  const auto missOf = [&](const PuckState& s) {
    return std::hypot(s.x - goal.x(), s.y - goal.y());
  };
  const auto apart = [](const PuckState& a, const PuckState& b) {
    return std::hypot(a.x - b.x, a.y - b.y);
  };

  // The default simulated vehicle, and the ideal one (no lag, no minimum).
  const PuckConfig puckDefault = defaultPuckConfig();
  PuckConfig ideal = puckDefault;
  ideal.fanTimeConstant = 0;
  for (Fan& f : ideal.fans) {
    f.minThrust = 0;
  }
  const PuckState replay = executeDirect(ideal, start, plain);
  const PuckState modulatedIdeal = executeDirect(ideal, start, *commands);
  const PuckState direct = executeDirect(puckDefault, start, *commands);
  const PuckState unmodulated = executeDirect(puckDefault, start, plain);
  const double modulationAllowance = apart(modulatedIdeal, replay);
  const double lagAllowance = apart(direct, modulatedIdeal);

  // Flown through the link (in process, lock-step) against the default puck.
  ArmedLockstepLink link({PuckSimulator(puckDefault, start)});
  ASSERT_TRUE(link.arm());
  GroundStation& ground = link.ground();
  ground.fly(commands);
  ASSERT_TRUE(
      ground.waitFor([](const GroundStatus& s) { return s.finished; }, std::chrono::seconds(60)));
  const GroundStatus status = ground.status();
  // The source's end can be reported before the STATE of its last step arrives: collect
  // telemetry until a STATE at or after the end is in (at most 5 s).
  std::optional<State> flown;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!flown && std::chrono::steady_clock::now() < deadline) {
    for (const TelemetryRow& r : ground.takeTelemetry()) {
      if (r.vehicle == 0 && r.groundUs >= status.streamStartUs &&
          1e-6 * static_cast<double>(r.groundUs - status.streamStartUs) >=
              commands->duration() - 1e-9) {
        flown = r.state;
        break;
      }
    }
    if (!flown) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  ground.close();
  ASSERT_TRUE(flown.has_value());
  const double flownMiss = std::hypot(flown->x - goal.x(), flown->y - goal.y());
  const double vsDirect = std::hypot(flown->x - direct.x, flown->y - direct.y);
  const double bound = replayTolerance + lagAllowance + modulationAllowance;
  std::printf(
      "airtable-docking open loop through the link, default puck (1 mN minimum), modulated: "
      "%.3e m from the goal (bound %.3e m); replay %.3e m (tolerance %g m), the ideal puck %.3e m; "
      "the modulation "
      "explains %.3e m, the 50 ms fan lag %.3e m; %.3e m from the direct execution; "
      "unmodulated on the same puck: %.3e m\n",
      flownMiss, bound, replayError, replayTolerance, missOf(replay), modulationAllowance,
      lagAllowance, vsDirect, missOf(unmodulated));
  EXPECT_LT(replayError, replayTolerance);
  // The ideal puck is the replay: the same commands, ideal fans (0.01 mN quantum).
  EXPECT_LT(missOf(replay), replayTolerance);
  EXPECT_LE(flownMiss, bound);
  // Against the direct execution: the link adds at most one 10 ms lock-step of timing
  // (|v| ≤ 0.1 m/s for 10 ms is 1 mm; the plan is far slower).
  EXPECT_LT(vsDirect, 1e-3);
  RecordProperty("final_error_m", std::to_string(flownMiss));
  RecordProperty("replay_error_m", std::to_string(replayError));
  RecordProperty("replay_tolerance_m", std::to_string(replayTolerance));
  RecordProperty("lag_allowance_m", std::to_string(lagAllowance));
  RecordProperty("modulation_allowance_m", std::to_string(modulationAllowance));
  RecordProperty("unmodulated_error_m", std::to_string(missOf(unmodulated)));

  // The programs a user runs: `testbed fly` (the minimum from plan.json's layout) against
  // cubeplan-testbed-sim with its default vehicle.
  SimProcess sim(
      {"--lockstep", "--start", std::to_string(start.x) + "," + std::to_string(start.y) + ",0"});
  ASSERT_GT(sim.pid, 0);
  const std::string out = (dir / "flight").string();
  const std::string flownText = runCapture(cli + " testbed fly " + dir.string() +
                                               " --connect 127.0.0.1:" + std::to_string(sim.port) +
                                               " --lockstep --out " + out,
                                           code);
  const std::string summary = readText(std::filesystem::path(out) / "summary.json");
  const auto key = summary.find("\"final_position_error_m\": ");
  ASSERT_NE(key, std::string::npos) << flownText;
  const double cliMiss = std::strtod(summary.c_str() + key + 26, nullptr);
  std::printf("cubeplan-testbed-sim, testbed fly: %.3e m from the goal\n", cliMiss);
  // Exit 0: the goal reached, position and velocity (against the goal's 2 mm/s contact speed).
  EXPECT_EQ(code, 0) << flownText;
  EXPECT_NEAR(cliMiss, missOf(direct), 2e-3) << flownText;
  EXPECT_LE(cliMiss, bound + 1e-3) << flownText;
  EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(out) / "tracking.csv"));
  EXPECT_NE(summary.find("tracking_position_error_rms_m"), std::string::npos);
  RecordProperty("cli_final_error_m", std::to_string(cliMiss));
  std::filesystem::remove_all(dir);
}
