#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "planner/errors.hpp"
#include "scene/mesh.hpp"

namespace fs = std::filesystem;
using cubeplan::planner::InvalidInput;
using cubeplan::scene::importMesh;
using cubeplan::scene::MeshError;
using cubeplan::scene::MeshImport;
using cubeplan::scene::TriangleMesh;
using Eigen::Vector3d;

namespace {

const std::string kData = CUBEPLAN_TEST_DATA;
std::string data(const std::string& name) {
  return kData + "/" + name;
}

// Signed volume (divergence theorem): positive for a closed, outward-oriented mesh.
double signedVolume(const TriangleMesh& m) {
  double v = 0.0;
  for (const auto& t : m.triangles) {
    v += m.vertices[static_cast<std::size_t>(t[0])].dot(
        m.vertices[static_cast<std::size_t>(t[1])].cross(
            m.vertices[static_cast<std::size_t>(t[2])]));
  }
  return v / 6.0;
}

void expectMeshErrorWith(const std::string& path, const cubeplan::scene::MeshLimits& limits,
                         const std::string& fragment) {
  try {
    (void)importMesh(path, 1.0, limits);
    ADD_FAILURE() << "no exception for " << path;
  } catch (const MeshError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ": ", 0), 0U) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

bool hasWarningContaining(const MeshImport& r, const std::string& text) {
  for (const auto& w : r.warnings) {
    if (w.find(text) != std::string::npos) {
      return true;
    }
  }
  return false;
}

// Expects importMesh(path) to throw MeshError whose message starts with the path and
// contains `fragment`.
void expectMeshError(const std::string& path, const std::string& fragment, double scale = 1.0) {
  try {
    (void)importMesh(path, scale);
    ADD_FAILURE() << "no exception for " << path;
  } catch (const MeshError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(path + ": ", 0), 0U) << msg;
    EXPECT_NE(msg.find(fragment), std::string::npos) << msg;
    EXPECT_EQ(e.path(), path);
  }
}

// Unit cube [0,1]³ as 8 positions and 12 outward triangles (shared by the writers below).
const float kCubePos[8][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0},
                              {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};
const std::uint16_t kCubeIdx[36] = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                                    2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};

std::string base64(const std::string& in) {
  static const char* tbl = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const auto n = (static_cast<std::uint32_t>(static_cast<unsigned char>(in[i])) << 16) |
                   (static_cast<std::uint32_t>(static_cast<unsigned char>(in[i + 1])) << 8) |
                   static_cast<std::uint32_t>(static_cast<unsigned char>(in[i + 2]));
    out += tbl[(n >> 18) & 63];
    out += tbl[(n >> 12) & 63];
    out += tbl[(n >> 6) & 63];
    out += tbl[n & 63];
  }
  if (i + 1 == in.size()) {
    const auto n = static_cast<std::uint32_t>(static_cast<unsigned char>(in[i])) << 16;
    out += tbl[(n >> 18) & 63];
    out += tbl[(n >> 12) & 63];
    out += "==";
  } else if (i + 2 == in.size()) {
    const auto n = (static_cast<std::uint32_t>(static_cast<unsigned char>(in[i])) << 16) |
                   (static_cast<std::uint32_t>(static_cast<unsigned char>(in[i + 1])) << 8);
    out += tbl[(n >> 18) & 63];
    out += tbl[(n >> 12) & 63];
    out += tbl[(n >> 6) & 63];
    out += '=';
  }
  return out;
}

// glTF buffer: 36 uint16 indices (72 bytes) then 8 float32 VEC3 positions (96 bytes).
std::string cubeBuffer() {
  std::string b(168, '\0');
  std::memcpy(b.data(), kCubeIdx, 72);
  std::memcpy(b.data() + 72, kCubePos, 96);
  return b;
}

// glTF 2.0 JSON; the node translates the cube by (10, 0, 0) to check that node
// transforms are applied.
std::string cubeGltfJson(const std::string& bufferEntry) {
  return R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],)"
         R"("nodes":[{"mesh":0,"translation":[10,0,0]}],)"
         R"("meshes":[{"primitives":[{"attributes":{"POSITION":1},"indices":0,"mode":4}]}],)"
         R"("buffers":[)" +
         bufferEntry +
         R"(],"bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":72,"target":34963},)"
         R"({"buffer":0,"byteOffset":72,"byteLength":96,"target":34962}],)"
         R"("accessors":[{"bufferView":0,"componentType":5123,"count":36,"type":"SCALAR"},)"
         R"({"bufferView":1,"componentType":5126,"count":8,"type":"VEC3",)"
         R"("min":[0,0,0],"max":[1,1,1]}]})";
}

void putU32(std::string& s, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) {
    s.push_back(static_cast<char>((v >> (8 * i)) & 0xffU));
  }
}

void expectUnitCube(const MeshImport& r, const Vector3d& offset) {
  EXPECT_EQ(r.mesh.vertices.size(), 8U);
  EXPECT_EQ(r.mesh.triangles.size(), 12U);
  EXPECT_EQ(r.boundaryEdges, 0);
  EXPECT_EQ(r.nonManifoldEdges, 0);
  EXPECT_EQ(r.degenerateTrianglesRemoved, 0);
  EXPECT_TRUE(r.warnings.empty());
  EXPECT_NEAR(std::abs(signedVolume(r.mesh)), 1.0, 1e-12);
  EXPECT_TRUE(r.bounds.min().isApprox(offset, 1e-12)) << r.bounds.min().transpose();
  EXPECT_TRUE(r.bounds.max().isApprox(offset + Vector3d::Ones(), 1e-12))
      << r.bounds.max().transpose();
}

class MeshFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    dir_ = fs::temp_directory_path() / ("cubeplan_test_mesh_" + std::to_string(rd()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string write(const std::string& name, const std::string& content) {
    const std::string p = (dir_ / name).string();
    std::ofstream f(p, std::ios::binary);
    f << content;
    return p;
  }
  fs::path dir_;
};

}  // namespace

// ---- real files from tests/data ------------------------------------------------------

TEST(ImportMesh, ObjBunnyIsClosedManifold) {
  const MeshImport r = importMesh(data("bunny.obj"));
  EXPECT_EQ(r.mesh.triangles.size(), 3674U);
  EXPECT_EQ(r.mesh.vertices.size(), 1839U);  // Euler: V − E + F = 2 with E = 3F/2
  EXPECT_EQ(r.boundaryEdges, 0);
  EXPECT_EQ(r.nonManifoldEdges, 0);
  EXPECT_TRUE(r.warnings.empty());
  EXPECT_GT(signedVolume(r.mesh), 0.0);
  EXPECT_NEAR(r.bounds.sizes().maxCoeff(), 9.9, 0.1);
}

TEST(ImportMesh, ThreeDsRockWithScale) {
  const MeshImport r1 = importMesh(data("fels.3ds"));
  EXPECT_EQ(r1.mesh.triangles.size(), 768U);
  EXPECT_EQ(r1.boundaryEdges, 0);
  EXPECT_EQ(r1.nonManifoldEdges, 0);
  EXPECT_TRUE(r1.warnings.empty());
  // A model in km imported with scale 1000 comes out in m.
  const MeshImport rk = importMesh(data("fels.3ds"), 1000.0);
  ASSERT_EQ(rk.mesh.vertices.size(), r1.mesh.vertices.size());
  for (std::size_t i = 0; i < r1.mesh.vertices.size(); ++i) {
    EXPECT_TRUE(rk.mesh.vertices[i].isApprox(1000.0 * r1.mesh.vertices[i], 1e-15));
  }
  EXPECT_TRUE(rk.bounds.sizes().isApprox(1000.0 * r1.bounds.sizes(), 1e-12));
}

TEST(ImportMesh, OffGenusTwo) {
  const MeshImport r = importMesh(data("eight.off"));
  EXPECT_EQ(r.mesh.triangles.size(), 634U);
  EXPECT_EQ(r.boundaryEdges, 0);
  EXPECT_EQ(r.nonManifoldEdges, 0);
  const auto V = static_cast<long>(r.mesh.vertices.size());
  const auto F = static_cast<long>(r.mesh.triangles.size());
  EXPECT_EQ(V - 3 * F / 2 + F, -2);  // Euler characteristic 2 − 2g with genus g = 2
}

TEST(ImportMesh, AsciiStlOpenMeshAcceptedWithWarning) {
  const MeshImport r = importMesh(data("sphereWithHole.stl"));
  EXPECT_EQ(r.mesh.triangles.size(), 285U);
  EXPECT_EQ(r.boundaryEdges, 9);
  EXPECT_TRUE(hasWarningContaining(r, "mesh is open (not watertight): 9 boundary edges"));
  // assimp returns 3 copies per facet; the weld leaves one vertex per position.
  EXPECT_EQ(r.mesh.vertices.size(), 146U);
}

TEST(ImportMesh, BinaryStlDegenerateFacetsRemoved) {
  const MeshImport r = importMesh(data("Spider_binary.stl"));
  EXPECT_EQ(r.degenerateTrianglesRemoved, 56);  // facets with a repeated vertex
  EXPECT_EQ(r.mesh.triangles.size(), 1368U - 56U);
  EXPECT_GT(r.boundaryEdges, 0);
  EXPECT_TRUE(hasWarningContaining(r, "removed 56 degenerate"));
  EXPECT_TRUE(hasWarningContaining(r, "mesh is open"));
  for (const auto& t : r.mesh.triangles) {
    EXPECT_TRUE(t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
  }
}

TEST(ImportMesh, TruncatedBinaryStlIsRejected) {
  expectMeshError(data("Spider_binary_truncated.stl"), "cannot read mesh: ");
}

TEST(ImportMesh, MissingFileAndBadScale) {
  expectMeshError(data("no_such_file.obj"), "file not found");
  for (double s : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(),
                   std::numeric_limits<double>::infinity()}) {
    expectMeshError(data("bunny.obj"), "scale", s);
  }
  // Overflow to infinity after scaling is caught as a non-finite coordinate.
  expectMeshError(data("bunny.obj"), "non-finite vertex coordinate", 1e308);
}

TEST(ImportMesh, FromMemoryIsTheSameAsFromTheFile) {
  for (const auto& [file, format] :
       {std::pair{"bunny.obj", "obj"}, std::pair{"fels.3ds", "3ds"}, std::pair{"eight.off", "off"},
        std::pair{"sphereWithHole.stl", "stl"}, std::pair{"Spider_binary.stl", "stl"}}) {
    std::ifstream in(data(file), std::ios::binary);
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                          std::istreambuf_iterator<char>());
    const MeshImport a = importMesh(data(file), 2.0);
    const MeshImport b = cubeplan::scene::importMeshFromMemory(bytes, format, file, 2.0);
    EXPECT_EQ(a.mesh.vertices, b.mesh.vertices) << file;
    EXPECT_EQ(a.mesh.triangles, b.mesh.triangles) << file;
    EXPECT_EQ(a.warnings, b.warnings) << file;
  }
  std::ifstream in(data("Spider_binary_truncated.stl"), std::ios::binary);
  const std::vector<std::uint8_t> cut((std::istreambuf_iterator<char>(in)),
                                      std::istreambuf_iterator<char>());
  try {
    (void)cubeplan::scene::importMeshFromMemory(cut, "stl", "upload.stl");
    ADD_FAILURE() << "truncated STL accepted";
  } catch (const MeshError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("upload.stl: cannot read mesh: ", 0), 0U) << e.what();
  }
}

TEST(ImportMesh, FilesAboveTheLimitsAreRefused) {
  // The shipped limits at a scale a test can reach: the bunny (3674 triangles, 110 kB).
  cubeplan::scene::MeshLimits faces;
  faces.maxFaces = 3000;
  try {
    (void)importMesh(data("bunny.obj"), 1.0, faces);
    ADD_FAILURE() << "accepted";
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find("3674 faces; meshes above 3000 faces are refused"),
              std::string::npos)
        << e.what();
  }
  cubeplan::scene::MeshLimits bytes;
  bytes.maxBytes = 100'000;
  expectMeshErrorWith(data("bunny.obj"), bytes, "bytes; meshes above 100000 bytes are refused");
  const cubeplan::scene::MeshLimits defaults;
  EXPECT_EQ(defaults.maxBytes, 512ull * 1024 * 1024);
  EXPECT_EQ(defaults.maxFaces, 10'000'000u);
  EXPECT_NO_THROW((void)importMesh(data("bunny.obj")));
}

namespace {

std::vector<std::uint8_t> bytesOf(const std::string& text) {
  return {text.begin(), text.end()};
}

// importMeshFromMemory(text, "off") throws a MeshError containing `fragment`.
void expectOffRefused(const std::string& text, const std::string& fragment,
                      const cubeplan::scene::MeshLimits& limits = {}) {
  try {
    (void)cubeplan::scene::importMeshFromMemory(bytesOf(text), "off", "upload.off", 1.0, limits);
    ADD_FAILURE() << "accepted: " << text;
  } catch (const MeshError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("upload.off: cannot read mesh: ", 0), 0U) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

}  // namespace

// Found by fuzz_mesh: an OFF header declaring 175 million faces in a 304-byte file made
// assimp 5.2 allocate 2.8 GB for the faces before reading any. The header's counts are
// checked against the bytes that follow it (and the face bound), from a file and from
// memory.
TEST(ImportMesh, FuzzRegressionOffDeclaredCountsAreChecked) {
  const std::string path = data("fuzz/off-face-count.off");
  expectMeshError(path, "cannot read mesh: OFF header declares 315 vertices and 175000000 faces");
  std::ifstream in(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  expectOffRefused(text, "175000000 faces; meshes above 10000000 faces are refused");
  // Within the face bound, but more than the bytes can hold (each vertex line needs at
  // least 2 bytes per coordinate, each face line 2).
  expectOffRefused("OFF\n3 1000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
                   "OFF header declares 3 vertices and 1000000 faces, which need at least");
  expectOffRefused("OFF\n9000000 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "9000000 vertices");
  // Without the keyword, with comments and a stated dimension, as assimp reads them.
  expectOffRefused("# a comment\n3 4000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "4000000 faces");
  expectOffRefused("nOFF 3\n5000000 1 0\n0 0 0\n", "5000000 vertices");
  // The face bound of the caller's limits applies before assimp reads.
  cubeplan::scene::MeshLimits limits;
  limits.maxFaces = 600;
  expectMeshErrorWith(data("eight.off"), limits, "634 faces; meshes above 600 faces are refused");
  // Files whose counts fit still import, exactly as many as declared, and the last
  // line needs no line end.
  const MeshImport tri = cubeplan::scene::importMeshFromMemory(
      bytesOf("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2"), "off", "upload.off");
  EXPECT_EQ(tri.mesh.triangles.size(), 1U);
  EXPECT_EQ(importMesh(data("eight.off")).mesh.triangles.size(), 634U);
}

// Found by fuzz_mesh: a binary glTF whose chunk declares 0x02ff0204 bytes in a 374-byte
// file made assimp 5.2 allocate 2.8 GB before reading. The container is checked first,
// from a file and from memory.
TEST(ImportMesh, FuzzRegressionGlbDeclaredLengthIsChecked) {
  const std::string path = data("fuzz/glb-chunk-length.glb");
  expectMeshError(path, "cannot read mesh: binary glTF");
  std::ifstream in(path, std::ios::binary);
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                        std::istreambuf_iterator<char>());
  try {
    (void)cubeplan::scene::importMeshFromMemory(bytes, "glb", "upload.glb");
    ADD_FAILURE() << "accepted";
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find("upload.glb: cannot read mesh: binary glTF"),
              std::string::npos)
        << e.what();
  }
}

// Found by fuzz_mesh: a PLY file whose header has no end_header line (garbled into
// "\xefend_header") kept assimp 5.2 reading forever. It is refused before assimp reads,
// from a file and from memory whatever the format hint; a header that ends still imports.
TEST(ImportMesh, FuzzRegressionPlyWithoutEndHeaderIsRefused) {
  const std::string path = data("fuzz/ply-no-end-header.ply");
  expectMeshError(path, "cannot read mesh: PLY header has no end_header line");
  std::ifstream in(path, std::ios::binary);
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                        std::istreambuf_iterator<char>());
  for (const char* hint : {"ply", "stl", "obj"}) {
    try {
      (void)cubeplan::scene::importMeshFromMemory(bytes, hint, "upload.ply");
      ADD_FAILURE() << "accepted with hint " << hint;
    } catch (const MeshError& e) {
      EXPECT_EQ(std::string(e.what()),
                "upload.ply: cannot read mesh: PLY header has no end_header line");
    }
  }
  const std::string cube =
      "PLY\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\n";
  EXPECT_THROW((void)cubeplan::scene::importMeshFromMemory(bytesOf(cube), "ply", "upload.ply"),
               MeshError);
  const MeshImport tri = cubeplan::scene::importMeshFromMemory(
      bytesOf("ply\r\nformat ascii 1.0\r\nelement vertex 3\r\nproperty float x\r\n"
              "property float y\r\nproperty float z\r\nelement face 1\r\n"
              "property list uchar int vertex_indices\r\nend_header\r\n0 0 0\r\n1 0 0\r\n"
              "0 1 0\r\n3 0 1 2\r\n"),
      "ply", "upload.ply");
  EXPECT_EQ(tri.mesh.triangles.size(), 1U);
}

// Found by fuzz_mesh: a malformed ASCII PLY whose mesh assimp 5.2 marks as holding
// polygons while no face has more than three corners; assimp's triangulation then failed
// an assertion and aborted the process. The primitive types are recomputed from the faces
// before triangulation: the file imports or is refused, from a file and from memory.
TEST(ImportMesh, FuzzRegressionPlyPolygonFlagDoesNotAbort) {
  const std::string path = data("fuzz/ply-polygon-flag.ply");
  std::ifstream in(path, std::ios::binary);
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                        std::istreambuf_iterator<char>());
  const auto check = [](const auto& import) {
    try {
      const MeshImport r = import();
      ASSERT_FALSE(r.mesh.triangles.empty());
      for (const Eigen::Vector3i& t : r.mesh.triangles) {
        for (int k = 0; k < 3; ++k) {
          EXPECT_GE(t[k], 0);
          EXPECT_LT(static_cast<std::size_t>(t[k]), r.mesh.vertices.size());
        }
      }
    } catch (const MeshError&) {
      // refused with a message: also what a user may get
    }
  };
  check([&] { return importMesh(path); });
  check([&] { return cubeplan::scene::importMeshFromMemory(bytes, "ply", "upload.ply"); });
}

TEST(ImportMesh, UnknownFormatIsRejected) {
  expectMeshError(data("README.md"), "cannot read mesh: ");
}

// ---- formats and defects written by the test ----------------------------------------

TEST_F(MeshFiles, AsciiPlyCube) {
  std::string ply =
      "ply\nformat ascii 1.0\ncomment unit cube\nelement vertex 8\n"
      "property float x\nproperty float y\nproperty float z\n"
      "element face 6\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& p : kCubePos) {
    ply += std::to_string(p[0]) + " " + std::to_string(p[1]) + " " + std::to_string(p[2]) + "\n";
  }
  // Quads (outward), triangulated by aiProcess_Triangulate.
  ply += "4 0 2 3 1\n4 4 5 7 6\n4 0 1 5 4\n4 2 6 7 3\n4 0 4 6 2\n4 1 3 7 5\n";
  const MeshImport r = importMesh(write("cube.ply", ply));
  expectUnitCube(r, Vector3d::Zero());
  EXPECT_NEAR(signedVolume(r.mesh), 1.0, 1e-12);
}

TEST_F(MeshFiles, GltfEmbeddedBase64Cube) {
  const std::string buf = cubeBuffer();
  const std::string json = cubeGltfJson(R"({"byteLength":168,"uri":"data:application/)"
                                        R"(octet-stream;base64,)" +
                                        base64(buf) + "\"}");
  const MeshImport r = importMesh(write("cube.gltf", json));
  expectUnitCube(r, Vector3d(10, 0, 0));
  EXPECT_NEAR(signedVolume(r.mesh), 1.0, 1e-9);  // outward after the node transform
}

TEST_F(MeshFiles, GlbBinaryCube) {
  std::string json = cubeGltfJson(R"({"byteLength":168})");
  while (json.size() % 4 != 0) {
    json += ' ';
  }
  const std::string bin = cubeBuffer();  // 168 bytes, already a multiple of 4
  std::string glb = "glTF";
  putU32(glb, 2);
  putU32(glb, static_cast<std::uint32_t>(12 + 8 + json.size() + 8 + bin.size()));
  putU32(glb, static_cast<std::uint32_t>(json.size()));
  putU32(glb, 0x4E4F534A);  // "JSON"
  glb += json;
  putU32(glb, static_cast<std::uint32_t>(bin.size()));
  putU32(glb, 0x004E4942);  // "BIN\0"
  glb += bin;
  const MeshImport r = importMesh(write("cube.glb", glb));
  expectUnitCube(r, Vector3d(10, 0, 0));
}

TEST_F(MeshFiles, ObjSeveralObjectsAreMergedAndWelded) {
  // The cube's faces are split between two objects with their own copies of the vertices.
  std::string obj = "o bottom\n";
  for (const auto& p : kCubePos) {
    obj += "v " + std::to_string(p[0]) + " " + std::to_string(p[1]) + " " + std::to_string(p[2]) +
           "\n";
  }
  obj += "f 1 3 4 2\nf 1 2 6 5\nf 1 5 7 3\no top\n";
  for (const auto& p : kCubePos) {
    obj += "v " + std::to_string(p[0]) + " " + std::to_string(p[1]) + " " + std::to_string(p[2]) +
           "\n";
  }
  obj += "f 13 14 16 15\nf 11 15 16 12\nf 10 12 16 14\n";
  const MeshImport r = importMesh(write("two.obj", obj));
  expectUnitCube(r, Vector3d::Zero());
  EXPECT_NEAR(signedVolume(r.mesh), 1.0, 1e-12);
}

TEST_F(MeshFiles, AllDegenerateAndNoTriangles) {
  expectMeshError(write("line.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"),
                  "all 1 triangles are degenerate");
  const std::string pts =
      write("points.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
            "property float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n");
  try {
    (void)importMesh(pts);
    ADD_FAILURE() << "point cloud accepted";
  } catch (const MeshError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(pts + ": ", 0), 0U) << e.what();
  }
  expectMeshError(write("empty.stl", ""), "cannot read mesh: ");
}

TEST_F(MeshFiles, NonFiniteCoordinateIsRejected) {
  expectMeshError(write("inf.obj", "v 0 0 0\nv 1e999 0 0\nv 0 1 0\nf 1 2 3\n"),
                  "non-finite vertex coordinate");
}

// ---- generation and export ----------------------------------------------------------

TEST(MakeBoxMesh, ClosedOutwardBox) {
  const TriangleMesh m = cubeplan::scene::makeBoxMesh(Vector3d(1, 2, 3));
  EXPECT_EQ(m.vertices.size(), 8U);
  EXPECT_EQ(m.triangles.size(), 12U);
  const auto topo = cubeplan::scene::analyzeTopology(m);
  EXPECT_TRUE(topo.closed());
  EXPECT_EQ(topo.nonManifoldEdges, 0);
  EXPECT_NEAR(signedVolume(m), 6.0, 1e-12);
  for (const auto& t : m.triangles) {  // every facet normal points away from the centre
    const Vector3d& a = m.vertices[static_cast<std::size_t>(t[0])];
    const Vector3d n = (m.vertices[static_cast<std::size_t>(t[1])] - a)
                           .cross(m.vertices[static_cast<std::size_t>(t[2])] - a);
    EXPECT_GT(n.dot(a), 0.0);
  }
  EXPECT_THROW((void)cubeplan::scene::makeBoxMesh(Vector3d(1, 0, 1)), InvalidInput);
  EXPECT_THROW((void)cubeplan::scene::makeBoxMesh(Vector3d(1, NAN, 1)), InvalidInput);
}

TEST(AnalyzeTopology, RejectsBadIndex) {
  TriangleMesh m = cubeplan::scene::makeBoxMesh(Vector3d::Ones());
  m.triangles[3][1] = 8;
  EXPECT_THROW((void)cubeplan::scene::analyzeTopology(m), InvalidInput);
}

TEST_F(MeshFiles, BinaryStlRoundTripIsAtomic) {
  const TriangleMesh box = cubeplan::scene::makeBoxMesh(Vector3d(0.5, 1.0, 2.0));
  const std::string p = (dir_ / "box.stl").string();
  write("box.stl", "old content");  // replaced atomically
  cubeplan::scene::writeBinaryStl(box, p);
  EXPECT_EQ(fs::file_size(p), 84U + 50U * 12U);
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_)) {
    ++files;  // no temporary left behind
  }
  EXPECT_EQ(files, 1);
  {
    std::ifstream f(p, std::ios::binary);
    std::string header(5, '\0');
    f.read(header.data(), 5);
    EXPECT_NE(header, "solid");  // would make readers try ASCII STL
  }
  const MeshImport r = importMesh(p);
  EXPECT_EQ(r.mesh.vertices.size(), 8U);
  EXPECT_EQ(r.mesh.triangles.size(), 12U);
  EXPECT_TRUE(r.warnings.empty());
  EXPECT_NEAR(signedVolume(r.mesh), 1.0, 1e-12);
  EXPECT_TRUE(r.bounds.min().isApprox(Vector3d(-0.25, -0.5, -1.0)));
  EXPECT_TRUE(r.bounds.max().isApprox(Vector3d(0.25, 0.5, 1.0)));

  // A real mesh survives the round trip to single precision.
  const MeshImport bunny = importMesh(data("bunny.obj"));
  const std::string pb = (dir_ / "bunny.stl").string();
  cubeplan::scene::writeBinaryStl(bunny.mesh, pb);
  const MeshImport back = importMesh(pb);
  EXPECT_EQ(back.mesh.triangles.size(), bunny.mesh.triangles.size());
  EXPECT_EQ(back.mesh.vertices.size(), bunny.mesh.vertices.size());
  EXPECT_EQ(back.boundaryEdges, 0);
  EXPECT_NEAR(signedVolume(back.mesh), signedVolume(bunny.mesh), 1e-5 * signedVolume(bunny.mesh));
}

TEST_F(MeshFiles, BinaryStlWriteErrors) {
  const TriangleMesh box = cubeplan::scene::makeBoxMesh(Vector3d::Ones());
  const std::string bad = (dir_ / "no_such_dir" / "box.stl").string();
  try {
    cubeplan::scene::writeBinaryStl(box, bad);
    ADD_FAILURE() << "write into a missing directory succeeded";
  } catch (const MeshError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(bad + ": ", 0), 0U) << e.what();
  }
  TriangleMesh huge = box;
  huge.vertices[0].x() = 1e300;  // not representable in single precision
  EXPECT_THROW(cubeplan::scene::writeBinaryStl(huge, (dir_ / "h.stl").string()), InvalidInput);
  EXPECT_FALSE(fs::exists(dir_ / "h.stl"));
}
