#pragma once

#include <cstdio>

#include "app/plan_command.hpp"
#include "planner/errors.hpp"
#include "scene/atomic_file.hpp"
#include "scene/mesh.hpp"
#include "scene/scenario.hpp"

namespace cubeplan::app {

/// The kind of a CubePlan error as the command line names it: "invalid scenario",
/// "invalid mesh", "cannot write" or "invalid input" (everything else).
inline const char* errorKind(const Error& e) {
  if (dynamic_cast<const scene::ScenarioError*>(&e) != nullptr) {
    return "invalid scenario";
  }
  if (dynamic_cast<const scene::MeshError*>(&e) != nullptr) {
    return "invalid mesh";
  }
  if (dynamic_cast<const scene::FileWriteError*>(&e) != nullptr) {
    return "cannot write";
  }
  return "invalid input";
}

/// The command line's one catch for bad input: prints "<program>: <kind>: <what()>" to
/// stderr and returns kExitInvalidInput. cubeplan-cli and `cubeplan --headless` share it.
inline int reportError(const char* program, const Error& e) {
  std::fprintf(stderr, "%s: %s: %s\n", program, errorKind(e), e.what());
  return kExitInvalidInput;
}

}  // namespace cubeplan::app
