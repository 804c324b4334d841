#include "planner/errors.hpp"

#include <cmath>
#include <sstream>

namespace cubeplan::planner {

namespace {
std::string show(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}
}  // namespace

void requireFinite(double value, const std::string& field) {
  if (!std::isfinite(value)) {
    throw InvalidInput(field, "must be a finite number, got " + show(value));
  }
}

void requirePositive(double value, const std::string& field) {
  requireFinite(value, field);
  if (!(value > 0.0)) {
    throw InvalidInput(field, "must be positive, got " + show(value));
  }
}

void requireNonNegative(double value, const std::string& field) {
  requireFinite(value, field);
  if (value < 0.0) {
    throw InvalidInput(field, "must not be negative, got " + show(value));
  }
}

}  // namespace cubeplan::planner
