#include "store/data_dir_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include <fmt/format.h>

namespace sonodem::store {
namespace {

std::string read_pid(int fd) {
  char buffer[32] = {};
  const ssize_t n = pread(fd, buffer, sizeof buffer - 1, 0);
  std::string pid = n > 0 ? std::string(buffer, static_cast<std::size_t>(n)) : std::string();
  while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
  return pid.empty() ? "unknown" : pid;
}

}  // namespace

DataDirLock::DataDirLock(const std::filesystem::path& data_dir) {
  std::filesystem::create_directories(data_dir);
  const auto path = data_dir / "server.lock";
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw std::runtime_error(
        fmt::format("cannot open the data dir lock {}: {}", path.string(), std::strerror(errno)));
  }
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    const std::string holder = err == EWOULDBLOCK ? read_pid(fd_) : std::string();
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK) {
      throw DataDirInUse(
          fmt::format("data dir {} is in use by sonodem-server pid {}", data_dir.string(), holder));
    }
    throw std::runtime_error(fmt::format("cannot lock {}: {}", path.string(), std::strerror(err)));
  }
  // The pid is for people (and the second server's message), not for the
  // lock. Overwritten in place before truncating, so that on a full disk
  // the page the last pid used is reused; if even that fails the lock still
  // holds and the message says "pid unknown".
  const std::string pid = fmt::format("{}\n", ::getpid());
  if (::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size()) ||
      ::ftruncate(fd_, static_cast<off_t>(pid.size())) != 0) {
    fmt::print(stderr, "sonodem-server: could not write the pid into {}: {} (the lock holds)\n", path.string(),
               std::strerror(errno));
  }
}

DataDirLock::~DataDirLock() {
  // Closing drops the flock; the file stays (removing it would race with a
  // server that opened it and is about to lock it).
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace sonodem::store
