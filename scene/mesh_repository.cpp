#include "scene/mesh_repository.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <system_error>
#include <vector>

extern char** environ;

namespace cubeplan::scene {

MeshRepository::MeshRepository(MeshImporter importer, std::size_t capacity)
    : importer_(std::move(importer)), capacity_(capacity) {}

namespace {

/// `m` (imported at scale 1) at `scale`: what importMesh(path, scale) returns.
MeshImport scaled(const MeshImport& m, double scale, const std::string& path) {
  MeshImport out = m;
  for (Eigen::Vector3d& v : out.mesh.vertices) {
    v *= scale;
    if (!v.allFinite()) {
      std::ostringstream s;
      s.precision(9);
      s << "non-finite vertex coordinate after scaling by " << scale;
      throw MeshError(path, s.str());
    }
  }
  out.bounds = Eigen::AlignedBox3d(m.bounds.min() * scale, m.bounds.max() * scale);
  return out;
}

}  // namespace

std::shared_ptr<const MeshImport> MeshRepository::get(const std::string& path, double scale) {
  if (!std::isfinite(scale) || !(scale > 0.0)) {
    std::ostringstream s;
    s << "scale must be finite and positive, got " << scale;
    throw MeshError(path, s.str());
  }
  Key key{path, 1.0, 0, 0};
  std::error_code ec;
  key.fileSize = std::filesystem::file_size(path, ec);
  if (ec) {
    key.fileSize = 0;
  }
  const auto written = std::filesystem::last_write_time(path, ec);
  key.modified = ec ? 0 : static_cast<std::int64_t>(written.time_since_epoch().count());
  Key scaledKey = key;
  scaledKey.scale = scale;

  const auto find = [this](const Key& k) -> std::shared_ptr<const MeshImport> {
    for (auto it = entries_.begin(); it != entries_.end(); ++it) {
      if (it->first == k) {
        entries_.splice(entries_.begin(), entries_, it);
        return entries_.front().second;
      }
    }
    return nullptr;
  };
  const auto keep = [this](const Key& k, std::shared_ptr<const MeshImport> m) {
    entries_.emplace_front(k, std::move(m));
    while (entries_.size() > capacity_) {
      entries_.pop_back();
    }
  };
  std::shared_ptr<const MeshImport> file;
  MeshImporter importer;
  std::shared_future<Imported> other;  // another thread's import
  std::promise<Imported> mine;         // this thread's import
  {
    std::lock_guard lock(mutex_);
    if (auto hit = find(scaledKey)) {
      return hit;
    }
    file = find(key);
    if (!file) {
      const auto running = std::find_if(loading_.begin(), loading_.end(),
                                        [&key](const auto& l) { return l.first == key; });
      if (running != loading_.end()) {
        other = running->second;
      } else {
        ++imports_;
        importer = importer_;
        loading_.emplace_back(key, mine.get_future().share());
      }
    }
  }
  if (!file && other.valid()) {
    // Each waiter throws a MeshError of its own (the exception object is not shared
    // between threads).
    const Imported& r = other.get();
    if (!r.mesh) {
      throw MeshError(path, r.problem);
    }
    file = r.mesh;
  } else if (!file) {
    const auto fail = [this, &key, &mine](std::string problem) {
      mine.set_value(Imported{nullptr, std::move(problem)});
      std::lock_guard lock(mutex_);
      loading_.remove_if([&key](const auto& l) { return l.first == key; });
    };
    try {
      file = std::make_shared<const MeshImport>(importer ? importer(path, 1.0)
                                                         : importMesh(path, 1.0));
    } catch (const Error& e) {
      fail(e.problem());
      throw;
    } catch (const std::exception& e) {
      fail(e.what());
      throw;
    } catch (...) {
      fail("the mesh importer failed");
      throw;
    }
    mine.set_value(Imported{file, {}});
    std::lock_guard lock(mutex_);
    loading_.remove_if([&key](const auto& l) { return l.first == key; });
    keep(key, file);
  }
  if (scale == 1.0) {
    return file;
  }
  auto result = std::make_shared<const MeshImport>(scaled(*file, scale, path));
  std::lock_guard lock(mutex_);
  keep(scaledKey, result);
  return result;
}

void MeshRepository::setImporter(MeshImporter importer) {
  std::lock_guard lock(mutex_);
  importer_ = std::move(importer);
  entries_.clear();
}

int MeshRepository::importCount() const {
  std::lock_guard lock(mutex_);
  return imports_;
}

void MeshRepository::clear() {
  std::lock_guard lock(mutex_);
  entries_.clear();
}

MeshRepository& MeshRepository::global() {
  // Never destroyed: a detached loader thread may still be importing at exit.
  static MeshRepository* const repository = new MeshRepository;
  return *repository;
}

// ---- the worker's bytes -------------------------------------------------------------

namespace {

constexpr std::string_view kOk = "CPMI1";
constexpr std::string_view kError = "CPME1";

template <class T>
void put(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof v);
}

void putString(std::string& out, const std::string& s) {
  put(out, static_cast<std::uint64_t>(s.size()));
  out += s;
}

class Reader {
 public:
  Reader(std::string_view bytes, const std::string& path) : bytes_(bytes), path_(path) {}
  template <class T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, bytes_.data() + at_, sizeof v);
    at_ += sizeof v;
    return v;
  }
  std::uint64_t count(std::size_t elementSize) {
    const auto n = get<std::uint64_t>();
    if (elementSize > 0 && n > (bytes_.size() - at_) / elementSize) {
      fail();
    }
    return n;
  }
  std::string string() {
    const std::uint64_t n = count(1);
    std::string s(bytes_.substr(at_, n));
    at_ += n;
    return s;
  }
  bool done() const { return at_ == bytes_.size(); }
  [[noreturn]] void fail() const {
    throw MeshError(path_, "the mesh importer's answer is malformed");
  }

 private:
  void need(std::size_t n) const {
    if (bytes_.size() - at_ < n) {
      fail();
    }
  }
  std::string_view bytes_;
  const std::string& path_;
  std::size_t at_ = kOk.size();
};

}  // namespace

std::string serializeMeshImport(const MeshImport& m) {
  std::string out(kOk);
  put(out, static_cast<std::uint64_t>(m.mesh.vertices.size()));
  for (const Eigen::Vector3d& v : m.mesh.vertices) {
    put(out, v.x());
    put(out, v.y());
    put(out, v.z());
  }
  put(out, static_cast<std::uint64_t>(m.mesh.triangles.size()));
  for (const Eigen::Vector3i& t : m.mesh.triangles) {
    put(out, t[0]);
    put(out, t[1]);
    put(out, t[2]);
  }
  put(out, m.boundaryEdges);
  put(out, m.nonManifoldEdges);
  put(out, m.degenerateTrianglesRemoved);
  for (int k = 0; k < 3; ++k) {
    put(out, m.bounds.min()[k]);
    put(out, m.bounds.max()[k]);
  }
  put(out, static_cast<std::uint64_t>(m.warnings.size()));
  for (const std::string& w : m.warnings) {
    putString(out, w);
  }
  return out;
}

std::string serializeMeshError(const std::string& message) {
  std::string out(kError);
  putString(out, message);
  return out;
}

MeshImport deserializeMeshImport(std::string_view bytes, const std::string& path) {
  if (bytes.substr(0, kError.size()) == kError) {
    Reader r(bytes, path);
    throw MeshError(path, r.string());
  }
  Reader r(bytes, path);
  if (bytes.substr(0, kOk.size()) != kOk) {
    r.fail();
  }
  MeshImport m;
  const std::uint64_t nv = r.count(3 * sizeof(double));
  m.mesh.vertices.resize(nv);
  for (Eigen::Vector3d& v : m.mesh.vertices) {
    for (int k = 0; k < 3; ++k) {
      v[k] = r.get<double>();
    }
  }
  const std::uint64_t nt = r.count(3 * sizeof(int));
  m.mesh.triangles.resize(nt);
  for (Eigen::Vector3i& t : m.mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      t[k] = r.get<int>();
      if (t[k] < 0 || static_cast<std::uint64_t>(t[k]) >= nv) {
        r.fail();
      }
    }
  }
  m.boundaryEdges = r.get<int>();
  m.nonManifoldEdges = r.get<int>();
  m.degenerateTrianglesRemoved = r.get<int>();
  Eigen::Vector3d lo, hi;
  for (int k = 0; k < 3; ++k) {
    lo[k] = r.get<double>();
    hi[k] = r.get<double>();
  }
  m.bounds = Eigen::AlignedBox3d(lo, hi);
  const std::uint64_t nw = r.count(sizeof(std::uint64_t));
  for (std::uint64_t i = 0; i < nw; ++i) {
    m.warnings.push_back(r.string());
  }
  if (!r.done()) {
    r.fail();
  }
  return m;
}

// ---- the child process --------------------------------------------------------------

namespace {

std::string shortest(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) {
      ::close(fd);
    }
  }
};

}  // namespace

bool useMeshImportWorker(MeshRepository& repository, const std::string& worker,
                         std::chrono::milliseconds timeout) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(worker, ec)) {
    return false;
  }
  repository.setImporter([worker, timeout](const std::string& path, double scale) {
    return importMeshInChildProcess(worker, path, scale, timeout);
  });
  return true;
}

MeshImport importMeshInChildProcess(const std::string& worker, const std::string& path,
                                    double scale, std::chrono::milliseconds timeout,
                                    const MeshLimits& limits) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    throw MeshError(path, std::string("cannot start the mesh importer: ") + std::strerror(errno));
  }
  Fd readEnd{fds[0]};
  Fd writeEnd{fds[1]};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, writeEnd.fd, STDOUT_FILENO);
  std::vector<std::string> args = {worker, path, shortest(scale), std::to_string(limits.maxBytes),
                                   std::to_string(limits.maxFaces)};
  std::vector<char*> argv;
  for (std::string& a : args) {
    argv.push_back(a.data());
  }
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = ::posix_spawn(&pid, worker.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) {
    throw MeshError(path,
                    "cannot start the mesh importer " + worker + ": " + std::strerror(spawned));
  }
  ::close(writeEnd.fd);
  writeEnd.fd = -1;

  std::string answer;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  bool timedOut = false;
  char buf[1 << 16];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      timedOut = true;
      break;
    }
    pollfd p{readEnd.fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 1000)));
    if (ready < 0 && errno == EINTR) {
      continue;
    }
    if (ready <= 0) {
      continue;
    }
    const ssize_t n = ::read(readEnd.fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) {
      continue;
    }
    if (n <= 0) {
      break;  // the child closed its end: done or dead
    }
    answer.append(buf, static_cast<std::size_t>(n));
  }
  if (timedOut) {
    ::kill(pid, SIGKILL);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (timedOut) {
    char seconds[32];
    std::snprintf(seconds, sizeof seconds, "%g", static_cast<double>(timeout.count()) / 1000.0);
    throw MeshError(
        path, std::string("the mesh importer took longer than ") + seconds + " s and was stopped");
  }
  if (WIFSIGNALED(status)) {
    throw MeshError(path, "the mesh importer crashed (signal " + std::to_string(WTERMSIG(status)) +
                              ") reading it; the file was not imported");
  }
  if (!WIFEXITED(status) || (WEXITSTATUS(status) != 0 && WEXITSTATUS(status) != 3)) {
    throw MeshError(path, "the mesh importer failed (exit " +
                              std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + ")");
  }
  return deserializeMeshImport(answer, path);
}

}  // namespace cubeplan::scene
