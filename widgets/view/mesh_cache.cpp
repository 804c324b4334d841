#include "widgets/view/mesh_cache.hpp"

#include <filesystem>
#include <system_error>

namespace cubeplan::widgets {

MeshCache::Key MeshCache::keyOf(const std::string& path, double scale) {
  Key key{path, scale, 0, 0};
  std::error_code ec;
  const std::filesystem::path p(path);
  key.fileSize = std::filesystem::file_size(p, ec);
  if (ec) {
    key.fileSize = 0;
  }
  const auto written = std::filesystem::last_write_time(p, ec);
  key.modified = ec ? 0 : static_cast<std::int64_t>(written.time_since_epoch().count());
  return key;
}

const MeshCache::Entry* MeshCache::find(const Key& key) {
  for (auto it = entries_.begin(); it != entries_.end(); ++it) {
    if (it->first == key) {
      entries_.splice(entries_.begin(), entries_, it);
      return &entries_.front().second;
    }
  }
  return nullptr;
}

void MeshCache::put(const Key& key, Entry entry) {
  ++imports_;
  for (auto it = entries_.begin(); it != entries_.end(); ++it) {
    if (it->first == key) {
      entries_.erase(it);
      break;
    }
  }
  entries_.emplace_front(key, std::move(entry));
  while (entries_.size() > capacity_) {
    entries_.pop_back();
  }
}

}  // namespace cubeplan::widgets
