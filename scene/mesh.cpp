#include "scene/mesh.hpp"

#include "scene/atomic_file.hpp"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <algorithm>
#include <array>
#include <assimp/Importer.hpp>
#include <atomic>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <random>
#include <sstream>
#include <string_view>
#include <thread>
#include <unordered_map>

#include "planner/errors.hpp"

namespace cubeplan::scene {

namespace {

using Eigen::Vector3d;
using Eigen::Vector3i;
using planner::InvalidInput;

std::string show(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

// Hash of a position by its bit pattern (−0 is normalised to +0 before hashing).
struct PositionKey {
  std::array<std::uint64_t, 3> bits;
  bool operator==(const PositionKey&) const = default;
};
struct PositionKeyHash {
  std::size_t operator()(const PositionKey& k) const noexcept {
    std::uint64_t h = 0x9e3779b97f4a7c15ULL;
    for (std::uint64_t b : k.bits) {
      h ^= b + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    }
    return static_cast<std::size_t>(h);
  }
};
PositionKey keyOf(const Vector3d& p) {
  return {std::bit_cast<std::uint64_t>(p.x() + 0.0), std::bit_cast<std::uint64_t>(p.y() + 0.0),
          std::bit_cast<std::uint64_t>(p.z() + 0.0)};
}

bool isDegenerate(const TriangleMesh& m, const Vector3i& t) {
  if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
    return true;
  }
  const Vector3d& a = m.vertices[static_cast<std::size_t>(t[0])];
  const Vector3d& b = m.vertices[static_cast<std::size_t>(t[1])];
  const Vector3d& c = m.vertices[static_cast<std::size_t>(t[2])];
  const double longest2 =
      std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
  return (b - a).cross(c - a).norm() <= 1e-12 * longest2;
}

void checkIndices(const TriangleMesh& mesh) {
  const auto n = static_cast<long long>(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const int idx = mesh.triangles[i][k];
      if (idx < 0 || idx >= n) {
        throw InvalidInput(
            "mesh.triangles[" + std::to_string(i) + "]",
            "vertex index " + std::to_string(idx) + " out of range [0, " + std::to_string(n) + ")");
      }
    }
  }
}

// Little-endian encoders for the STL writer.
void putU32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) {
    out.push_back(static_cast<char>((v >> (8 * i)) & 0xffU));
  }
}
void putF32(std::string& out, double v) {
  putU32(out, std::bit_cast<std::uint32_t>(static_cast<float>(v)));
}

}  // namespace

MeshTopology analyzeTopology(const TriangleMesh& mesh) {
  checkIndices(mesh);
  std::vector<std::uint64_t> edges;
  edges.reserve(3 * mesh.triangles.size());
  for (const Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      auto a = static_cast<std::uint64_t>(t[k]);
      auto b = static_cast<std::uint64_t>(t[(k + 1) % 3]);
      if (a > b) {
        std::swap(a, b);
      }
      edges.push_back((a << 32) | b);
    }
  }
  std::sort(edges.begin(), edges.end());
  MeshTopology topo;
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) {
      ++j;
    }
    const std::size_t uses = j - i;
    if (uses == 1) {
      ++topo.boundaryEdges;
    } else if (uses > 2) {
      ++topo.nonManifoldEdges;
    }
    i = j;
  }
  return topo;
}

namespace {

constexpr unsigned kImportFlags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                  aiProcess_PreTransformVertices | aiProcess_ValidateDataStructure;

/// The second half of an import: `scene` was read with aiProcess_ValidateDataStructure
/// only. Each mesh's primitive types are recomputed from its faces, then the other steps
/// run. assimp's triangulation asserts (abort(), in Debian's build) when a mesh says it
/// holds polygons and none of its faces has more than three corners, which its PLY
/// importer can report for a malformed face list (found by fuzz_mesh:
/// tests/data/fuzz/ply-polygon-flag.ply); the validation step checks each face against
/// the flags but not the flags against the faces.
const aiScene* postProcess(Assimp::Importer& importer, const aiScene* scene) {
  if (scene == nullptr) {
    return nullptr;
  }
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    aiMesh* mesh = scene->mMeshes[m];
    unsigned types = 0;
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const unsigned n = mesh->mFaces[f].mNumIndices;
      types |= n == 1   ? aiPrimitiveType_POINT
               : n == 2 ? aiPrimitiveType_LINE
               : n == 3 ? aiPrimitiveType_TRIANGLE
                        : aiPrimitiveType_POLYGON;
    }
    mesh->mPrimitiveTypes = types;
  }
  return importer.ApplyPostProcessing(kImportFlags);
}

void checkScale(const std::string& name, double scale) {
  if (!std::isfinite(scale) || !(scale > 0.0)) {
    throw MeshError(name, "scale must be finite and positive, got " + show(scale));
  }
}

void checkSize(const std::string& name, std::uintmax_t bytes, const MeshLimits& limits) {
  if (bytes > limits.maxBytes) {
    throw MeshError(name, "file is " + std::to_string(bytes) + " bytes; meshes above " +
                              std::to_string(limits.maxBytes) + " bytes are refused");
  }
}

/// A binary glTF (GLB) container whose declared sizes disagree with its bytes: assimp
/// 5.2 allocates what the header declares before reading, so a corrupt length asks for
/// gigabytes. Returns the problem, or empty when the container is consistent (or the
/// bytes are not a GLB).
std::string glbContainerProblem(std::span<const std::uint8_t> b) {
  const auto u32 = [&](std::size_t at) {
    return static_cast<std::uint32_t>(b[at]) | static_cast<std::uint32_t>(b[at + 1]) << 8 |
           static_cast<std::uint32_t>(b[at + 2]) << 16 |
           static_cast<std::uint32_t>(b[at + 3]) << 24;
  };
  if (b.size() < 4 || std::memcmp(b.data(), "glTF", 4) != 0) {
    return {};
  }
  if (b.size() < 12) {
    return "truncated binary glTF header";
  }
  if (u32(8) != b.size()) {
    return "binary glTF header declares " + std::to_string(u32(8)) + " bytes, the file has " +
           std::to_string(b.size());
  }
  for (std::size_t at = 12; at < b.size();) {
    if (b.size() - at < 8) {
      return "truncated binary glTF chunk header at byte " + std::to_string(at);
    }
    const std::uint64_t length = u32(at);
    if (length > b.size() - at - 8) {
      return "binary glTF chunk at byte " + std::to_string(at) + " declares " +
             std::to_string(length) + " bytes, " + std::to_string(b.size() - at - 8) + " remain";
    }
    at += 8 + length;
  }
  return {};
}

/// Whether `b` starts with "ply" in any case: assimp's PLY importer reads nothing else.
bool hasPlyMagic(std::span<const std::uint8_t> b) {
  return b.size() >= 3 && std::tolower(b[0]) == 'p' && std::tolower(b[1]) == 'l' &&
         std::tolower(b[2]) == 'y';
}

/// Whether a line (the text after a line feed) is a PLY header's `end_header` line: the
/// keyword followed by white space or the end.
bool isPlyHeaderEnd(std::string_view line) {
  constexpr std::string_view kEnd = "end_header";
  return line.starts_with(kEnd) &&
         (line.size() == kEnd.size() ||
          std::isspace(static_cast<unsigned char>(line[kEnd.size()])) != 0);
}

constexpr const char* kPlyWithoutEnd = "PLY header has no end_header line";

/// A PLY file whose header has no `end_header` line: assimp 5.2's header parser reads
/// line after line until it finds one and does not stop at the end of the data, so the
/// import never returns (found by fuzz_mesh: tests/data/fuzz/ply-no-end-header.ply).
/// Returns the problem, or empty (also for bytes that are not PLY).
std::string plyHeaderProblem(std::span<const std::uint8_t> b) {
  if (!hasPlyMagic(b)) {
    return {};
  }
  const std::string_view text(reinterpret_cast<const char*>(b.data()), b.size());
  for (std::size_t at = text.find('\n'); at != std::string_view::npos;
       at = text.find('\n', at + 1)) {
    if (isPlyHeaderEnd(text.substr(at + 1))) {
      return {};
    }
  }
  return kPlyWithoutEnd;
}

/// Whether assimp reads `bytes` with its OFF importer: the name ends in ".off" (any case), or
/// the first token is an OFF keyword ([ST][C][N][4][n]OFF).
bool looksLikeOff(std::span<const std::uint8_t> b, const std::string& extension) {
  std::string ext = extension;
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == "off") {
    return true;
  }
  std::size_t at = 0;
  while (at < b.size() && std::isspace(b[at]) != 0) {
    ++at;
  }
  const std::string_view head(reinterpret_cast<const char*>(b.data()) + at,
                              std::min<std::size_t>(b.size() - at, 8));
  const std::size_t off = head.find("OFF");
  return off != std::string_view::npos &&
         head.substr(0, off).find_first_not_of("STCN4n") == std::string_view::npos;
}

/// An OFF file whose header declares more vertices or faces than its bytes can hold, or
/// more faces than limits.maxFaces (or more vertices than three per allowed face): assimp
/// 5.2 allocates the declared counts before it reads a single vertex, so a header with
/// a large count asks for gigabytes. The header is read as assimp's OFF importer reads it
/// (an optional [ST][C][N][4][n]OFF keyword, the dimension after "n", then the vertex,
/// face and edge counts as unsigned decimal numbers, '#' comments skipped). Each vertex
/// and each face is on a line of its own, and a vertex line holds `dimension` numbers,
/// so at least max(2·dimension, 2) bytes per vertex and 2 per face follow the header.
/// Returns the problem, or empty when the counts fit (or the header is not one assimp
/// would read: it then refuses the file itself).
std::string offHeaderProblem(std::span<const std::uint8_t> b, const MeshLimits& limits) {
  const char* car = reinterpret_cast<const char*>(b.data());
  const char* const end = car + b.size();
  const auto isSpace = [](char c) { return c == ' ' || c == '\t'; };
  const auto isLineEnd = [](char c) { return c == '\r' || c == '\n' || c == '\0' || c == '\f'; };
  const auto skipLine = [&] {
    while (car < end && !isLineEnd(*car)) {
      ++car;
    }
    while (car < end && isLineEnd(*car)) {
      ++car;
    }
  };
  const auto nextToken = [&] {
    while (car < end && (isSpace(*car) || isLineEnd(*car))) {
      ++car;
    }
    while (car < end && (*car == '#' || *car == '\n' || *car == '\r')) {
      skipLine();
      while (car < end && (isSpace(*car) || isLineEnd(*car))) {
        ++car;
      }
    }
  };
  // assimp's strtoul10: decimal digits into an unsigned int (wrapping as it does).
  const auto number = [&] {
    std::uint32_t v = 0;
    while (car < end && *car >= '0' && *car <= '9') {
      v = v * 10U + static_cast<std::uint32_t>(*car - '0');
      ++car;
    }
    return v;
  };
  nextToken();
  const auto keyword = [&](const char* word) {
    const std::size_t n = std::strlen(word);
    if (static_cast<std::size_t>(end - car) > n && std::memcmp(car, word, n) == 0) {
      car += n;
      return true;
    }
    return false;
  };
  (void)keyword("ST");
  (void)keyword("C");
  (void)keyword("N");
  bool homogeneous = keyword("4");
  const bool hasDimension = keyword("n");
  std::uint64_t dimension = 3;
  if (static_cast<std::size_t>(end - car) > 3 && std::memcmp(car, "OFF", 3) == 0) {
    car += 3;
    nextToken();
  } else {
    homogeneous = false;
    nextToken();
    if (car >= end - 1 || *car < '0' || *car > '9') {
      return {};  // assimp: "OFF: Header is invalid"
    }
  }
  if (hasDimension) {
    dimension = number();
    nextToken();
  }
  if (dimension > 3) {
    return {};  // assimp refuses more than 3 coordinates
  }
  nextToken();
  const std::uint64_t vertices = number();
  nextToken();
  const std::uint64_t faces = number();
  nextToken();
  (void)number();  // edges
  nextToken();
  if (vertices == 0 || faces == 0) {
    return {};  // assimp refuses these itself
  }
  const std::string counts = "OFF header declares " + std::to_string(vertices) + " vertices and " +
                             std::to_string(faces) + " faces";
  if (faces > limits.maxFaces) {
    return counts + "; meshes above " + std::to_string(limits.maxFaces) + " faces are refused";
  }
  if (vertices > 3 * limits.maxFaces) {
    return counts + "; more than three vertices per face of the " +
           std::to_string(limits.maxFaces) + "-face bound are refused";
  }
  const std::uint64_t perVertex =
      std::max<std::uint64_t>(2 * (dimension + (homogeneous ? 1 : 0)), 2);
  const std::uint64_t needed = perVertex * vertices + 2 * faces - 1;
  const auto remain = static_cast<std::uint64_t>(end - car);
  if (needed > remain) {
    return counts + ", which need at least " + std::to_string(needed) + " bytes; " +
           std::to_string(remain) + " follow the header";
  }
  return {};
}

/// What importMesh() and importMeshFromMemory() share once assimp has read the scene.
MeshImport convertScene(const aiScene* scene, const Assimp::Importer& importer,
                        const std::string& path, double scale, const MeshLimits& limits) {
  if (scene == nullptr) {
    throw MeshError(path, std::string("cannot read mesh: ") + importer.GetErrorString());
  }
  if ((scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0U) {
    throw MeshError(path, "cannot read mesh: assimp reports an incomplete scene");
  }
  std::uint64_t faces = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    faces += scene->mMeshes[m]->mNumFaces;
  }
  if (faces > limits.maxFaces) {
    throw MeshError(path, std::to_string(faces) + " faces; meshes above " +
                              std::to_string(limits.maxFaces) + " faces are refused");
  }

  // Merge all meshes, welding bit-identical positions across them.
  MeshImport out;
  TriangleMesh& mesh = out.mesh;
  std::unordered_map<PositionKey, int, PositionKeyHash> index;
  long long ignoredPrimitives = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* am = scene->mMeshes[m];
    std::vector<int> remap(am->mNumVertices);
    for (unsigned v = 0; v < am->mNumVertices; ++v) {
      const aiVector3D& p = am->mVertices[v];
      const Vector3d q =
          Vector3d(static_cast<double>(p.x), static_cast<double>(p.y), static_cast<double>(p.z)) *
          scale;
      if (!q.allFinite()) {
        std::ostringstream s;
        s.precision(9);
        s << "non-finite vertex coordinate (" << p.x << ", " << p.y << ", " << p.z << ")";
        if (scale != 1.0) {
          s << " after scaling by " << scale;
        }
        throw MeshError(path, s.str());
      }
      auto [it, inserted] = index.try_emplace(keyOf(q), static_cast<int>(mesh.vertices.size()));
      if (inserted) {
        mesh.vertices.push_back(q);
      }
      remap[v] = it->second;
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) {
        ++ignoredPrimitives;
        continue;
      }
      mesh.triangles.emplace_back(remap[face.mIndices[0]], remap[face.mIndices[1]],
                                  remap[face.mIndices[2]]);
    }
  }
  if (mesh.triangles.empty()) {
    throw MeshError(path, "no triangles in file");
  }

  // Drop degenerate triangles, then unreferenced vertices.
  const std::size_t before = mesh.triangles.size();
  std::erase_if(mesh.triangles, [&](const Vector3i& t) { return isDegenerate(mesh, t); });
  out.degenerateTrianglesRemoved = static_cast<int>(before - mesh.triangles.size());
  if (mesh.triangles.empty()) {
    throw MeshError(path, "all " + std::to_string(before) + " triangles are degenerate");
  }
  std::vector<int> newIndex(mesh.vertices.size(), -1);
  std::vector<Vector3d> kept;
  kept.reserve(mesh.vertices.size());
  for (Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      int& ni = newIndex[static_cast<std::size_t>(t[k])];
      if (ni < 0) {
        ni = static_cast<int>(kept.size());
        kept.push_back(mesh.vertices[static_cast<std::size_t>(t[k])]);
      }
      t[k] = ni;
    }
  }
  mesh.vertices = std::move(kept);

  for (const Vector3d& v : mesh.vertices) {
    out.bounds.extend(v);
  }
  const MeshTopology topo = analyzeTopology(mesh);
  out.boundaryEdges = topo.boundaryEdges;
  out.nonManifoldEdges = topo.nonManifoldEdges;

  if (ignoredPrimitives > 0) {
    out.warnings.push_back("ignored " + std::to_string(ignoredPrimitives) +
                           " point/line primitives");
  }
  if (out.degenerateTrianglesRemoved > 0) {
    out.warnings.push_back("removed " + std::to_string(out.degenerateTrianglesRemoved) +
                           " degenerate (zero-area) triangles");
  }
  if (topo.boundaryEdges > 0) {
    out.warnings.push_back("mesh is open (not watertight): " + std::to_string(topo.boundaryEdges) +
                           " boundary edges");
  }
  if (topo.nonManifoldEdges > 0) {
    out.warnings.push_back("mesh is not manifold: " + std::to_string(topo.nonManifoldEdges) +
                           " edges shared by more than two triangles");
  }
  return out;
}

}  // namespace

MeshImport importMesh(const std::string& path, double scale, const MeshLimits& limits) {
  checkScale(path, scale);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw MeshError(path, "file not found");
  }
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw MeshError(path, "not a regular file");
  }
  const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
  if (ec) {
    throw MeshError(path, "cannot read the file's size: " + ec.message());
  }
  checkSize(path, bytes, limits);
  {
    std::ifstream in(path, std::ios::binary);
    std::array<char, 4> magic{};
    if (in.read(magic.data(), 4) && std::memcmp(magic.data(), "glTF", 4) == 0) {
      const std::vector<std::uint8_t> all((std::istreambuf_iterator<char>(in.seekg(0))),
                                          std::istreambuf_iterator<char>());
      if (const std::string problem = glbContainerProblem(all); !problem.empty()) {
        throw MeshError(path, "cannot read mesh: " + problem);
      }
    }
  }
  {
    // OFF: the header's counts against the file's bytes (see offHeaderProblem).
    std::ifstream in(path, std::ios::binary);
    std::array<char, 16> head{};
    in.read(head.data(), head.size());
    const auto got = static_cast<std::size_t>(in.gcount());
    const std::string ext = std::filesystem::path(path).extension().string();
    if (looksLikeOff(std::span(reinterpret_cast<const std::uint8_t*>(head.data()), got),
                     ext.empty() ? ext : ext.substr(1))) {
      in.clear();
      const std::vector<std::uint8_t> all((std::istreambuf_iterator<char>(in.seekg(0))),
                                          std::istreambuf_iterator<char>());
      if (const std::string problem = offHeaderProblem(all, limits); !problem.empty()) {
        throw MeshError(path, "cannot read mesh: " + problem);
      }
    }
    // PLY: the header must end (see plyHeaderProblem); read lines up to its end_header.
    if (hasPlyMagic(std::span(reinterpret_cast<const std::uint8_t*>(head.data()), got))) {
      in.clear();
      in.seekg(0);
      bool ended = false;
      for (std::string line; !ended && std::getline(in, line);) {
        ended = isPlyHeaderEnd(line);
      }
      if (!ended) {
        throw MeshError(path, std::string("cannot read mesh: ") + kPlyWithoutEnd);
      }
    }
  }
  Assimp::Importer importer;
  const aiScene* scene =
      postProcess(importer, importer.ReadFile(path, aiProcess_ValidateDataStructure));
  return convertScene(scene, importer, path, scale, limits);
}

MeshImport importMeshFromMemory(std::span<const std::uint8_t> bytes, const std::string& formatHint,
                                const std::string& name, double scale, const MeshLimits& limits) {
  checkScale(name, scale);
  checkSize(name, bytes.size(), limits);
  if (bytes.empty()) {
    throw MeshError(name, "cannot read mesh: no data");
  }
  if (const std::string problem = glbContainerProblem(bytes); !problem.empty()) {
    throw MeshError(name, "cannot read mesh: " + problem);
  }
  if (looksLikeOff(bytes, formatHint)) {
    if (const std::string problem = offHeaderProblem(bytes, limits); !problem.empty()) {
      throw MeshError(name, "cannot read mesh: " + problem);
    }
  }
  if (const std::string problem = plyHeaderProblem(bytes); !problem.empty()) {
    throw MeshError(name, "cannot read mesh: " + problem);
  }
  Assimp::Importer importer;
  const aiScene* scene = postProcess(
      importer, importer.ReadFileFromMemory(bytes.data(), bytes.size(),
                                            aiProcess_ValidateDataStructure, formatHint.c_str()));
  return convertScene(scene, importer, name, scale, limits);
}

TriangleMesh makeBoxMesh(const Eigen::Vector3d& size) {
  planner::requirePositive(size.x(), "size.x");
  planner::requirePositive(size.y(), "size.y");
  planner::requirePositive(size.z(), "size.z");
  const Vector3d h = 0.5 * size;
  TriangleMesh m;
  // Vertex i has coordinate signs from its bits: bit 0 → x, bit 1 → y, bit 2 → z.
  for (int i = 0; i < 8; ++i) {
    m.vertices.emplace_back((i & 1) != 0 ? h.x() : -h.x(), (i & 2) != 0 ? h.y() : -h.y(),
                            (i & 4) != 0 ? h.z() : -h.z());
  }
  m.triangles = {
      {0, 2, 1}, {1, 2, 3},  // z = −h
      {4, 5, 6}, {5, 7, 6},  // z = +h
      {0, 1, 4}, {1, 5, 4},  // y = −h
      {2, 6, 3}, {3, 6, 7},  // y = +h
      {0, 4, 2}, {2, 4, 6},  // x = −h
      {1, 3, 5}, {3, 7, 5},  // x = +h
  };
  return m;
}

void writeBinaryStl(const TriangleMesh& mesh, const std::string& path) {
  checkIndices(mesh);
  if (mesh.triangles.size() > std::numeric_limits<std::uint32_t>::max()) {
    throw InvalidInput("mesh.triangles", "too many triangles for binary STL");
  }
  const double floatMax = static_cast<double>(std::numeric_limits<float>::max());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (!mesh.vertices[i].allFinite() || mesh.vertices[i].cwiseAbs().maxCoeff() > floatMax) {
      throw InvalidInput("mesh.vertices[" + std::to_string(i) + "]",
                         "coordinate not finite or outside single precision range");
    }
  }

  std::string data;
  data.reserve(84 + 50 * mesh.triangles.size());
  std::string header = "CubePlan binary STL";
  header.resize(80, ' ');
  data += header;
  putU32(data, static_cast<std::uint32_t>(mesh.triangles.size()));
  for (const Vector3i& t : mesh.triangles) {
    const Vector3d& a = mesh.vertices[static_cast<std::size_t>(t[0])];
    const Vector3d& b = mesh.vertices[static_cast<std::size_t>(t[1])];
    const Vector3d& c = mesh.vertices[static_cast<std::size_t>(t[2])];
    Vector3d n = (b - a).cross(c - a);
    const double len = n.norm();
    n = len > 0.0 ? Vector3d(n / len) : Vector3d::Zero();
    for (const Vector3d* p : std::initializer_list<const Vector3d*>{&n, &a, &b, &c}) {
      putF32(data, p->x());
      putF32(data, p->y());
      putF32(data, p->z());
    }
    data.push_back('\0');  // attribute byte count
    data.push_back('\0');
  }

  try {
    writeFileAtomically(path, std::string_view(data.data(), data.size()));
  } catch (const FileWriteError& e) {
    throw MeshError(path, e.problem());
  }
}

}  // namespace cubeplan::scene
