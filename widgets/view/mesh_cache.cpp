#include "widgets/view/mesh_cache.hpp"

#include <filesystem>
#include <memory>
#include <system_error>

#include "scene/mesh_repository.hpp"

namespace cubeplan::widgets {

const MeshCache::Entry& MeshCache::get(const std::string& path, double scale) {
  Key key{path, scale, 0, 0};
  std::error_code ec;
  const std::filesystem::path p(path);
  key.fileSize = std::filesystem::file_size(p, ec);
  if (ec) {
    key.fileSize = 0;
  }
  const auto written = std::filesystem::last_write_time(p, ec);
  key.modified = ec ? 0 : static_cast<std::int64_t>(written.time_since_epoch().count());

  for (auto it = entries_.begin(); it != entries_.end(); ++it) {
    if (it->first == key) {
      entries_.splice(entries_.begin(), entries_, it);
      return entries_.front().second;
    }
  }
  ++imports_;
  // Throws MeshError.
  const std::shared_ptr<const scene::MeshImport> imported =
      scene::MeshRepository::global().get(path, scale);
  Entry entry;
  entry.mesh = makeMesh(imported->mesh);
  entry.warnings = imported->warnings;
  entries_.emplace_front(std::move(key), std::move(entry));
  while (entries_.size() > capacity_) {
    entries_.pop_back();
  }
  return entries_.front().second;
}

}  // namespace cubeplan::widgets
