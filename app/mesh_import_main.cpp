// cubeplan-mesh-import: imports one mesh file in a process of its own for the desktop
// application (scene::importMeshInChildProcess), so that an importer crash or hang on a
// bad file ends this process, not the application and the user's scene.
//
//   cubeplan-mesh-import PATH SCALE MAX_BYTES MAX_FACES
//
// Writes scene::serializeMeshImport() to standard output and exits 0, or
// scene::serializeMeshError() and exits 3 for a file importMesh() refuses; 2 for a bad
// command line.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "planner/errors.hpp"
#include "scene/mesh.hpp"
#include "scene/mesh_repository.hpp"

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: cubeplan-mesh-import PATH SCALE MAX_BYTES MAX_FACES\n");
    return 2;
  }
  const std::string path = argv[1];
  std::string out;
  int code = 0;
  try {
    cubeplan::scene::MeshLimits limits;
    limits.maxBytes = std::stoull(argv[3]);
    limits.maxFaces = std::stoull(argv[4]);
    out = cubeplan::scene::serializeMeshImport(
        cubeplan::scene::importMesh(path, std::stod(argv[2]), limits));
  } catch (const cubeplan::scene::MeshError& e) {
    // The problem without the file: the caller's MeshError names it again.
    out = cubeplan::scene::serializeMeshError(e.problem());
    code = 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cubeplan-mesh-import: %s\n", e.what());
    return 2;
  }
  if (std::fwrite(out.data(), 1, out.size(), stdout) != out.size() || std::fflush(stdout) != 0) {
    return 4;
  }
  return code;
}
