#pragma once

// A slow (or failing) importer for the process's mesh repository, for the tests of what
// the desktop application does while a mesh file is being read.

#include <future>
#include <string>

#include "scene/mesh.hpp"
#include "scene/mesh_repository.hpp"

namespace cubeplan::testing {

/// Every import waits until release(), then imports in this process or, with `fail`,
/// refuses the file. The in-process importer comes back with the object's end.
/// Installing an importer empties the repository, so each file is imported anew.
class HeldImporter {
 public:
  explicit HeldImporter(bool fail = false) {
    scene::MeshRepository::global().setImporter(
        [gate = gate_, fail](const std::string& path, double scale) {
          gate.wait();
          if (fail) {
            throw scene::MeshError(path, "the test importer refuses it");
          }
          return scene::importMesh(path, scale);
        });
  }
  ~HeldImporter() {
    release();
    scene::MeshRepository::global().setImporter({});
  }
  HeldImporter(const HeldImporter&) = delete;
  HeldImporter& operator=(const HeldImporter&) = delete;
  void release() {
    if (!released_) {
      released_ = true;
      promise_.set_value();
    }
  }

 private:
  std::promise<void> promise_;
  std::shared_future<void> gate_ = promise_.get_future().share();
  bool released_ = false;
};

}  // namespace cubeplan::testing
