// `cubeplan-cli testbed fly`: a planned folder's fan commands flown through the vehicle link.
#include "app/fly_command.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "app/plan_command.hpp"
#include "planner/errors.hpp"
#include "scene/atomic_file.hpp"
#include "scene/scenario.hpp"
#include "testbed/ground_station.hpp"
#include "testbed/minimum_thrust_modulator.hpp"

namespace cubeplan::app {

namespace lk = testbed::link;

namespace {

std::atomic<bool> g_interrupted{false};
void onInterrupt(int) {
  g_interrupted = true;
}

std::string readFile(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) {
    throw planner::InvalidInput(p.string(), "cannot be read");
  }
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Goal {
  double x = 0, y = 0, theta = 0;
  double vx = 0, vy = 0;  ///< the goal velocity (a docking goal arrives moving)
  bool hasTheta = false;
  double positionTolerance = 0.01;
  double velocityTolerance = 0.001;
  std::vector<double> minimumThrust;  ///< N per fan, of the scenario's thruster layout
};

// The goal of plan.json's scenario in table coordinates (the table frame is the engine's
// frame in the plane: x, y, and θ the rotation about z).
std::optional<Goal> readGoal(const std::filesystem::path& dir) {
  const auto path = dir / "plan.json";
  if (!std::filesystem::exists(path)) {
    return std::nullopt;
  }
  const nlohmann::json plan = nlohmann::json::parse(readFile(path), nullptr, false);
  if (plan.is_discarded() || !plan.contains("scenario")) {
    throw planner::InvalidInput(path.string(), "is not a CubePlan plan file");
  }
  const scene::LoadResult loaded =
      scene::parseScenario(plan["scenario"].dump(), path.string(), dir.string());
  const auto& g = loaded.scenario.goal;
  Goal out;
  out.x = g.position.x();
  out.y = g.position.y();
  out.vx = g.velocity.x();
  out.vy = g.velocity.y();
  if (g.orientation) {
    const Eigen::Quaterniond q = *g.orientation;
    out.theta = std::atan2(2.0 * (q.w() * q.z() + q.x() * q.y()),
                           1.0 - 2.0 * (q.y() * q.y() + q.z() * q.z()));
    out.hasTheta = true;
  }
  out.positionTolerance = g.positionTolerance;
  out.velocityTolerance = g.velocityTolerance;
  out.minimumThrust = testbed::minimumThrusts(loaded.scenario.vehicle.layout());
  return out;
}

double wrapAngle(double a) {
  return std::remainder(a, 2.0 * std::numbers::pi);
}

// trajectory.csv's planar pose (x, y, θ) against time, for the tracking error.
struct PlanTrack {
  std::vector<double> t, x, y, theta;  // θ unwrapped, so it interpolates across ±π
  bool empty() const { return t.size() < 2; }
  // Linear between rows, clamped to the ends.
  std::array<double, 3> at(double time) const {
    const auto it = std::upper_bound(t.begin(), t.end(), time);
    const std::size_t k = std::min(
        t.size() - 2, static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, (it - t.begin()) - 1)));
    const double a = std::clamp((time - t[k]) / (t[k + 1] - t[k]), 0.0, 1.0);
    return {x[k] + a * (x[k + 1] - x[k]), y[k] + a * (y[k + 1] - y[k]),
            theta[k] + a * (theta[k + 1] - theta[k])};
  }
};

PlanTrack readPlanTrack(const std::filesystem::path& path) {
  PlanTrack track;
  if (!std::filesystem::exists(path)) {
    return track;
  }
  std::istringstream in(readFile(path));
  std::string line;
  if (!std::getline(in, line) || line.rfind("t,x,y,z,vx,vy,vz,qw,qx,qy,qz", 0) != 0) {
    throw planner::InvalidInput(path.string(), "line 1: expected t,x,y,z,vx,vy,vz,qw,qx,qy,qz,…");
  }
  int lineNo = 1;
  while (std::getline(in, line)) {
    ++lineNo;
    if (line.empty()) {
      continue;
    }
    double v[11];
    const char* p = line.c_str();
    for (double& value : v) {
      char* end = nullptr;
      value = std::strtod(p, &end);
      if (end == p || !std::isfinite(value)) {
        throw planner::InvalidInput(path.string(),
                                    "line " + std::to_string(lineNo) + ": expected numbers");
      }
      p = *end == ',' ? end + 1 : end;
    }
    const double yaw =
        std::atan2(2.0 * (v[7] * v[10] + v[8] * v[9]), 1.0 - 2.0 * (v[9] * v[9] + v[10] * v[10]));
    const double unwrapped =
        track.theta.empty() ? yaw : track.theta.back() + wrapAngle(yaw - track.theta.back());
    track.t.push_back(v[0]);
    track.x.push_back(v[1]);
    track.y.push_back(v[2]);
    track.theta.push_back(unwrapped);
  }
  return track;
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

}  // namespace

int runTestbedFly(const FlyOptions& o) {
  const std::filesystem::path dir(o.dir);
  const std::filesystem::path out =
      o.outDir.empty() ? dir / "flight" : std::filesystem::path(o.outDir);
  const std::optional<Goal> goal = readGoal(dir);
  // Fans give no thrust below their minimum: sub-minimum set-points are flown as impulse
  // (testbed/minimum_thrust_modulator.hpp), the minimum from plan.json's thruster layout.
  auto source = std::make_shared<lk::SequenceCommandSource>(
      lk::SequenceCommandSource::fromCommandsCsv(readFile(dir / "commands.csv")));
  if (goal && std::any_of(goal->minimumThrust.begin(), goal->minimumThrust.end(),
                          [](double m) { return m > 0.0; })) {
    try {
      source->modulateMinimumThrust(goal->minimumThrust);
    } catch (const planner::InvalidInput&) {
      throw planner::InvalidInput((dir / "commands.csv").string(),
                                  std::to_string(source->fanCount()) +
                                      " fan columns, but plan.json's layout has " +
                                      std::to_string(goal->minimumThrust.size()) + " thrusters");
    }
  }
  std::pair<std::string, std::uint16_t> address;
  try {
    address = lk::parseHostPort(o.connect);
  } catch (const std::invalid_argument& e) {
    throw planner::InvalidInput("--connect", e.what());
  }
  lk::GroundOptions go;
  if (!o.keyFile.empty()) {
    try {
      go.key = lk::readKeyFile(o.keyFile);
    } catch (const std::exception& e) {
      throw planner::InvalidInput("--key", e.what());
    }
  }
  go.vehicle = static_cast<std::uint8_t>(o.vehicle);
  go.lockstep = o.lockstep;
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (!std::filesystem::is_directory(out)) {
    throw scene::FileWriteError(out.string(), "cannot create the directory");
  }
  go.logPath = (out / "link.log").string();

  std::unique_ptr<lk::Transport> transport;
  try {
    transport = lk::connectTcp(address.first, address.second, std::chrono::milliseconds(3000));
  } catch (const lk::LinkError& e) {
    std::fprintf(stderr, "cubeplan-cli testbed fly: %s\n", e.what());
    return kExitInvalidInput;
  }
  std::unique_ptr<lk::GroundStation> station;
  try {
    station = std::make_unique<lk::GroundStation>(std::move(transport), go);
  } catch (const std::runtime_error& e) {
    throw scene::FileWriteError(go.logPath, e.what());
  }
  lk::GroundStation& ground = *station;
  const auto up = [](const lk::GroundStatus& s) {
    return s.link == lk::LinkState::Up && s.latest.has_value();
  };
  if (!ground.waitFor(up, std::chrono::milliseconds(1000))) {
    std::fprintf(stderr, "cubeplan-cli testbed fly: %s: no STATE from vehicle %d within 1 s\n",
                 o.connect.c_str(), o.vehicle);
    return kExitInvalidInput;
  }
  const lk::State first = *ground.status().latest;
  if (first.thrust.size() != source->fanCount()) {
    std::fprintf(
        stderr,
        "cubeplan-cli testbed fly: invalid input: %s: %zu fan columns, the vehicle has %zu fans\n",
        (dir / "commands.csv").string().c_str(), source->fanCount(), first.thrust.size());
    return kExitInvalidInput;
  }
  std::printf(
      "connected to %s: vehicle %d %s at (%.4f, %.4f) m, %.2f deg; flying %zu commands over %.1f "
      "s\n",
      o.connect.c_str(), o.vehicle, lk::modeName(first.mode), first.x, first.y,
      first.theta * 180 / std::numbers::pi, source->times().size(), source->duration());
  std::fflush(stdout);

  g_interrupted = false;
  const auto previousInt = std::signal(SIGINT, onInterrupt);
  bool failed = false;
  std::string why;
  ground.arm();
  const bool armed = ground.waitFor(
      [](const lk::GroundStatus& s) {
        return (s.lastAck && s.lastAck->type == lk::MessageType::Arm &&
                s.lastAck->result != lk::AckResult::Accepted) ||
               (s.latest && s.latest->mode == lk::Mode::Armed);
      },
      std::chrono::milliseconds(1000));
  const auto armAck = ground.status().lastAck;
  if (!armed || !armAck || armAck->result != lk::AckResult::Accepted) {
    failed = true;
    why = armed && armAck ? std::string("ARM rejected: ") + lk::ackResultName(armAck->result)
                          : "the vehicle did not arm within 1 s";
  } else {
    ground.fly(source);
    double nextPrint = 0;
    for (;;) {
      ground.waitFor([](const lk::GroundStatus&) { return false; }, std::chrono::milliseconds(50));
      const lk::GroundStatus s = ground.status();
      if (g_interrupted) {
        ground.stopFlying();
        ground.disarm();
        ground.waitFor(
            [](const lk::GroundStatus& st) {
              return st.latest && st.latest->mode != lk::Mode::Armed;
            },
            std::chrono::milliseconds(500));
        std::fprintf(stderr, "cubeplan-cli testbed fly: interrupted; the vehicle is disarmed\n");
        std::signal(SIGINT, previousInt);
        return kExitCancelled;
      }
      if (s.link != lk::LinkState::Up) {
        failed = true;
        why = std::string("link ") + lk::linkStateName(s.link);
        break;
      }
      if (s.latest && s.latest->mode != lk::Mode::Armed && s.streaming) {
        failed = true;
        why = std::string("the vehicle left ARMED (") + lk::modeName(s.latest->mode) + ")";
        ground.stopFlying();
        break;
      }
      if (s.acksRejected > 0) {
        failed = true;
        why = s.lastError;
        ground.stopFlying();
        ground.disarm();
        break;
      }
      if (s.finished) {
        break;
      }
      if (s.streamTime >= nextPrint && s.latest) {
        std::printf("t %6.1f s  x %8.4f  y %8.4f  theta %7.2f deg  %s  rtt %.2f ms\n", s.streamTime,
                    s.latest->x, s.latest->y, s.latest->theta * 180 / std::numbers::pi,
                    lk::modeName(s.latest->mode), s.rttMs);
        std::fflush(stdout);
        nextPrint = s.streamTime + 5.0;
      }
    }
  }
  std::signal(SIGINT, previousInt);
  // Let the last STATE rows in (the vehicle is SAFE after the closing DISARM).
  ground.waitFor(
      [](const lk::GroundStatus& s) { return s.latest && s.latest->mode != lk::Mode::Armed; },
      std::chrono::milliseconds(500));
  ground.waitFor([](const lk::GroundStatus&) { return false; }, std::chrono::milliseconds(100));
  const lk::GroundStatus s = ground.status();
  const auto rows = ground.takeTelemetry();
  ground.close();

  // telemetry.csv: the flown vehicle's STATE rows.
  std::ostringstream csv;
  csv << "t,x,y,theta,vx,vy,omega,mode";
  for (std::size_t f = 0; f < first.thrust.size(); ++f) {
    csv << ",fan" << f << "_thrust";
  }
  csv << '\n';
  csv.precision(9);
  for (const auto& r : rows) {
    if (r.vehicle != o.vehicle) {
      continue;
    }
    const auto& st = r.state;
    csv << 1e-6 * static_cast<double>(st.tUs) << ',' << st.x << ',' << st.y << ',' << st.theta
        << ',' << st.vx << ',' << st.vy << ',' << st.omega << ',' << lk::modeName(st.mode);
    for (auto t : st.thrust) {
      csv << ',' << 1e-5 * t;
    }
    csv << '\n';
  }
  scene::writeFileAtomically((out / "telemetry.csv").string(), csv.str());

  // tracking.csv: the flown pose against the plan's at the same stream time (the STATE's
  // ground reception time from the moment streaming began), over the plan's duration.
  const PlanTrack track = readPlanTrack(dir / "trajectory.csv");
  double maxPos = 0, sumPos2 = 0, maxAtt = 0, sumAtt2 = 0;
  std::size_t tracked = 0;
  if (!track.empty() && s.streamStartUs > 0) {
    std::ostringstream tr;
    tr << "t,plan_x,plan_y,plan_theta,x,y,theta,position_error,attitude_error_deg\n";
    tr.precision(9);
    const double end = track.t.back();
    for (const auto& r : rows) {
      if (r.vehicle != o.vehicle || r.groundUs < s.streamStartUs) {
        continue;
      }
      const double t = 1e-6 * static_cast<double>(r.groundUs - s.streamStartUs);
      if (t > end) {
        continue;
      }
      const auto p = track.at(t);
      const double dp = std::hypot(r.state.x - p[0], r.state.y - p[1]);
      const double da = std::abs(wrapAngle(r.state.theta - p[2])) * 180 / std::numbers::pi;
      tr << t << ',' << p[0] << ',' << p[1] << ',' << wrapAngle(p[2]) << ',' << r.state.x << ','
         << r.state.y << ',' << r.state.theta << ',' << dp << ',' << da << '\n';
      maxPos = std::max(maxPos, dp);
      maxAtt = std::max(maxAtt, da);
      sumPos2 += dp * dp;
      sumAtt2 += da * da;
      ++tracked;
    }
    scene::writeFileAtomically((out / "tracking.csv").string(), tr.str());
  }

  // The final state is the one at the end of the commands (the goal is the plan's state
  // then; the vehicle coasts on after, at the goal velocity): the first STATE received at
  // or after that stream time, else the last one.
  const lk::State latest = s.latest.value_or(first);  // the counters: the whole session
  lk::State last = latest;
  double finalAt = -1;
  if (s.streamStartUs > 0) {
    for (const auto& r : rows) {
      if (r.vehicle != o.vehicle || r.groundUs < s.streamStartUs) {
        continue;
      }
      const double t = 1e-6 * static_cast<double>(r.groundUs - s.streamStartUs);
      if (t >= source->duration() - 1e-9) {
        last = r.state;
        finalAt = t;
        break;
      }
    }
  }
  const std::uint32_t trips = latest.watchdogTrips - first.watchdogTrips;
  nlohmann::json summary;
  summary["connect"] = o.connect;
  summary["vehicle"] = o.vehicle;
  summary["commands"] = source->times().size();
  summary["final_state"] = {{"x", last.x},   {"y", last.y},   {"theta", last.theta},
                            {"vx", last.vx}, {"vy", last.vy}, {"omega", last.omega}};
  if (finalAt >= 0) {
    summary["final_stream_time_s"] = finalAt;
  }
  summary["watchdog_trips"] = trips;
  summary["crc_errors_vehicle"] = latest.crcErrors - first.crcErrors;
  summary["crc_errors_ground"] = s.crcErrors;
  summary["rejected"] = latest.rejected - first.rejected;
  summary["acks_rejected"] = s.acksRejected;
  summary["rtt_ms_last"] = s.rttMs;
  summary["rtt_ms_max"] = s.rttMaxMs;
  summary["loss"] = s.loss;
  summary["frames_out"] = s.framesOut;
  summary["frames_in"] = s.framesIn;
  summary["failed"] = failed ? why : "";
  if (tracked > 0) {
    const double n = static_cast<double>(tracked);
    summary["tracking_samples"] = tracked;
    summary["tracking_position_error_max_m"] = maxPos;
    summary["tracking_position_error_rms_m"] = std::sqrt(sumPos2 / n);
    summary["tracking_attitude_error_max_deg"] = maxAtt;
    summary["tracking_attitude_error_rms_deg"] = std::sqrt(sumAtt2 / n);
  }
  bool reached = true;
  if (goal) {
    const double dp = std::hypot(last.x - goal->x, last.y - goal->y);
    const double dv = std::hypot(last.vx - goal->vx, last.vy - goal->vy);
    summary["final_position_error_m"] = dp;
    summary["final_speed_mps"] = std::hypot(last.vx, last.vy);
    summary["final_velocity_error_mps"] = dv;
    if (goal->hasTheta) {
      summary["final_attitude_error_deg"] =
          std::abs(wrapAngle(last.theta - goal->theta)) * 180 / std::numbers::pi;
    }
    summary["goal_position_tolerance_m"] = goal->positionTolerance;
    reached = dp <= goal->positionTolerance && dv <= goal->velocityTolerance;
    summary["goal_reached"] = reached;
  }
  scene::writeFileAtomically((out / "summary.json").string(), summary.dump(2) + "\n");

  std::printf("flown: final (%.4f, %.4f) m, %.2f deg", last.x, last.y,
              last.theta * 180 / std::numbers::pi);
  if (goal) {
    std::printf("; %s m from the goal (tolerance %g)",
                fmt("%.3e", std::hypot(last.x - goal->x, last.y - goal->y)).c_str(),
                goal->positionTolerance);
  }
  std::printf(
      "; watchdog trips %u, CRC errors %u (vehicle) %llu (ground), rejected %u, rtt max %.2f ms\n",
      trips, latest.crcErrors - first.crcErrors, static_cast<unsigned long long>(s.crcErrors),
      latest.rejected - first.rejected, s.rttMaxMs);
  if (tracked > 0) {
    std::printf(
        "tracking against the plan: position error max %.3e m, RMS %.3e m; attitude error max "
        "%.2f deg, RMS %.2f deg (%zu samples)\n",
        maxPos, std::sqrt(sumPos2 / static_cast<double>(tracked)), maxAtt,
        std::sqrt(sumAtt2 / static_cast<double>(tracked)), tracked);
  }
  std::printf("wrote %s/{link.log,telemetry.csv,%ssummary.json}\n", out.string().c_str(),
              tracked > 0 ? "tracking.csv," : "");
  if (failed) {
    std::fprintf(stderr, "cubeplan-cli testbed fly: flight failed: %s\n", why.c_str());
    return kExitCheckFailed;
  }
  if (trips > 0) {
    std::fprintf(stderr, "cubeplan-cli testbed fly: the watchdog tripped %u time(s)\n", trips);
    return kExitCheckFailed;
  }
  if (!reached) {
    std::fprintf(stderr,
                 "cubeplan-cli testbed fly: the vehicle ended outside the goal tolerances\n");
    return kExitCheckFailed;
  }
  return kExitOk;
}

}  // namespace cubeplan::app
