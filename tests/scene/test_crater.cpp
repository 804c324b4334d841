#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "planner/errors.hpp"
#include "planner/polyhedron_gravity.hpp"
#include "scene/crater.hpp"
#include "scene/mesh.hpp"
#include "scene/scenario.hpp"

namespace fs = std::filesystem;
using cubeplan::planner::InvalidInput;
using cubeplan::scene::CraterParameters;
using cubeplan::scene::TriangleMesh;
using Eigen::Vector3d;

namespace {

std::string shippedCrater() {
  return cubeplan::scene::resourceDirectory() + "/meshes/crater.stl";
}

fs::path tempDir(const std::string& tag) {
  const fs::path d =
      fs::temp_directory_path() / ("cubeplan_crater_" + tag + "_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// Binary STL facets: 12 floats each (normal, then three vertices).
std::vector<float> readStlFacets(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in.good()) << path;
  std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_GE(data.size(), 84U);
  if (data.size() < 84) {
    return {};
  }
  std::uint32_t n = 0;
  for (int i = 0; i < 4; ++i) {
    n |= static_cast<std::uint32_t>(static_cast<unsigned char>(data[80 + i])) << (8 * i);
  }
  EXPECT_EQ(data.size(), 84U + 50U * n);
  std::vector<float> out;
  for (std::uint32_t t = 0; t < n && 84 + 50 * (t + 1) <= data.size(); ++t) {
    for (int k = 0; k < 12; ++k) {
      float f;
      std::memcpy(&f, data.data() + 84 + 50 * t + 4 * k, 4);
      out.push_back(f);
    }
  }
  return out;
}

}  // namespace

TEST(CraterMesh, GridTopologyAndUpwardNormals) {
  const CraterParameters p;
  const TriangleMesh m = cubeplan::scene::makeCraterMesh(p);
  const int n = p.cells;
  ASSERT_EQ(m.vertices.size(), static_cast<std::size_t>((n + 1) * (n + 1)));
  ASSERT_EQ(m.triangles.size(), static_cast<std::size_t>(2 * n * n));
  EXPECT_GE(m.triangles.size(), 2000U);  // "a few thousand"
  EXPECT_LE(m.triangles.size(), 10000U);

  // Welded: no two vertices at the same position.
  std::set<std::tuple<double, double, double>> positions;
  for (const Vector3d& v : m.vertices) {
    positions.emplace(v.x(), v.y(), v.z());
  }
  EXPECT_EQ(positions.size(), m.vertices.size());

  // Every triangle counter-clockwise seen from above, none degenerate.
  for (const auto& t : m.triangles) {
    const Vector3d& a = m.vertices[static_cast<std::size_t>(t[0])];
    const Vector3d& b = m.vertices[static_cast<std::size_t>(t[1])];
    const Vector3d& c = m.vertices[static_cast<std::size_t>(t[2])];
    const Vector3d normal = (b - a).cross(c - a);
    ASSERT_GT(normal.z(), 0.0);
    EXPECT_GT(normal.z() / normal.norm(), 0.3);  // no slope steeper than ~73°
  }

  // An open, manifold surface: the border is the only boundary.
  const auto topo = cubeplan::scene::analyzeTopology(m);
  EXPECT_EQ(topo.boundaryEdges, 4 * n);
  EXPECT_EQ(topo.nonManifoldEdges, 0);
  EXPECT_FALSE(topo.closed());
}

TEST(CraterMesh, ShapeBowlRimAndBoulders) {
  const CraterParameters p;
  const TriangleMesh m = cubeplan::scene::makeCraterMesh(p);
  Eigen::AlignedBox3d box;
  for (const Vector3d& v : m.vertices) {
    box.extend(v);
  }
  EXPECT_DOUBLE_EQ(box.min().x(), -6.0);
  EXPECT_DOUBLE_EQ(box.max().x(), 6.0);
  EXPECT_DOUBLE_EQ(box.min().y(), -6.0);
  EXPECT_DOUBLE_EQ(box.max().y(), 6.0);
  EXPECT_NEAR(box.min().z(), -p.depth, 2.0 * p.roughness);  // the floor
  // The crater floor, the rim crest and the plain far away.
  EXPECT_NEAR(cubeplan::scene::craterHeight(p, 0.0, 0.0), -1.0, 2.0 * p.roughness);
  for (double a = 0.0; a < 6.28; a += 0.5) {
    const double rim = cubeplan::scene::craterHeight(p, 3.0 * std::cos(a), 3.0 * std::sin(a));
    EXPECT_GT(rim, 0.2);
  }
  // Boulders: some vertices rise well above the rim-and-ejecta profile + roughness.
  int boulderVertices = 0;
  for (const Vector3d& v : m.vertices) {
    const double r = v.head<2>().norm();
    const double profile = r <= p.radius
                               ? (p.depth + p.rimHeight) * r * r / (p.radius * p.radius) - p.depth
                               : p.rimHeight * std::pow(p.radius / r, 3);
    if (v.z() > profile + 3.0 * p.roughness) {
      ++boulderVertices;
      EXPECT_GT(r, p.boulderKeepOut - p.boulderRadiusMax);  // none on the crater floor
    }
  }
  EXPECT_GT(boulderVertices, 5);
}

TEST(CraterMesh, DeterministicPerSeed) {
  CraterParameters p;
  const TriangleMesh a = cubeplan::scene::makeCraterMesh(p);
  const TriangleMesh b = cubeplan::scene::makeCraterMesh(p);
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  for (std::size_t i = 0; i < a.vertices.size(); ++i) {
    ASSERT_EQ(a.vertices[i], b.vertices[i]);
  }
  p.seed = 8;
  const TriangleMesh c = cubeplan::scene::makeCraterMesh(p);
  int differ = 0;
  for (std::size_t i = 0; i < a.vertices.size(); ++i) {
    differ += a.vertices[i] != c.vertices[i] ? 1 : 0;
  }
  EXPECT_GT(differ, static_cast<int>(a.vertices.size()) / 2);
}

TEST(CraterMesh, InvalidParametersNameTheField) {
  const auto expectField = [](CraterParameters p, const std::string& field) {
    try {
      (void)cubeplan::scene::makeCraterMesh(p);
      ADD_FAILURE() << "no exception for " << field;
    } catch (const InvalidInput& e) {
      EXPECT_EQ(e.field(), field) << e.what();
    }
  };
  CraterParameters p;
  p.size = 0.0;
  expectField(p, "crater.size");
  p = {};
  p.cells = 0;
  expectField(p, "crater.cells");
  p = {};
  p.radius = 7.0;
  expectField(p, "crater.radius");
  p = {};
  p.depth = std::nan("");
  expectField(p, "crater.depth");
  p = {};
  p.roughnessWavelength = 0.0;
  expectField(p, "crater.roughness_wavelength");
  p = {};
  p.boulders = -1;
  expectField(p, "crater.boulders");
  p = {};
  p.boulderRadiusMax = 0.1;
  expectField(p, "crater.boulder_radius_max");
}

// The shipped resources/meshes/crater.stl is the generator's output. Set
// CUBEPLAN_REGENERATE_RESOURCES=1 to rewrite it after changing the generator.
TEST(CraterMesh, ShippedStlMatchesTheGenerator) {
  const TriangleMesh m = cubeplan::scene::makeCraterMesh();
  if (const char* regen = std::getenv("CUBEPLAN_REGENERATE_RESOURCES");
      regen && std::string(regen) == "1") {
    fs::create_directories(fs::path(shippedCrater()).parent_path());
    cubeplan::scene::writeBinaryStl(m, shippedCrater());
  }
  ASSERT_TRUE(fs::exists(shippedCrater())) << shippedCrater();
  const fs::path dir = tempDir("regen");
  const std::string fresh = (dir / "crater.stl").string();
  cubeplan::scene::writeBinaryStl(m, fresh);
  const std::vector<float> a = readStlFacets(shippedCrater());
  const std::vector<float> b = readStlFacets(fresh);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.size(), 12U * m.triangles.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    worst = std::max(worst, static_cast<double>(std::abs(a[i] - b[i])));
  }
  EXPECT_LT(worst, 1e-5) << "regenerate with CUBEPLAN_REGENERATE_RESOURCES=1";
  fs::remove_all(dir);
}

TEST(CraterMesh, ShippedStlImportsAsAnOpenWeldedSurface) {
  const auto r = cubeplan::scene::importMesh(shippedCrater());
  const CraterParameters p;
  EXPECT_EQ(r.mesh.vertices.size(), static_cast<std::size_t>((p.cells + 1) * (p.cells + 1)));
  EXPECT_EQ(r.mesh.triangles.size(), static_cast<std::size_t>(2 * p.cells * p.cells));
  EXPECT_EQ(r.boundaryEdges, 4 * p.cells);
  EXPECT_EQ(r.nonManifoldEdges, 0);
  EXPECT_EQ(r.degenerateTrianglesRemoved, 0);
  ASSERT_FALSE(r.warnings.empty());
  bool open = false;
  for (const auto& w : r.warnings) {
    open = open || w.find("open") != std::string::npos;
  }
  EXPECT_TRUE(open) << r.warnings.front();
  EXPECT_NEAR(r.bounds.min().x(), -6.0, 1e-6);
  EXPECT_NEAR(r.bounds.max().y(), 6.0, 1e-6);
  EXPECT_NEAR(r.bounds.min().z(), -1.0, 2.0 * p.roughness);
}

// The closed crater body (resources/meshes/crater-body.stl, the polyhedron-gravity
// variants' obstacle): the shipped file is the generator's output (regenerated with
// CUBEPLAN_REGENERATE_RESOURCES=1), its top inside the patch is crater.stl's surface, and
// it is a closed, consistently oriented polyhedron whose gravity can be built.
TEST(CraterBodyMesh, ShippedStlMatchesTheGeneratorAndIsAClosedPolyhedron) {
  const std::string shipped = cubeplan::scene::resourceDirectory() + "/meshes/crater-body.stl";
  const TriangleMesh m = cubeplan::scene::makeCraterBodyMesh();
  if (const char* regen = std::getenv("CUBEPLAN_REGENERATE_RESOURCES");
      regen && std::string(regen) == "1") {
    cubeplan::scene::writeBinaryStl(m, shipped);
  }
  ASSERT_TRUE(fs::exists(shipped)) << shipped;
  const fs::path dir = tempDir("body");
  const std::string fresh = (dir / "crater-body.stl").string();
  cubeplan::scene::writeBinaryStl(m, fresh);
  const std::vector<float> a = readStlFacets(shipped);
  const std::vector<float> b = readStlFacets(fresh);
  ASSERT_EQ(a.size(), b.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    worst = std::max(worst, static_cast<double>(std::abs(a[i] - b[i])));
  }
  EXPECT_LT(worst, 1e-4) << "regenerate with CUBEPLAN_REGENERATE_RESOURCES=1";
  fs::remove_all(dir);

  const auto r = cubeplan::scene::importMesh(shipped);
  EXPECT_EQ(r.boundaryEdges, 0);
  EXPECT_EQ(r.nonManifoldEdges, 0);
  EXPECT_EQ(r.degenerateTrianglesRemoved, 0);
  EXPECT_EQ(r.mesh.triangles.size(), m.triangles.size());
  // Every vertex of the open patch is a vertex of the body.
  const TriangleMesh patch = cubeplan::scene::makeCraterMesh();
  std::set<std::tuple<double, double, double>> body;
  for (const Vector3d& v : m.vertices) {
    body.emplace(v.x(), v.y(), v.z());
  }
  for (const Vector3d& v : patch.vertices) {
    EXPECT_EQ(body.count({v.x(), v.y(), v.z()}), 1U) << v.transpose();
  }
  const cubeplan::planner::PolyhedronGravity g(r.mesh.vertices, r.mesh.triangles, 2000.0, 0.0);
  // The 200 m × 200 m × 120 m block less the top's fall-off beyond the patch.
  EXPECT_GT(g.volume(), 3.5e6);
  EXPECT_LT(g.volume(), 200.0 * 200.0 * 120.0);
  // Down at the crater floor points into the ground.
  const Vector3d down = g.acceleration(Vector3d(0.0, 0.0, -0.8));
  EXPECT_LT(down.z(), 0.0);
  EXPECT_LT(std::hypot(down.x(), down.y()), 0.05 * std::abs(down.z()));
}
