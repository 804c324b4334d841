#pragma once

#include <QMetaType>
#include <QObject>
#include <QString>
#include <cstdint>
#include <memory>
#include <set>
#include <string>

#include "scene/mesh.hpp"
#include "widgets/view/geometry.hpp"

namespace cubeplan::widgets {

/// What one background load of a mesh gave.
struct MeshLoad {
  std::uint64_t ticket = 0;  ///< MeshLoader::load's return value
  std::string path;
  double scale = 1.0;
  std::shared_ptr<const scene::MeshImport> mesh;  ///< null when the load failed
  std::shared_ptr<const MeshData> drawable;       ///< ready to draw (Form::Drawable), else null
  /// When the load failed: scene::MeshError's message ("<file>: <problem>"); any other
  /// failure is given the same form.
  QString error;
};

/// Reads obstacle meshes from scene::MeshRepository::global() off the GUI thread, so that
/// no mesh file is read on it: load() returns at once with a ticket, and loaded() brings
/// the result back on the loader's thread through the event loop.
///
/// Each load runs on a thread of its own that holds only the request and a small channel
/// shared with the loader, never the loader itself: destroying the loader (the dialog or
/// window closing while a large or hanging file is being read) does not wait for the
/// read, and the result of a load that finishes afterwards is dropped. The repository is
/// never destroyed, so such a thread is safe to the end of the program; a hanging import
/// ends when the importer's own timeout kills it (the desktop application's child
/// process). cancel() drops a result in the same way (the read itself runs on, and its
/// mesh stays in the repository for the next request). The repository makes a file
/// requested by several loaders at once be read once.
class MeshLoader : public QObject {
  Q_OBJECT

 public:
  enum class Form {
    Import,    ///< the scene::MeshImport only
    Drawable,  ///< also the triangles ready to draw (makeMesh), built on the worker
  };

  explicit MeshLoader(QObject* parent = nullptr);
  /// Does not wait for loads still running (their results are dropped).
  ~MeshLoader() override;

  MeshLoader(const MeshLoader&) = delete;
  MeshLoader& operator=(const MeshLoader&) = delete;

  /// Starts reading `path` at `scale` (metres per file unit); loaded() follows with the
  /// returned ticket unless it is cancelled first.
  std::uint64_t load(const std::string& path, double scale, Form form = Form::Import);
  /// Drops the result of `ticket` (no loaded() for it). No effect once it has arrived.
  void cancel(std::uint64_t ticket);
  void cancelAll();
  /// Loads started and neither arrived nor cancelled.
  int pendingCount() const { return static_cast<int>(pending_.size()); }
  bool isPending(std::uint64_t ticket) const { return pending_.count(ticket) != 0; }

  /// Load threads still running in the process (those of destroyed loaders included),
  /// for the tests.
  static int threadsRunning();

 signals:
  void loaded(const cubeplan::widgets::MeshLoad& result);

 private:
  struct Channel;
  void arrived(const MeshLoad& result);

  std::shared_ptr<Channel> channel_;
  std::uint64_t next_ = 0;
  std::set<std::uint64_t> pending_;
};

}  // namespace cubeplan::widgets

Q_DECLARE_METATYPE(cubeplan::widgets::MeshLoad)
