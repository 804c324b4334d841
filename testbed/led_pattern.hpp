#pragma once

#include <Eigen/Core>
#include <stdexcept>
#include <string>
#include <vector>
#include "planner/errors.hpp"

/// The LED patterns the visual pose estimation looks for: one per vehicle, LED positions
/// in the vehicle's body frame (metres). The file format (version 1):
///
///     {"cubeplan_leds": 1,
///      "vehicles": [{"name": "chaser", "leds": [[x, y, z], ...]}, ...]}
///
/// A pattern needs at least 4 LEDs that are not coplanar, no two closer than 5 mm, and
/// must not be symmetric (no rotation of the body maps the LED set onto itself with the
/// LEDs exchanged: its pose would be ambiguous); no two vehicles may carry congruent
/// patterns (they could not be told apart).
namespace cubeplan::testbed {

struct LedVehicle {
  std::string name;
  std::vector<Eigen::Vector3d> leds;  ///< body frame, m
};

/// A refused pattern file. what() reads "<file>: <field>: <problem>" with the field
/// written like "vehicles[1].leds[3][2]"; JSON syntax errors read
/// "<file>:<line>:<column>: invalid JSON: …" (field() empty).
class LedPatternError : public Error {
 public:
  LedPatternError(const std::string& file, const std::string& field, const std::string& problem)
      : Error(file, field, problem) {}
};

/// The tolerance of the geometric checks, as a fraction of a pattern's diameter (the
/// largest LED-to-LED distance): a pattern whose LEDs all lie within this of one plane is
/// coplanar, and one that a rotation maps onto itself (or onto another vehicle's pattern)
/// with every LED within this of a different LED is symmetric (congruent).
inline constexpr double kLedPatternTolerance = 0.02;

/// Reads and checks a pattern file; throws LedPatternError naming the file and the field.
std::vector<LedVehicle> loadLedPatterns(const std::string& path);
/// The same from text; `sourceName` names the text in messages.
std::vector<LedVehicle> parseLedPatterns(const std::string& jsonText,
                                         const std::string& sourceName);
/// The pattern file text of `vehicles` (one vehicle per line), as loadLedPatterns reads it.
std::string ledPatternsToJson(const std::vector<LedVehicle>& vehicles);

/// Checks one pattern (count, spacing, coplanarity, symmetry); throws LedPatternError with
/// file `source` and field `field`, the message naming the vehicle.
void checkLedVehicle(const LedVehicle& vehicle, const std::string& source,
                     const std::string& field);

/// The largest distance, after the best rigid alignment, between LED i of `a` moved by a
/// rotation and translation and LED perm[i] of `b`, minimised over the permutations `perm`
/// of `b` other than the identity when `a` is `b` (the same object), over all when not.
/// Small: `a` is symmetric (a == b) or congruent to `b`. +infinity when the LED counts
/// differ. Exposed for the tests.
double congruenceDistance(const LedVehicle& a, const LedVehicle& b);

}  // namespace cubeplan::testbed
