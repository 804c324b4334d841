// The mesh repository (one import per file version, shared) and the child-process import
// that keeps a crashing or hanging importer out of the application.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "scene/mesh.hpp"
#include "scene/mesh_repository.hpp"

namespace fs = std::filesystem;
using cubeplan::scene::importMesh;
using cubeplan::scene::importMeshInChildProcess;
using cubeplan::scene::MeshError;
using cubeplan::scene::MeshImport;
using cubeplan::scene::MeshRepository;

namespace {

const std::string kData = CUBEPLAN_TEST_DATA;
const std::string kWorker = CUBEPLAN_MESH_IMPORT;

class MeshRepositoryFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() /
        ("cubeplan-mesh-repo-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
         "-" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text, bool executable = false) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    if (executable) {
      fs::permissions(p, fs::perms::owner_all);
    }
    return p.string();
  }
  fs::path dir_;
};

void expectSame(const MeshImport& a, const MeshImport& b) {
  EXPECT_EQ(a.mesh.vertices, b.mesh.vertices);
  EXPECT_EQ(a.mesh.triangles, b.mesh.triangles);
  EXPECT_EQ(a.warnings, b.warnings);
  EXPECT_EQ(a.boundaryEdges, b.boundaryEdges);
  EXPECT_EQ(a.nonManifoldEdges, b.nonManifoldEdges);
  EXPECT_EQ(a.degenerateTrianglesRemoved, b.degenerateTrianglesRemoved);
  EXPECT_EQ(a.bounds.min(), b.bounds.min());
  EXPECT_EQ(a.bounds.max(), b.bounds.max());
}

std::string messageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const MeshError& e) {
    return e.what();
  }
  return "(no MeshError)";
}

}  // namespace

TEST_F(MeshRepositoryFiles, OneImportPerFileVersionSharedByEveryCaller) {
  MeshRepository repo;
  const std::string obj = write("tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const auto a = repo.get(obj, 1.0);
  const auto b = repo.get(obj, 1.0);
  EXPECT_EQ(a.get(), b.get());
  EXPECT_EQ(repo.importCount(), 1);
  EXPECT_EQ(a->mesh.triangles.size(), 1u);
  // Another scale is the same file scaled: not imported again.
  const auto twice = repo.get(obj, 2.0);
  EXPECT_EQ(repo.importCount(), 1);
  EXPECT_EQ(twice->mesh.vertices[1], Eigen::Vector3d(2, 0, 0));
  EXPECT_EQ(twice->bounds.max(), Eigen::Vector3d(2, 2, 0));
  EXPECT_THROW((void)repo.get(obj, 0.0), MeshError);
  EXPECT_THROW((void)repo.get(obj, 1e308 * 10), MeshError);
  // The file changes on disk (size and time): read again.
  std::this_thread::sleep_for(std::chrono::milliseconds(10));
  write("tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n");
  const auto c = repo.get(obj, 1.0);
  EXPECT_EQ(repo.importCount(), 2);
  EXPECT_EQ(c->mesh.triangles.size(), 2u);
  // Failures are not kept: a broken file fixed on disk is read again.
  const std::string bad = write("bad.obj", "not a mesh\n");
  EXPECT_THROW((void)repo.get(bad, 1.0), MeshError);
  write("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_NO_THROW((void)repo.get(bad, 1.0));
}

TEST(MeshRepository, AScaleIsWhatImportMeshGivesAtThatScale) {
  MeshRepository repo;
  for (const char* name : {"bunny.obj", "fels.3ds", "Spider_binary.stl", "eight.off"}) {
    const std::string path = kData + "/" + name;
    for (double scale : {1.0, 0.001, 1000.0, 3.7}) {
      expectSame(*repo.get(path, scale), importMesh(path, scale));
    }
  }
  EXPECT_EQ(repo.importCount(), 4);
  try {
    (void)repo.get(kData + "/bunny.obj", 1e308);
    ADD_FAILURE() << "overflow accepted";
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find("non-finite vertex coordinate after scaling by 1e+308"),
              std::string::npos)
        << e.what();
  }
}

TEST(MeshChildProcess, ImportsTheSameMeshAsThisProcess) {
  for (const char* name : {"bunny.obj", "fels.3ds", "Spider_binary.stl", "sphereWithHole.stl"}) {
    const std::string path = kData + "/" + name;
    expectSame(importMeshInChildProcess(kWorker, path, 0.5, std::chrono::seconds(60)),
               importMesh(path, 0.5));
  }
}

TEST(MeshChildProcess, TheImportersRefusalsComeBackAsTheyWere) {
  const std::string cut = kData + "/Spider_binary_truncated.stl";
  const std::string inChild = messageOf(
      [&] { (void)importMeshInChildProcess(kWorker, cut, 1.0, std::chrono::seconds(60)); });
  EXPECT_EQ(inChild, messageOf([&] { (void)importMesh(cut); }));
  EXPECT_EQ(inChild.rfind(cut + ": cannot read mesh: ", 0), 0u) << inChild;
  cubeplan::scene::MeshLimits limits;
  limits.maxFaces = 3000;
  const std::string bunny = kData + "/bunny.obj";
  EXPECT_NE(messageOf([&] {
              (void)importMeshInChildProcess(kWorker, bunny, 1.0, std::chrono::seconds(60), limits);
            }).find("3674 faces; meshes above 3000 faces are refused"),
            std::string::npos);
}

TEST_F(MeshRepositoryFiles, ACrashingOrHangingImporterEndsOnlyItsProcess) {
  const std::string mesh = kData + "/bunny.obj";
  // Stand-ins for an importer that dies on a signal, hangs, or answers garbage.
  const std::string crash = write("crash.sh", "#!/bin/sh\nkill -SEGV $$\n", true);
  const std::string hang = write("hang.sh", "#!/bin/sh\nexec sleep 30\n", true);
  const std::string garbage = write("garbage.sh", "#!/bin/sh\necho CPMI1garbage\n", true);
  const std::string crashed = messageOf(
      [&] { (void)importMeshInChildProcess(crash, mesh, 1.0, std::chrono::seconds(30)); });
  EXPECT_EQ(crashed, mesh +
                         ": the mesh importer crashed (signal 11) reading it; the file was not "
                         "imported");
  const auto t0 = std::chrono::steady_clock::now();
  const std::string hung = messageOf(
      [&] { (void)importMeshInChildProcess(hang, mesh, 1.0, std::chrono::milliseconds(300)); });
  EXPECT_NE(hung.find("the mesh importer took longer than 0.3 s and was stopped"),
            std::string::npos)
      << hung;
  // Killed at the deadline, not after the child's 30 s (a generous bound, not a timing test).
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(20));
  EXPECT_EQ(messageOf([&] {
              (void)importMeshInChildProcess(garbage, mesh, 1.0, std::chrono::seconds(30));
            }),
            mesh + ": the mesh importer's answer is malformed");
  EXPECT_NE(messageOf([&] {
              (void)importMeshInChildProcess((dir_ / "missing").string(), mesh, 1.0,
                                             std::chrono::seconds(30));
            }).find("cannot start the mesh importer"),
            std::string::npos);
}

// What the desktop application and cubeplan-cli install at start: a worker that crashes
// is an error naming the file, from the repository every room uses; a missing worker
// leaves the repository importing in this process.
TEST_F(MeshRepositoryFiles, UseMeshImportWorkerInstallsTheChildProcess) {
  const std::string mesh = kData + "/bunny.obj";
  MeshRepository repo;
  EXPECT_FALSE(cubeplan::scene::useMeshImportWorker(repo, (dir_ / "missing").string()));
  EXPECT_EQ(repo.get(mesh, 1.0)->mesh.triangles.size(), importMesh(mesh).mesh.triangles.size());
  const std::string crash = write("crash.sh", "#!/bin/sh\nkill -SEGV $$\n", true);
  ASSERT_TRUE(cubeplan::scene::useMeshImportWorker(repo, crash));
  EXPECT_EQ(messageOf([&] { (void)repo.get(mesh, 1.0); }),
            mesh +
                ": the mesh importer crashed (signal 11) reading it; the file was not "
                "imported");
  ASSERT_TRUE(cubeplan::scene::useMeshImportWorker(repo, kWorker));
  EXPECT_EQ(repo.get(mesh, 0.5)->mesh.triangles.size(), importMesh(mesh).mesh.triangles.size());
}

TEST(MeshChildProcess, TheRepositoryUsesTheInstalledImporter) {
  int calls = 0;
  MeshRepository repo([&calls](const std::string& path, double scale) {
    ++calls;
    return importMeshInChildProcess(kWorker, path, scale, std::chrono::seconds(60));
  });
  const auto m = repo.get(kData + "/fels.3ds", 1.0);
  (void)repo.get(kData + "/fels.3ds", 1.0);
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(m->mesh.triangles.size(), importMesh(kData + "/fels.3ds").mesh.triangles.size());
}

// The view, the pose check and the gravity field ask for a newly opened file at once:
// the file is read once, the later callers wait for that import and share its result
// (or its error).
TEST(MeshRepository, CallersOfAFileBeingImportedWaitForThatImport) {
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  std::atomic<int> calls{0};
  std::atomic<bool> fail{false};
  MeshRepository repo([&](const std::string& path, double scale) {
    ++calls;
    gate.wait();
    if (fail) {
      throw MeshError(path, "refused by the test importer");
    }
    return importMesh(path, scale);
  });
  const std::string file = kData + "/fels.3ds";
  std::vector<std::shared_ptr<const MeshImport>> got(4);
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&, i] { got[i] = repo.get(file, i < 2 ? 1.0 : 0.5); });
  }
  // Give the four time to be importing or waiting before the import is released (the
  // assertions hold either way: a later caller finds the kept mesh).
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  release.set_value();
  for (std::thread& t : threads) {
    t.join();
  }
  EXPECT_EQ(calls.load(), 1);
  EXPECT_EQ(repo.importCount(), 1);
  EXPECT_EQ(got[0], got[1]);  // the same shared mesh
  ASSERT_TRUE(got[2] && got[3]);
  expectSame(*got[2], importMesh(file, 0.5));

  // A failure reaches every waiter and is not kept: the next call imports again.
  std::promise<void> release2;
  gate = release2.get_future().share();
  fail = true;
  const std::string other = kData + "/eight.off";
  std::vector<std::string> messages(3);
  threads.clear();
  for (int i = 0; i < 3; ++i) {
    threads.emplace_back([&, i] { messages[i] = messageOf([&] { (void)repo.get(other, 1.0); }); });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  release2.set_value();
  for (std::thread& t : threads) {
    t.join();
  }
  // (A thread that reached get() only after the failure imports again, and fails too.)
  for (const std::string& m : messages) {
    EXPECT_NE(m.find("refused by the test importer"), std::string::npos) << m;
  }
  fail = false;
  const int before = calls.load();
  EXPECT_TRUE(repo.get(other, 1.0));
  EXPECT_EQ(calls.load(), before + 1);
}
