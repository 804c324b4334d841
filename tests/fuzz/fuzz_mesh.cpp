// libFuzzer target: mesh import from memory through the same conversion as files
// (scene::importMeshFromMemory), in each format the product documents. Byte 0 picks the
// format; the rest is the file.
//
// Expected rejections are MeshError (naming the input); anything else is a bug, in our
// code or in assimp.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "planner/errors.hpp"
#include "scene/mesh.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static constexpr std::array<const char*, 7> kFormats = {"stl", "obj",  "off", "ply",
                                                          "3ds", "gltf", "glb"};
  if (size < 1) {
    return 0;
  }
  const char* format = kFormats[data[0] % kFormats.size()];
  try {
    const cubeplan::scene::MeshImport m =
        cubeplan::scene::importMeshFromMemory(std::span(data + 1, size - 1), format, "fuzz");
    // What the import promises: triangles index existing vertices, all finite, none empty.
    if (m.mesh.triangles.empty()) {
      __builtin_trap();
    }
    for (const Eigen::Vector3i& t : m.mesh.triangles) {
      for (int k = 0; k < 3; ++k) {
        if (t[k] < 0 || static_cast<std::size_t>(t[k]) >= m.mesh.vertices.size()) {
          __builtin_trap();
        }
      }
    }
    for (const Eigen::Vector3d& v : m.mesh.vertices) {
      if (!v.allFinite()) {
        __builtin_trap();
      }
    }
  } catch (const cubeplan::scene::MeshError&) {
  }
  return 0;
}
