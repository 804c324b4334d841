#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <future>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>

#include "scene/mesh.hpp"

/// Where every imported obstacle mesh comes from, and how a mesh file is kept from taking
/// the program down with it.
namespace cubeplan::scene {

/// How a mesh file becomes a MeshImport: importMesh() in this process, or
/// importMeshInChildProcess(). Throws MeshError naming the file.
using MeshImporter = std::function<MeshImport(const std::string& path, double scale)>;

/// The one source of imported meshes for the collision world (buildCollisionWorld), the
/// 3-D view, the plots and the import preview: a file is imported once per version (path,
/// file size, modification time) at scale 1 and shared read-only, so a scene that uses
/// the same mesh in several places reads the file once, and a file changed on disk is
/// read again. Another scale is applied to the imported mesh as a transform (the file is
/// not read again): the vertices are multiplied exactly as importMesh(path, scale) does,
/// and welding and the degenerate-triangle test (relative to the edge length) give the
/// same mesh up to rounding in the last bit; a coordinate that overflows is refused as
/// importMesh refuses it. Keeps the `capacity`
/// most recently used files and scales. Failures are not kept.
///
/// Thread-safety: every member may be called from any thread. get() does not hold the
/// lock while importing: callers asking for a file that another thread is importing
/// wait for that import (on their own thread) and share its result or its MeshError, so
/// the view, the pose check and the gravity field asking for a new file at once read it
/// once. The desktop application calls get() only from worker threads
/// (widgets/view/mesh_loader.hpp).
class MeshRepository {
 public:
  /// `importer` empty: importMesh() in this process.
  explicit MeshRepository(MeshImporter importer = {}, std::size_t capacity = 16);

  /// The mesh of `path` at `scale`. Throws MeshError (missing, unreadable, refused or
  /// unusable file, a scale that is not finite and positive or overflows a coordinate,
  /// or the importer failed) naming the file.
  std::shared_ptr<const MeshImport> get(const std::string& path, double scale);

  void setImporter(MeshImporter importer);
  /// Files imported so far (successes and failures; a new scale is not an import), for
  /// the tests.
  int importCount() const;
  void clear();

  /// The process's repository, which every room uses. In-process import until a program
  /// (the desktop application) installs another importer. It is never destroyed, so a
  /// worker thread still importing when the program exits does not outlive it.
  static MeshRepository& global();

 private:
  struct Key {
    std::string path;
    double scale = 1.0;  ///< 1: the file as imported; others are derived from it
    std::uintmax_t fileSize = 0;
    std::int64_t modified = 0;
    bool operator==(const Key&) const = default;
  };
  mutable std::mutex mutex_;
  MeshImporter importer_;
  std::size_t capacity_;
  std::list<std::pair<Key, std::shared_ptr<const MeshImport>>> entries_;  // most recent first
  /// What an import gave its waiters: the mesh, or MeshError's problem text.
  struct Imported {
    std::shared_ptr<const MeshImport> mesh;
    std::string problem;
  };
  /// Files being imported (scale 1), which later callers wait for.
  std::list<std::pair<Key, std::shared_future<Imported>>> loading_;
  int imports_ = 0;
};

/// Imports `path` in a child process: runs `worker` (the cubeplan-mesh-import program,
/// which calls importMesh() and writes serializeMeshImport() to its standard output) and
/// reads the result back. A crash of the importer (assimp) or a hang ends only the child:
/// the child is killed after `timeout`, and both give MeshError naming the file ("the mesh
/// importer crashed (signal 11) reading it", "the mesh importer took longer than 120 s").
/// Errors the worker reports (MeshError) are thrown as they were.
MeshImport importMeshInChildProcess(const std::string& worker, const std::string& path,
                                    double scale, std::chrono::milliseconds timeout,
                                    const MeshLimits& limits = {});

/// How long importMeshInChildProcess() waits for one file when the programs install it (a
/// 10-million-face mesh takes about a minute).
inline constexpr std::chrono::milliseconds kMeshImportTimeout{120'000};

/// Makes `repository` import every file with importMeshInChildProcess(worker, …, timeout),
/// when the program `worker` exists (the desktop application and cubeplan-cli look for
/// cubeplan-mesh-import next to themselves). Returns false, changing nothing, when it does
/// not.
bool useMeshImportWorker(MeshRepository& repository, const std::string& worker,
                         std::chrono::milliseconds timeout = kMeshImportTimeout);

/// The bytes the worker writes: "CPMI1" then the mesh, the counters, the bounds and the
/// warnings, in native byte order (both ends are the same build). An error is "CPME1"
/// then the message.
std::string serializeMeshImport(const MeshImport& m);
std::string serializeMeshError(const std::string& message);
/// Reads serializeMeshImport()'s bytes back; throws MeshError(path, …) for anything else,
/// and MeshError(path, message) for serializeMeshError()'s.
MeshImport deserializeMeshImport(std::string_view bytes, const std::string& path);

}  // namespace cubeplan::scene
