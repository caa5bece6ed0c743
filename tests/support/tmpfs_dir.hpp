// A small tmpfs mounted on a fresh temporary directory, for tests of a full
// disk: filled to the last byte with fill(), emptied again with unfill().
// Mounting needs root (or CAP_SYS_ADMIN); mounted() says whether it worked
// and why_not() why it did not, for GTEST_SKIP.
#pragma once

#include <fcntl.h>
#include <stdlib.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

namespace sonodem::test_support {

class TmpfsDir {
 public:
  explicit TmpfsDir(std::size_t size_mib) {
    std::string pattern = (std::filesystem::temp_directory_path() / "sonodem-tmpfs-XXXXXX").string();
    if (!mkdtemp(pattern.data())) {
      why_not_ = std::string("mkdtemp: ") + std::strerror(errno);
      return;
    }
    path_ = pattern;
    const std::string options = "size=" + std::to_string(size_mib) + "m";
    if (::mount("tmpfs", path_.c_str(), "tmpfs", 0, options.c_str()) != 0) {
      why_not_ = std::string("mount -t tmpfs: ") + std::strerror(errno) + " (needs root or CAP_SYS_ADMIN)";
      return;
    }
    mounted_ = true;
  }
  ~TmpfsDir() {
    // Lazy: a server process that still has files open cannot block it.
    if (mounted_) ::umount2(path_.c_str(), MNT_DETACH);
    std::error_code ec;
    if (!path_.empty()) std::filesystem::remove(path_, ec);
  }
  TmpfsDir(const TmpfsDir&) = delete;
  TmpfsDir& operator=(const TmpfsDir&) = delete;

  bool mounted() const { return mounted_; }
  const std::string& why_not() const { return why_not_; }
  const std::filesystem::path& path() const { return path_; }

  // Writes filler files until the file system refuses even one byte.
  void fill() {
    const int fd = ::open((path_ / ("filler-" + std::to_string(fillers_++))).c_str(),
                          O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) return;  // not even an inode: full already
    std::vector<char> block(1 << 16, 'x');
    for (std::size_t chunk = block.size(); chunk > 0; chunk /= 2) {
      while (::write(fd, block.data(), chunk) == static_cast<ssize_t>(chunk)) {
      }
    }
    ::close(fd);
  }
  void unfill() {
    std::error_code ec;
    for (int i = 0; i < fillers_; ++i) std::filesystem::remove(path_ / ("filler-" + std::to_string(i)), ec);
    fillers_ = 0;
  }

 private:
  std::filesystem::path path_;
  bool mounted_ = false;
  std::string why_not_;
  int fillers_ = 0;
};

}  // namespace sonodem::test_support
