#include "app/gui/autosave.hpp"

#include <QCoreApplication>
#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QStandardPaths>
#include <QUuid>
#include <algorithm>
#include <nlohmann/json.hpp>

#include "planner/errors.hpp"
#include "scene/atomic_file.hpp"
#include "widgets/editor/mission_document.hpp"

namespace cubeplan::app {

Autosave::Autosave(widgets::MissionDocument* document, int intervalMs, QObject* parent)
    : QObject(parent), doc_(document) {
  QDir().mkpath(directory());
  // Locks left by sessions that ended without an autosave (killed while unmodified).
  const QDir dir(directory());
  for (const QFileInfo& info : dir.entryInfoList({"*.lock"}, QDir::Files)) {
    if (!QFileInfo::exists(dir.filePath(info.completeBaseName() + ".json"))) {
      QLockFile stale(info.absoluteFilePath());
      stale.setStaleLockTime(0);
      if (stale.tryLock(0)) {
        stale.unlock();  // removes the file
      }
    }
  }
  const QString id = QStringLiteral("%1-%2")
                         .arg(QCoreApplication::applicationPid())
                         .arg(QUuid::createUuid().toString(QUuid::Id128).left(8));
  file_ = QDir(directory()).filePath(id + ".json");
  lock_ = std::make_unique<QLockFile>(QDir(directory()).filePath(id + ".lock"));
  lock_->setStaleLockTime(0);
  lock_->tryLock(0);
  connect(doc_, &widgets::MissionDocument::changed, this, [this] { dirty_ = true; });
  connect(doc_, &widgets::MissionDocument::modifiedChanged, this, [this](bool modified) {
    if (!modified) {
      discard();  // saved (or back at the saved state): nothing to recover
    }
  });
  connect(&timer_, &QTimer::timeout, this, &Autosave::tick);
  timer_.start(intervalMs);
}

Autosave::~Autosave() {
  timer_.stop();
}

QString Autosave::directory() {
  return QDir(QStandardPaths::writableLocation(QStandardPaths::AppDataLocation))
      .filePath("autosave");
}

void Autosave::tick() {
  if (dirty_) {
    saveNow();
  }
}

bool Autosave::saveNow() {
  if (!doc_->isModified()) {
    discard();
    return false;
  }
  try {
    nlohmann::ordered_json j;
    j["cubeplan_autosave"] = 1;
    j["document"] = doc_->filePath().toStdString();
    j["saved"] = QDateTime::currentDateTime().toString(Qt::ISODate).toStdString();
    j["scenario"] = scene::toJsonValue(doc_->scenario(), directory().toStdString());
    scene::writeFileAtomically(file_.toStdString(), j.dump(2) + "\n");
  } catch (const scene::FileWriteError& e) {
    error_ = QString::fromStdString(e.what());
    return false;
  } catch (const planner::InvalidInput& e) {
    error_ = QString::fromStdString(e.what());
    return false;
  }
  error_.clear();
  dirty_ = false;
  return true;
}

void Autosave::discard() {
  QFile::remove(file_);
  dirty_ = doc_->isModified();
}

std::vector<Autosave::Orphan> Autosave::orphans() {
  std::vector<Orphan> out;
  const QDir dir(directory());
  for (const QFileInfo& info : dir.entryInfoList({"*.json"}, QDir::Files)) {
    // A live instance holds the lock of its own autosave; a dead one's lock is stale.
    // Stale time 0: judged by the owner's process id only, never by the lock's age.
    QLockFile lock(dir.filePath(info.completeBaseName() + ".lock"));
    lock.setStaleLockTime(0);
    if (!lock.tryLock(0)) {
      continue;
    }
    lock.unlock();
    Orphan o;
    o.file = info.absoluteFilePath();
    o.saved = info.lastModified();
    QFile f(o.file);
    if (f.open(QIODevice::ReadOnly)) {
      const nlohmann::json j = nlohmann::json::parse(f.readAll().toStdString(), nullptr, false);
      if (j.is_object()) {
        o.documentPath = QString::fromStdString(j.value("document", std::string()));
        if (j.contains("scenario") && j["scenario"].is_object()) {
          o.name = QString::fromStdString(j["scenario"].value("name", std::string()));
        }
      }
    }
    out.push_back(o);
  }
  std::sort(out.begin(), out.end(),
            [](const Orphan& a, const Orphan& b) { return a.saved > b.saved; });
  return out;
}

scene::Scenario Autosave::load(const Orphan& orphan) {
  QFile f(orphan.file);
  if (!f.open(QIODevice::ReadOnly)) {
    throw widgets::DocumentError(orphan.file.toStdString() + ": cannot be read");
  }
  const nlohmann::json j = nlohmann::json::parse(f.readAll().toStdString(), nullptr, false);
  if (!j.is_object() || !j.contains("scenario")) {
    throw widgets::DocumentError(orphan.file.toStdString() + ": is not a CubePlan autosave");
  }
  try {
    scene::Scenario s = scene::parseScenario(j["scenario"].dump(), orphan.file.toStdString(),
                                             directory().toStdString())
                            .scenario;
    s.sourcePath = orphan.documentPath.toStdString();
    return s;
  } catch (const scene::ScenarioError& e) {
    throw widgets::DocumentError(e.what());
  }
}

void Autosave::remove(const Orphan& orphan) {
  QFile::remove(orphan.file);
  const QFileInfo info(orphan.file);
  QFile::remove(info.dir().filePath(info.completeBaseName() + ".lock"));
}

}  // namespace cubeplan::app
