#pragma once

#include <string>
#include <vector>

namespace cubeplan::app {

/// `cubeplan-cli vpe ...` with its arguments (args[0] == "vpe"):
///   vpe --camera FILE --leds FILE --out CSV IMAGE...   estimate the poses, one CSV row per
///                                                     image and vehicle
///   vpe --bench [--frames N] [--seed S]               the acceptance trials on rendered
///                                                     frames
/// Returns the exit code (0 ok, 2 bad command line, 3 invalid input, 4 a bench figure
/// misses its acceptance limit); messages go to stdout and stderr.
int runVpeCommand(const std::vector<std::string>& args);

}  // namespace cubeplan::app
