#include "planner/export.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "planner/errors.hpp"
#include "planner/so3.hpp"

namespace cubeplan::planner {

namespace {

// The shortest text that reads back as exactly v (std::to_chars): the files carry the
// computed values to the last bit, at any distance from the origin.
void appendNumber(std::string& out, double v) {
  char buf[32];
  const std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

}  // namespace

std::vector<double> exportTimes(double horizon, double rate) {
  requirePositive(rate, "export.rate");
  const int n = static_cast<int>(std::floor(horizon * rate + 1e-9)) + 1;
  std::vector<double> t;
  t.reserve(static_cast<std::size_t>(n) + 1);
  for (int k = 0; k < n; ++k) {
    t.push_back(k / rate);
  }
  if (std::abs(t.back() - horizon) < 1e-9) {
    t.back() = horizon;
  } else {
    t.push_back(horizon);  // T is not a whole number of rows: a last, shorter interval
  }
  return t;
}

std::string trajectoryCsv(const PlannedMotion& motion, double rate) {
  const double T = motion.duration();
  const std::vector<double> times = exportTimes(T, rate);
  const auto n = times.size();
  std::string out = "t,x,y,z,vx,vy,vz,qw,qx,qy,qz,wx,wy,wz\n";
  out.reserve(out.size() + static_cast<std::size_t>(n) * 200);
  for (const double t : times) {
    const TrajectoryPoint p = motion.at(t);
    const Eigen::Quaterniond q = so3::toQuaternion(p.state.R);
    const double row[14] = {t,
                            p.state.x.x(),
                            p.state.x.y(),
                            p.state.x.z(),
                            p.state.v.x(),
                            p.state.v.y(),
                            p.state.v.z(),
                            q.w(),
                            q.x(),
                            q.y(),
                            q.z(),
                            p.state.w.x(),
                            p.state.w.y(),
                            p.state.w.z()};
    for (int i = 0; i < 14; ++i) {
      if (i > 0)
        out += ',';
      appendNumber(out, row[i]);
    }
    out += '\n';
  }
  return out;
}

namespace {

std::string commandRows(const PlannedMotion& motion, double rate, const PwmOptions* pwm) {
  const ThrusterLayout& layout = motion.layout();
  const double T = motion.duration();
  const std::vector<double> times = exportTimes(T, rate);
  const auto n = times.size();
  std::string out = "t,force_x,force_y,force_z,torque_x,torque_y,torque_z";
  for (const std::string& name : layout.actuatorNames()) {
    out += ',' + name;
  }
  const auto& thrusters = layout.thrusters();
  if (pwm) {
    for (const Thruster& t : thrusters) {
      out += ',' + t.name + "_on_time";
    }
  }
  out += '\n';
  Eigen::VectorXd u(layout.actuatorCount());
  std::vector<double> balance(thrusters.size(), 0.0);  // on-time owed to each valve, s
  for (std::size_t k = 0; k < n; ++k) {
    const double t0 = times[k];
    const double t1 = k + 1 < n ? times[k + 1] : T;
    Wrench mean;
    if (t1 > t0 + 1e-12) {
      mean = motion.meanWrench(t0, t1);
    }
    Eigen::Matrix<double, 6, 1> w;
    w << mean.torque, mean.force;
    layout.allocateInto(w, u);
    appendNumber(out, t0);
    for (int i = 0; i < 3; ++i) {
      out += ',';
      appendNumber(out, mean.force[i]);
    }
    for (int i = 0; i < 3; ++i) {
      out += ',';
      appendNumber(out, mean.torque[i]);
    }
    for (Eigen::Index i = 0; i < u.size(); ++i) {
      out += ',';
      appendNumber(out, u[i]);
    }
    if (pwm) {
      const double dt = std::max(t1 - t0, 0.0);
      for (std::size_t i = 0; i < thrusters.size(); ++i) {
        balance[i] += std::max(0.0, u[static_cast<Eigen::Index>(i)]) * dt / thrusters[i].maxThrust;
        double on = 0.0;
        if (balance[i] >= pwm->minOnTime && dt >= pwm->minOnTime) {
          on = std::min(balance[i], dt);
          balance[i] -= on;
        }
        out += ',';
        appendNumber(out, on);
      }
    }
    out += '\n';
  }
  return out;
}

}  // namespace

std::string trajectoryCsv(const TrajectoryGenerator& generator, const Motion& motion, double rate) {
  return trajectoryCsv(SplineMotionView(generator, motion), rate);
}

std::string commandsCsv(const PlannedMotion& motion, double rate) {
  return commandRows(motion, rate, nullptr);
}

std::string commandsCsv(const PlannedMotion& motion, double rate, const PwmOptions& pwm) {
  requirePositive(pwm.minOnTime, "pwm.min_on_time");
  return commandRows(motion, rate, &pwm);
}

std::string commandsCsv(const TrajectoryGenerator& generator, const Motion& motion, double rate) {
  return commandsCsv(SplineMotionView(generator, motion), rate);
}

Wrench CommandSequence::at(double time) const {
  if (t.empty()) {
    return {};
  }
  const auto it = std::upper_bound(t.begin(), t.end(), time);
  const auto k = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, (it - t.begin()) - 1));
  return wrench[k];
}

CommandSequence parseCommandsCsv(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  CommandSequence seq;
  if (!std::getline(in, line) ||
      line.rfind("t,force_x,force_y,force_z,torque_x,torque_y,torque_z", 0) != 0) {
    throw InvalidInput(
        "commands.csv",
        "line 1: expected the header t,force_x,force_y,force_z,torque_x,torque_y,torque_z,…");
  }
  int lineNo = 1;
  while (std::getline(in, line)) {
    ++lineNo;
    if (line.empty())
      continue;
    double v[7];
    const char* s = line.c_str();
    for (int i = 0; i < 7; ++i) {
      char* end = nullptr;
      v[i] = std::strtod(s, &end);
      if (end == s || !std::isfinite(v[i]) || (i < 6 && *end != ',')) {
        throw InvalidInput("commands.csv", "line " + std::to_string(lineNo) +
                                               ": expected at least 7 comma-separated numbers");
      }
      s = end + (*end == ',' ? 1 : 0);
    }
    if (!seq.t.empty() && v[0] <= seq.t.back()) {
      throw InvalidInput("commands.csv",
                         "line " + std::to_string(lineNo) + ": times must increase");
    }
    seq.t.push_back(v[0]);
    Wrench w;
    w.force = Eigen::Vector3d(v[1], v[2], v[3]);
    w.torque = Eigen::Vector3d(v[4], v[5], v[6]);
    seq.wrench.push_back(w);
  }
  return seq;
}

TrajectoryRows parseTrajectoryCsv(const std::string& text, const std::string& source) {
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line) || line != "t,x,y,z,vx,vy,vz,qw,qx,qy,qz,wx,wy,wz") {
    throw InvalidInput(source, "line 1: expected the header t,x,y,z,vx,vy,vz,qw,qx,qy,qz,wx,wy,wz");
  }
  TrajectoryRows rows;
  for (int lineNo = 2; std::getline(in, line); ++lineNo) {
    if (line.empty())
      continue;
    const std::string where = "line " + std::to_string(lineNo) + ": ";
    double v[14];
    const char* s = line.c_str();
    for (int i = 0; i < 14; ++i) {
      char* end = nullptr;
      v[i] = std::strtod(s, &end);
      const char expected = i < 13 ? ',' : '\0';
      if (end == s || !std::isfinite(v[i]) || *end != expected) {
        throw InvalidInput(source, where + "expected 14 comma-separated finite numbers");
      }
      s = end + 1;
    }
    if (!rows.t.empty() && v[0] <= rows.t.back()) {
      throw InvalidInput(source, where + "times must increase");
    }
    const Eigen::Quaterniond q(v[7], v[8], v[9], v[10]);
    if (!(std::abs(q.norm() - 1.0) <= 1e-6)) {
      throw InvalidInput(source,
                         where + "the quaternion (qw, qx, qy, qz) is not a unit quaternion");
    }
    State x;
    x.x = Eigen::Vector3d(v[1], v[2], v[3]);
    x.v = Eigen::Vector3d(v[4], v[5], v[6]);
    x.R = q.normalized().toRotationMatrix();
    x.w = Eigen::Vector3d(v[11], v[12], v[13]);
    rows.t.push_back(v[0]);
    rows.states.push_back(x);
  }
  if (rows.t.empty()) {
    throw InvalidInput(source, "has no data row");
  }
  return rows;
}

}  // namespace cubeplan::planner
