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

void requireFinite(double value, std::string_view field) {
  if (!std::isfinite(value)) {
    throw InvalidInput(std::string(field), "must be a finite number, got " + show(value));
  }
}

void requirePositive(double value, std::string_view field) {
  requireFinite(value, field);
  if (!(value > 0.0)) {
    throw InvalidInput(std::string(field), "must be positive, got " + show(value));
  }
}

void requireNonNegative(double value, std::string_view field) {
  requireFinite(value, field);
  if (value < 0.0) {
    throw InvalidInput(std::string(field), "must not be negative, got " + show(value));
  }
}

}  // namespace cubeplan::planner
