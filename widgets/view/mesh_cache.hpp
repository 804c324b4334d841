#pragma once

#include <cstdint>
#include <list>
#include <memory>
#include <string>
#include <vector>

#include "widgets/view/geometry.hpp"

namespace cubeplan::widgets {

/// Imported obstacle meshes, ready to draw, keyed by (resolved path, scale, file size,
/// modification time): setting a scenario again does not re-import a mesh file that has
/// not changed. Keeps the most recently used `capacity` meshes.
class MeshCache {
 public:
  explicit MeshCache(std::size_t capacity = 16) : capacity_(capacity) {}

  struct Entry {
    std::shared_ptr<const MeshData> mesh;
    std::vector<std::string> warnings;  ///< the importer's notes, e.g. an open mesh
  };

  /// The mesh of `path` at `scale`, from scene::MeshRepository::global() on first use.
  /// Throws scene::MeshError (missing, unreadable or unusable file); failures are not
  /// cached, so a file fixed on disk is read again on the next call.
  const Entry& get(const std::string& path, double scale);

  std::size_t size() const { return entries_.size(); }
  /// How many times a file has been imported (cache misses that succeeded or failed).
  int importCount() const { return imports_; }
  void clear() { entries_.clear(); }

 private:
  struct Key {
    std::string path;
    double scale = 1.0;
    std::uintmax_t fileSize = 0;
    std::int64_t modified = 0;
    bool operator==(const Key&) const = default;
  };
  std::size_t capacity_;
  std::list<std::pair<Key, Entry>> entries_;  // most recently used first
  int imports_ = 0;
};

}  // namespace cubeplan::widgets
