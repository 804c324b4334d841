#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "scene/scenario.hpp"
#include "scene/scenario_detail.hpp"

// The resources directory and the built-in scenarios.

namespace cubeplan::scene {

namespace fs = std::filesystem;
using namespace detail;

namespace {

std::string sourceResources() {
#ifdef CUBEPLAN_SOURCE_RESOURCES
  return CUBEPLAN_SOURCE_RESOURCES;
#else
  // scene/scenario_resources.cpp → <source>/resources
  return (fs::path(__FILE__).parent_path().parent_path() / "resources").lexically_normal().string();
#endif
}

}  // namespace

std::string resourceDirectory() {
  if (const char* env = std::getenv("CUBEPLAN_RESOURCES"); env && *env) {
    return env;
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed =
        (exe.parent_path() / ".." / "share" / "cubeplan" / "resources").lexically_normal();
    if (fs::is_directory(installed / "scenarios", ec)) {
      return installed.string();
    }
  }
  return sourceResources();
}

std::vector<std::string> builtinScenarioNames() {
  const fs::path dir = fs::path(resourceDirectory()) / "scenarios";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw ScenarioError(dir.string(), "",
                        "built-in scenario directory not found (set CUBEPLAN_RESOURCES to the "
                        "resources directory)");
  }
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.path().extension() == ".json" && entry.is_regular_file(ec)) {
      names.push_back(entry.path().stem().string());
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

LoadResult loadBuiltinScenario(const std::string& name) {
  const std::vector<std::string> names = builtinScenarioNames();
  const fs::path file = fs::path(resourceDirectory()) / "scenarios" / (name + ".json");
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string list;
    for (const auto& n : names) {
      list += (list.empty() ? "" : ", ") + n;
    }
    throw ScenarioError(
        file.string(), "",
        "unknown built-in scenario " + jsonQuoted(name) + " (available: " + list + ")");
  }
  return loadScenario(file.string());
}

}  // namespace cubeplan::scene
