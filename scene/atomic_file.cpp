#include "scene/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <vector>

namespace cubeplan::scene {

namespace fs = std::filesystem;

void writeFileAtomically(const std::string& path, std::string_view text) {
  const fs::path target = fs::absolute(fs::path(path)).lexically_normal();
  const fs::path dir = target.parent_path();
  // mkstemp replaces the six trailing template characters with a unique suffix.
  std::string tmpl =
      (dir / ("." + target.filename().string() + ".tmp." + std::string(6, 'X'))).string();
  std::vector<char> buf(tmpl.begin(), tmpl.end());
  buf.push_back('\0');
  const int fd = ::mkstemp(buf.data());
  if (fd < 0) {
    const int err = errno;
    throw FileWriteError(path, std::string("cannot create a temporary file in ") + dir.string() +
                                   ": " + std::strerror(err));
  }
  const std::string tmp(buf.data());
  auto abandon = [&](const std::string& what, int err) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw FileWriteError(path, what + ": " + std::strerror(err));
  };
  struct stat st {};
  const mode_t mode = ::stat(target.c_str(), &st) == 0 ? (st.st_mode & 07777) : 0644;
  if (::fchmod(fd, mode) != 0) {
    abandon("cannot set the permissions of " + tmp, errno);
  }
  const char* p = text.data();
  std::size_t left = text.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) {
        continue;
      }
      abandon("cannot write " + tmp, errno);
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    abandon("cannot flush " + tmp, errno);
  }
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw FileWriteError(path, "cannot close " + tmp + ": " + std::strerror(err));
  }
  if (::rename(tmp.c_str(), target.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw FileWriteError(path, "cannot rename " + tmp + " into place: " + std::strerror(err));
  }
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    (void)::fsync(dfd);  // make the rename durable; a failure here loses nothing written
    ::close(dfd);
  }
}

}  // namespace cubeplan::scene
