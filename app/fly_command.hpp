#pragma once

#include <string>

namespace cubeplan::app {

/// `cubeplan-cli testbed fly DIR --connect HOST:PORT [--key FILE] [--out OUT] [--lockstep]`.
struct FlyOptions {
  std::string dir;        ///< a planned folder: commands.csv (plan.json for the goal, optional)
  std::string connect;    ///< HOST:PORT of the vehicle or cubeplan-testbed-sim
  std::string keyFile;    ///< pre-shared key of the HMAC tag; empty: none
  std::string outDir;     ///< where link.log, telemetry.csv, summary.json go; empty: DIR/flight
  bool lockstep = false;  ///< the simulator runs with --lockstep: fly on a virtual clock
  int vehicle = 0;
};

/// Connects, arms, streams DIR/commands.csv's fan columns at its rate (heartbeat 10 Hz),
/// disarms at the end and writes OUT/link.log (every frame), OUT/telemetry.csv
/// (`t,x,y,theta,vx,vy,omega,mode,` each fan's applied thrust in N), OUT/tracking.csv
/// (with DIR/trajectory.csv: `t,plan_x,plan_y,plan_theta,x,y,theta,position_error,
/// attitude_error_deg`, the flown pose against the plan's at the same stream time) and
/// OUT/summary.json (final error against the goal, max and RMS tracking error, watchdog
/// trips, CRC errors, rejected frames, round trip, loss). Exit 0 flown, 3 bad input or no
/// connection, 4 the flight failed (link lost, ARM or a command rejected, a watchdog trip, or the
/// end outside the goal tolerances), 6 interrupted (the vehicle is disarmed first).
int runTestbedFly(const FlyOptions& options);

}  // namespace cubeplan::app
