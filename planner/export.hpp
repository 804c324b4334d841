#pragma once

#include <string>
#include <vector>

#include "planner/planned_motion.hpp"

/// Command-sequence and trajectory export (text; the caller writes files atomically).
namespace cubeplan::planner {

/// `t,x,y,z,vx,vy,vz,qw,qx,qy,qz,wx,wy,wz` at `rate` Hz from 0 to T inclusive (the last
/// row at T exactly): position and velocity in the frame, attitude body→frame as a unit
/// quaternion with qw ≥ 0, ω in body axes.
/// The row times of the exports: k / rate for k = 0, 1, … up to T, and T itself as the
/// last row (exactly; an extra, shorter last interval when T·rate is not a whole number).
/// InvalidInput "export.rate" unless rate > 0.
std::vector<double> exportTimes(double horizon, double rate);

std::string trajectoryCsv(const PlannedMotion& motion, double rate);
std::string trajectoryCsv(const TrajectoryGenerator& generator, const Motion& motion, double rate);

/// `t,force_x,force_y,force_z,torque_x,torque_y,torque_z,<actuator names…>` at `rate` Hz:
/// the body-frame control force and torque and each actuator's command. Every row holds
/// until the next (zero-order hold, as an actuator executes it) and carries the mean of
/// the exact control over its interval (PlannedMotion::meanWrench), so the impulse of
/// each interval is reproduced; actuator commands are the allocation of that mean
/// wrench. The last row, at T, holds zero: the plan ends there.
std::string commandsCsv(const PlannedMotion& motion, double rate);

/// Pulse-width modulation of the thrusters for valves that are either shut or fully open.
struct PwmOptions {
  /// Shortest opening a valve can make, s (its minimum impulse bit is this × its max
  /// thrust); > 0.
  double minOnTime = 0.01;
};
/// commandsCsv() with one more column per thruster, `<name>_on_time`: how long, from the
/// start of the row, the valve is open at full thrust. The on-times carry the impulse of
/// the thrust commands: each row's wanted impulse u·Δt/u_max (as an on-time) is added to
/// a running balance; the valve opens for the balance when it reaches minOnTime (at most
/// Δt), and what it could not deliver stays in the balance. So on every prefix of rows
/// the delivered impulse differs from the commanded one by less than one minimum impulse
/// bit per thruster, and every on-time is 0 or within [minOnTime, Δt].
std::string commandsCsv(const PlannedMotion& motion, double rate, const PwmOptions& pwm);
std::string commandsCsv(const TrajectoryGenerator& generator, const Motion& motion, double rate);

/// Zero-order-hold control function reading the rows of commandsCsv() back (for checking
/// an exported sequence): the wrench of the row whose interval contains t.
struct CommandSequence {
  std::vector<double> t;
  std::vector<Wrench> wrench;
  Wrench at(double time) const;
};
/// Parses the text written by commandsCsv(); throws InvalidInput("commands.csv", …) with
/// the line number on malformed input.
CommandSequence parseCommandsCsv(const std::string& text);

/// The rows of a trajectory.csv read back: times and full states.
struct TrajectoryRows {
  std::vector<double> t;
  std::vector<State> states;
};
/// Parses the text written by trajectoryCsv(): the header
/// t,x,y,z,vx,vy,vz,qw,qx,qy,qz,wx,wy,wz and rows of exactly 14 finite numbers, times
/// increasing, unit quaternions (|‖q‖ − 1| ≤ 1e-6; the file holds them to 1e-16). Throws
/// InvalidInput(source, "line N: …") on anything else, and for a file without data rows.
TrajectoryRows parseTrajectoryCsv(const std::string& text,
                                  const std::string& source = "trajectory.csv");

}  // namespace cubeplan::planner
