#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "planner/errors.hpp"

/// Triangle meshes for obstacles: import through assimp, generation, binary STL export.
namespace cubeplan::scene {

/// Indexed triangle mesh. Units are metres once it has left importMesh().
/// Triangles index `vertices`; a counter-clockwise triangle (seen from outside) has its
/// normal pointing out of a closed mesh.
struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;
};

/// Thrown when a mesh file cannot be read or written or does not describe a usable
/// mesh. `what()` starts with the file path: "<path>: <problem>".
class MeshError : public Error {
 public:
  MeshError(const std::string& path, const std::string& problem) : Error(path, "", problem) {}
  const std::string& path() const noexcept { return file(); }
};

/// Edge statistics of a triangle mesh (edges are unordered vertex-index pairs).
struct MeshTopology {
  int boundaryEdges = 0;     ///< edges used by exactly one triangle (the mesh is open)
  int nonManifoldEdges = 0;  ///< edges used by three or more triangles
  /// Closed (watertight): every edge is shared by at least two triangles.
  bool closed() const { return boundaryEdges == 0; }
};

/// Counts boundary and non-manifold edges. Throws planner::InvalidInput when a triangle
/// indexes a vertex that does not exist.
MeshTopology analyzeTopology(const TriangleMesh& mesh);

/// Result of importMesh(): the cleaned mesh plus what was found on the way.
struct MeshImport {
  TriangleMesh mesh;
  /// Human-readable notes on accepted defects, e.g.
  /// "mesh is open (not watertight): 9 boundary edges". Empty for a clean mesh.
  std::vector<std::string> warnings;
  int boundaryEdges = 0;
  int nonManifoldEdges = 0;
  int degenerateTrianglesRemoved = 0;
  Eigen::AlignedBox3d bounds;  ///< of the scaled vertices, m
};

/// Bounds on what importMesh() accepts, so that a hostile or mistaken file cannot exhaust
/// the machine. The defaults: 512 MiB of file (an 8-million-facet binary STL is 400 MiB)
/// and 10 million faces (collision checks against more are too slow to plan with).
struct MeshLimits {
  std::uintmax_t maxBytes = 512ull * 1024 * 1024;
  std::uint64_t maxFaces = 10'000'000;
};

/// Reads any format assimp 5.2 understands (tested: OBJ, STL ASCII/binary, OFF, 3DS,
/// PLY, glTF 2.0 .gltf/.glb) and returns one welded triangle mesh:
/// - post-processing aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
///   aiProcess_PreTransformVertices | aiProcess_ValidateDataStructure, so node
///   transforms are applied and polygons become triangles;
/// - all meshes of the scene are merged, points and lines are dropped (with a warning);
/// - coordinates are multiplied by `scale` (e.g. 1000 for a model in km);
/// - vertices with bit-identical positions are welded (assimp keeps copies that differ in
///   normal or UV, e.g. one per STL facet), unreferenced vertices are removed;
/// - degenerate triangles (a repeated vertex, or ‖(b−a)×(c−a)‖ ≤ 1e-12·(longest edge)²,
///   i.e. collinear to double precision) are removed and counted;
/// - open and non-manifold edges are counted and reported as warnings; such meshes are
///   accepted (CollisionWorld treats an open mesh as a surface without inside).
/// Throws MeshError (message "<path>: …") for: a missing file, a file assimp cannot read
/// (assimp's error string is included), no triangles, only degenerate triangles,
/// non-finite coordinates (also after scaling), `scale` not finite and > 0, and a file
/// above limits.maxBytes or with more than limits.maxFaces faces.
MeshImport importMesh(const std::string& path, double scale = 1.0, const MeshLimits& limits = {});

/// The same from bytes in memory (a single-file format; `formatHint` is the extension
/// without the dot, e.g. "stl", "obj", "glb"), converted by the same code as importMesh().
/// Messages start with `name`.
MeshImport importMeshFromMemory(std::span<const std::uint8_t> bytes, const std::string& formatHint,
                                const std::string& name, double scale = 1.0,
                                const MeshLimits& limits = {});

/// Axis-aligned box centred at the origin with full extents `size` (all > 0, finite):
/// 8 vertices, 12 outward-facing triangles. Throws planner::InvalidInput otherwise.
TriangleMesh makeBoxMesh(const Eigen::Vector3d& size);

/// Writes `mesh` as little-endian binary STL (single precision, facet normals computed
/// from the vertices). The file is written to a temporary file in the same directory and
/// renamed over `path`, so readers see either the old file or the complete new one.
/// Throws MeshError on I/O failure (the temporary file is removed) and
/// planner::InvalidInput for an invalid mesh (bad index, non-finite or float-overflowing
/// coordinate, more than 2³²−1 triangles).
void writeBinaryStl(const TriangleMesh& mesh, const std::string& path);

}  // namespace cubeplan::scene
