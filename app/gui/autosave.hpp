#pragma once

#include <QDateTime>
#include <QLockFile>
#include <QObject>
#include <QString>
#include <QTimer>
#include <memory>
#include <vector>

#include "scene/scenario.hpp"

namespace cubeplan::widgets {
class MissionDocument;
}

namespace cubeplan::app {

/// Autosave of the modified document, for recovery after a crash.
///
/// Every `interval` (60 s) a modified document that changed since the last autosave is
/// written atomically to <AppDataLocation>/autosave/<id>.json ({"cubeplan_autosave": 1,
/// "document": <its file or "">, "saved": <ISO time>, "scenario": {…}}), where <id> is
/// unique to this process, which holds <id>.lock (QLockFile) while it runs. The file is
/// removed when the document is saved or closed and at a clean exit (discard()). An
/// autosave whose lock is not held by a live process was left by an instance that did
/// not exit cleanly: orphans() lists those for the offer to restore.
class Autosave : public QObject {
  Q_OBJECT

 public:
  struct Orphan {
    QString file;          ///< the autosave file
    QString documentPath;  ///< the document's own file ("" when it was untitled)
    QString name;          ///< the scenario's name
    QDateTime saved;
  };

  Autosave(widgets::MissionDocument* document, int intervalMs = 60000, QObject* parent = nullptr);
  ~Autosave() override;

  /// <AppDataLocation>/autosave.
  static QString directory();
  /// This process's autosave file.
  QString file() const { return file_; }

  /// Writes the autosave now when the document is modified (returns true), else removes it.
  /// Errors (a full disk) are reported by lastError() and retried at the next interval.
  bool saveNow();
  /// Removes this process's autosave file.
  void discard();
  QString lastError() const { return error_; }

  /// Autosaves left by instances that did not exit cleanly, newest first.
  static std::vector<Orphan> orphans();
  /// Reads an orphan's scenario. Throws widgets::DocumentError when it cannot be read.
  static scene::Scenario load(const Orphan& orphan);
  /// Deletes an orphan's files.
  static void remove(const Orphan& orphan);

 private:
  void tick();

  widgets::MissionDocument* doc_;
  QString file_;
  std::unique_ptr<QLockFile> lock_;
  QTimer timer_;
  bool dirty_ = false;  // changed since the last autosave
  QString error_;
};

}  // namespace cubeplan::app
