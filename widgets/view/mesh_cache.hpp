#pragma once

#include <QString>
#include <cstdint>
#include <list>
#include <memory>
#include <string>
#include <vector>

#include "widgets/view/geometry.hpp"

namespace cubeplan::widgets {

/// The view's obstacle meshes, ready to draw, keyed by (resolved path, scale, file size,
/// modification time): setting a scenario again does not load a mesh file that has not
/// changed. Keeps the most recently used `capacity` meshes, and the failures of file
/// versions (so an edit does not read a broken file again; the file fixed on disk has
/// another version and is read again). It does not read files: the view fills it from
/// MeshLoader's results (widgets/view/mesh_loader.hpp).
class MeshCache {
 public:
  explicit MeshCache(std::size_t capacity = 16) : capacity_(capacity) {}

  struct Entry {
    std::shared_ptr<const MeshData> mesh;  ///< null: the load failed (see error)
    std::vector<std::string> warnings;     ///< the importer's notes, e.g. an open mesh
    QString error;                         ///< the failure's message naming the file
  };
  /// Which version of which file at which scale (the file's size and time now).
  struct Key {
    std::string path;
    double scale = 1.0;
    std::uintmax_t fileSize = 0;
    std::int64_t modified = 0;
    bool operator==(const Key&) const = default;
  };
  static Key keyOf(const std::string& path, double scale);

  /// The entry of `key` (made most recently used), or null when it has not been loaded.
  const Entry* find(const Key& key);
  void put(const Key& key, Entry entry);

  std::size_t size() const { return entries_.size(); }
  /// How many loads have been put (successes and failures), for the tests.
  int importCount() const { return imports_; }
  void clear() { entries_.clear(); }

 private:
  std::size_t capacity_;
  std::list<std::pair<Key, Entry>> entries_;  // most recently used first
  int imports_ = 0;
};

}  // namespace cubeplan::widgets
