#pragma once

// Helpers shared by the scenario reader (scenario_read.cpp), writer (scenario_write.cpp),
// resource lookup (scenario_resources.cpp) and scenario.cpp. Internal to scene/: not
// installed, not included outside these files.

#include <cstddef>
#include <filesystem>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "planner/errors.hpp"
#include "scene/scenario.hpp"

namespace cubeplan::scene::detail {

namespace fs = std::filesystem;

/// A number as messages quote it: shortest text that reads back as the same double.
inline std::string show(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

inline constexpr double kDegree = std::numbers::pi / 180.0;

/// "path.key" (just "key" at the top level).
std::string join(const std::string& path, const std::string& key);
/// "path[i]".
std::string index(const std::string& path, std::size_t i);
/// s as a JSON string literal, cut to about 60 characters.
std::string jsonQuoted(const std::string& s);
/// p, resolved against base when relative, absolute and lexically normal.
fs::path resolvePath(const fs::path& base, const std::string& p);

/// What a reader needs to report: the file, the directory relative paths start at, and
/// where warnings go.
struct Context {
  std::string file;
  fs::path base;
  std::vector<std::string>& warnings;
};

/// Throws ScenarioError(c.file, path, problem).
[[noreturn]] void fail(const Context& c, const std::string& path, const std::string& problem);

/// The scenario field a planner validation error names: its field renamed by `rename`,
/// or else prefixed by "prefix." (as is with an empty prefix).
std::string fieldOf(const planner::InvalidInput& e, const std::string& prefix,
                    const std::map<std::string, std::string>& rename = {});

/// Rethrows a planner validation error with the file and fieldOf(e, prefix, rename).
[[noreturn]] void rethrow(const Context& c, const planner::InvalidInput& e,
                          const std::string& prefix,
                          const std::map<std::string, std::string>& rename = {});

}  // namespace cubeplan::scene::detail
