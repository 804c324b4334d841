// libFuzzer target: a scenario file as the CLI and the GUI read it (parse and validate),
// then what `plan` does before planning: the planning problem and the start/goal check.
//
// Expected rejections are ScenarioError and planner::InvalidInput, each naming what is
// wrong; anything else escaping (another exception, a crash, a sanitizer report) is a
// bug. A scenario that parses must also survive its own round trip: toJson() parses
// again to the same scene.
#include <cstddef>
#include <cstdint>
#include <string>

#include "planner/errors.hpp"
#include "scene/problem.hpp"
#include "scene/scenario.hpp"

using namespace cubeplan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  scene::LoadResult loaded;
  try {
    // Relative mesh paths resolve in a directory that does not exist: the fuzzer reads no
    // file by a relative name.
    loaded = scene::parseScenario(text, "fuzz.json", "/nonexistent/cubeplan-fuzz");
  } catch (const scene::ScenarioError&) {
    return 0;
  } catch (const planner::InvalidInput&) {
    return 0;
  }
  const scene::LoadResult again = scene::parseScenario(scene::toJson(loaded.scenario), "fuzz.json",
                                                       "/nonexistent/cubeplan-fuzz");
  if (!scene::sameScene(loaded.scenario, again.scenario)) {
    __builtin_trap();
  }
  try {
    const scene::ScenarioProblem sp = scene::makePlanningProblem(loaded.scenario);
    (void)scene::startGoalProblems(loaded.scenario, sp);
  } catch (const scene::ScenarioError&) {
  } catch (const planner::InvalidInput&) {
  }
  return 0;
}
