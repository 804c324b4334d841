#include "widgets/view/mesh_loader.hpp"

#include <QMetaObject>
#include <atomic>
#include <exception>
#include <mutex>
#include <system_error>
#include <thread>
#include <utility>

#include "scene/mesh_repository.hpp"

namespace cubeplan::widgets {

namespace {

std::atomic<int> threads{0};

MeshLoad read(MeshLoad r, MeshLoader::Form form) {
  try {
    r.mesh = scene::MeshRepository::global().get(r.path, r.scale);
    if (form == MeshLoader::Form::Drawable) {
      r.drawable = makeMesh(r.mesh->mesh);
    }
  } catch (const scene::MeshError& e) {
    r.mesh.reset();
    r.error = QString::fromStdString(e.what());
  } catch (const std::exception& e) {
    r.mesh.reset();
    r.error = QString::fromStdString(r.path + ": " + e.what());
  }
  return r;
}

}  // namespace

/// Shared by the loader and its load threads: the loader to post results to, null once
/// it is destroyed. A thread posts under the lock, so the loader cannot be destroyed
/// between the check and the post; a result posted before the loader's destruction is
/// discarded with the loader's pending events by ~QObject.
struct MeshLoader::Channel {
  std::mutex mutex;
  MeshLoader* receiver = nullptr;

  void post(MeshLoad result) {
    std::lock_guard lock(mutex);
    if (receiver != nullptr) {
      QMetaObject::invokeMethod(
          receiver, [r = receiver, result = std::move(result)] { r->arrived(result); },
          Qt::QueuedConnection);
    }
  }
};

MeshLoader::MeshLoader(QObject* parent) : QObject(parent), channel_(std::make_shared<Channel>()) {
  qRegisterMetaType<MeshLoad>("cubeplan::widgets::MeshLoad");
  channel_->receiver = this;
}

MeshLoader::~MeshLoader() {
  std::lock_guard lock(channel_->mutex);
  channel_->receiver = nullptr;
}

std::uint64_t MeshLoader::load(const std::string& path, double scale, Form form) {
  const std::uint64_t ticket = ++next_;
  pending_.insert(ticket);
  MeshLoad request;
  request.ticket = ticket;
  request.path = path;
  request.scale = scale;
  threads.fetch_add(1);
  try {
    std::thread([channel = channel_, request, form]() mutable {
      channel->post(read(std::move(request), form));
      threads.fetch_sub(1);
    }).detach();
  } catch (const std::system_error& e) {
    threads.fetch_sub(1);
    request.error =
        QString::fromStdString(path + ": cannot start a thread to read it (" + e.what() + ")");
    channel_->post(std::move(request));
  }
  return ticket;
}

void MeshLoader::cancel(std::uint64_t ticket) {
  pending_.erase(ticket);
}

void MeshLoader::cancelAll() {
  pending_.clear();
}

int MeshLoader::threadsRunning() {
  return threads.load();
}

void MeshLoader::arrived(const MeshLoad& result) {
  if (pending_.erase(result.ticket) == 0) {
    return;  // cancelled
  }
  emit loaded(result);
}

}  // namespace cubeplan::widgets
