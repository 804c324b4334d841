#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "planner/dynamics.hpp"
#include "planner/environment.hpp"

/// CCSDS exports of a plan (text; the caller writes files atomically): the trajectory as
/// an Orbit Ephemeris Message (OEM 2.0, CCSDS 502.0-B-2, KVN) and the attitude as an
/// Attitude Ephemeris Message (AEM 1.0, CCSDS 504.0-B-1, KVN), and readers for both.
///
/// Frames. The engine's frame (docs/engine.md) integrates the HCW force
/// m[2ω_c ż, −ω_c² y, −2ω_c ẋ + 3ω_c² z] with z away from Earth. In the target's RSW frame
/// (R radial outward, S along-track in the direction of motion, W = R × S orbit normal) the
/// HCW equations read R̈ = 3ω²R + 2ωṠ, S̈ = −2ωṘ, Ẅ = −ω²W, so with z = R the engine's
/// equations hold only for x = −S and y = −W (x × y = z is then right-handed):
///   R = z,  S = −x,  W = −y.
/// (The reading x = +S, y = +W, z = +R contradicts the sign of the Coriolis terms.) HCW
/// plans are written in REF_FRAME = RSW_ROTATING (SANA orbit-relative frame; velocities
/// relative to the rotating frame, as the engine's are) centred on `centerName`. Plans
/// without an orbit (constant gravity, or no environment) are written unchanged in the
/// scenario frame, REF_FRAME = CUBEPLAN_LOCAL, explained by COMMENT lines.
///
/// Attitude. ATTITUDE_DIR = A2B with REF_FRAME_A = the frame above and REF_FRAME_B =
/// SC_BODY_1: the quaternion of the rotation that carries the frame's axes onto the body
/// axes (CCSDS 504.0-B-2 annex F2; Orekit reads A2B the same way), i.e. of the matrix
/// F·R whose columns are the body axes in frame-A coordinates (R: body → engine frame,
/// F: engine frame → frame A). QUATERNION_TYPE = LAST (Q1 Q2 Q3 QC, the order AEM 2.0
/// fixes), signs chosen so that consecutive quaternions lie in the same hemisphere (the
/// first with QC ≥ 0). ATTITUDE_TYPE = QUATERNION/RATE with RATE_FRAME = REF_FRAME_B: the
/// body rate ω relative to frame A in body axes, deg/s.
///
/// Units and time. Positions km, velocities km/s (1 m = 1e-3 km), 16 significant digits.
/// TIME_SYSTEM = UTC; the time tag of t is `epoch` + t (calendar days of 86400 s: a plan
/// spanning a leap second would be stamped 1 s off after it).
namespace cubeplan::planner {

/// Epoch of t = 0 when the scenario gives none (scenarios have no epoch field).
inline constexpr const char* kDefaultCcsdsEpoch = "2000-01-01T00:00:00.000";

enum class CcsdsFrame {
  RswRotating,  ///< HCW plans: REF_FRAME = RSW_ROTATING, (R, S, W) = (z, −x, −y)
  Local,        ///< no orbit: REF_FRAME = CUBEPLAN_LOCAL, the scenario axes unchanged
};

/// RswRotating for the HCW model, Local for constant gravity and none.
CcsdsFrame ccsdsFrameFor(Environment::Model model);
/// "RSW_ROTATING" or "CUBEPLAN_LOCAL".
const char* ccsdsFrameName(CcsdsFrame frame);
/// F with v_frame = F v_engine: [[0,0,1],[−1,0,0],[0,−1,0]] for RswRotating, I for Local.
Eigen::Matrix3d ccsdsFrameRotation(CcsdsFrame frame);

struct CcsdsMetadata {
  std::string objectName = "UNKNOWN";  ///< OBJECT_NAME: the vehicle
  std::string objectId = "UNKNOWN";    ///< OBJECT_ID (international designator or UNKNOWN)
  std::string originator = "CUBEPLAN";
  std::string centerName = "UNKNOWN";      ///< CENTER_NAME: the origin of the frame
  std::string epoch = kDefaultCcsdsEpoch;  ///< UTC of t = 0 (YYYY-MM-DDThh:mm:ss[.f] or YYYY-DDD…)
  std::string creationDate;  ///< UTC, same formats; required (the engine reads no clock)
  CcsdsFrame frame = CcsdsFrame::RswRotating;
  std::vector<std::string> comments;  ///< extra COMMENT lines of the header
};

/// OEM text of the samples (t strictly increasing, seconds from the epoch; states in the
/// engine frame, m and m/s). Throws InvalidInput naming the offending metadata field
/// ("ccsds.epoch", …), "t[k]" or "states[k]".
std::string oemText(const std::vector<double>& t, const std::vector<State>& states,
                    const CcsdsMetadata& metadata);
/// AEM text of the same samples (attitude and body rate of each state).
std::string aemText(const std::vector<double>& t, const std::vector<State>& states,
                    const CcsdsMetadata& metadata);

/// What the readers return: the header and metadata as written, and the time tags as
/// seconds from START_TIME.
struct CcsdsEphemeris {
  std::string version;  ///< CCSDS_OEM_VERS / CCSDS_AEM_VERS
  std::string creationDate, originator;
  std::string objectName, objectId, centerName;
  CcsdsFrame frame = CcsdsFrame::RswRotating;
  std::string timeSystem, startTime, stopTime;
  std::vector<std::string> comments;  ///< every COMMENT line, in order
  std::vector<double> t;              ///< s from START_TIME
};

struct OemEphemeris : CcsdsEphemeris {
  std::vector<Eigen::Vector3d> position;  ///< engine frame, m
  std::vector<Eigen::Vector3d> velocity;  ///< engine frame, m/s
};

struct AemEphemeris : CcsdsEphemeris {
  std::vector<Eigen::Matrix3d> attitude;  ///< body → engine frame
  std::vector<Eigen::Vector3d> rate;      ///< body axes, rad/s
};

/// Reads an OEM in KVN (versions 1.0–3.0; one segment, no covariance block, REF_FRAME
/// RSW_ROTATING or CUBEPLAN_LOCAL) back into the engine frame. Throws
/// InvalidInput(source, "line N: …") on malformed text.
OemEphemeris parseOem(const std::string& text, const std::string& source = "OEM");
/// Reads an AEM 1.0 in KVN (one segment, QUATERNION or QUATERNION/RATE, either
/// QUATERNION_TYPE and ATTITUDE_DIR, RATE_FRAME either frame, SC_BODY_n against
/// RSW_ROTATING or CUBEPLAN_LOCAL) back into body → engine frame rotations.
AemEphemeris parseAem(const std::string& text, const std::string& source = "AEM");

/// Seconds from `from` to `to`, both CCSDS UTC time tags (86400-s days). Throws
/// InvalidInput(field) when either is malformed.
double ccsdsSecondsBetween(const std::string& from, const std::string& to,
                           const std::string& field = "time");

}  // namespace cubeplan::planner
