#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

#include "planner/errors.hpp"

namespace cubeplan::scene {

/// A file could not be written; the message starts with the target path. The previous
/// content of the target, if any, is untouched.
class FileWriteError : public Error {
 public:
  FileWriteError(const std::string& path, const std::string& problem) : Error(path, "", problem) {}
  const std::string& path() const noexcept { return file(); }
};

/// Writes `contents` to `path` atomically: a temporary file in the same directory is
/// written, flushed to disk and renamed over the target (keeping the target's
/// permissions), then the directory is synced. On any error the temporary file is
/// removed and FileWriteError is thrown: readers see the old file or the new one, never
/// a partial one.
void writeFileAtomically(const std::string& path, std::string_view contents);

}  // namespace cubeplan::scene
