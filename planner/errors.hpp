#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace cubeplan {

/// The base of every error CubePlan reports about its input or its files: the file (may be
/// empty), the field path within it (may be empty, e.g. "obstacles[2].radius") and the
/// problem, saying what was expected and what was found. what() reads
/// "<file>: <field>: <problem>" with the empty parts left out. Catch this one type where
/// the kind does not matter (the command line's and the desktop app's last resort); use
/// problem() and field(), never a slice of what(), to show the parts.
class Error : public std::runtime_error {
 public:
  Error(std::string file, std::string field, std::string problem)
      : std::runtime_error(compose(file, field, problem)),
        file_(std::move(file)),
        field_(std::move(field)),
        problem_(std::move(problem)) {}

  const std::string& file() const noexcept { return file_; }
  const std::string& field() const noexcept { return field_; }
  const std::string& problem() const noexcept { return problem_; }

  /// "<file>: <field>: <problem>", the empty parts left out.
  static std::string compose(const std::string& file, const std::string& field,
                             const std::string& problem) {
    std::string m;
    for (const std::string* part : {&file, &field}) {
      if (!part->empty()) {
        m += *part + ": ";
      }
    }
    return m + problem;
  }

 protected:
  /// For a subclass whose what() reads otherwise (e.g. "<file>:<line>:<column>: …").
  Error(const std::string& what, std::string file, std::string field, std::string problem)
      : std::runtime_error(what),
        file_(std::move(file)),
        field_(std::move(field)),
        problem_(std::move(problem)) {}

 private:
  std::string file_;
  std::string field_;
  std::string problem_;
};

}  // namespace cubeplan

namespace cubeplan::planner {

/// Thrown for invalid input to the engine. `field()` names the offending field
/// (e.g. "vehicle.mass"), and `what()` reads "<field>: <problem>"; file() is empty.
class InvalidInput : public Error {
 public:
  InvalidInput(std::string field, const std::string& problem)
      : Error({}, std::move(field), problem) {}
};

/// Helpers that throw InvalidInput with a message naming the field. The name is a view:
/// a valid value costs no string (they run on hot paths, e.g. every collision query).
void requireFinite(double value, std::string_view field);
void requirePositive(double value, std::string_view field);
void requireNonNegative(double value, std::string_view field);

}  // namespace cubeplan::planner
