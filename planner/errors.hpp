#pragma once

#include <stdexcept>
#include <string>

namespace cubeplan::planner {

/// Thrown for invalid input to the engine. `field()` names the offending field
/// (e.g. "vehicle.mass"), and `what()` reads "<field>: <problem>".
class InvalidInput : public std::invalid_argument {
 public:
  InvalidInput(std::string field, const std::string& problem)
      : std::invalid_argument(field + ": " + problem), field_(std::move(field)) {}
  const std::string& field() const noexcept { return field_; }

 private:
  std::string field_;
};

/// Helpers that throw InvalidInput with a message naming the field.
void requireFinite(double value, const std::string& field);
void requirePositive(double value, const std::string& field);
void requireNonNegative(double value, const std::string& field);

}  // namespace cubeplan::planner
