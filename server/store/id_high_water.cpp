#include "store/id_high_water.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include <fmt/format.h>

#include "store/job_store.hpp"

namespace sonodem::store {
namespace {

constexpr const char* kFileName = "job-ids.high-water";

[[noreturn]] void fail(const std::string& what, int err) {
  throw StoreError(fmt::format("job id high-water mark: {}: {}", what, std::strerror(err)),
                   err == ENOSPC ? StoreError::Kind::kDiskFull : StoreError::Kind::kUnwritable);
}

void fsync_path(const std::filesystem::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) fail(fmt::format("open {}", path.string()), errno);
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) fail(fmt::format("fsync {}", path.string()), err);
}

}  // namespace

std::int64_t read_id_high_water(const std::filesystem::path& data_dir) {
  const auto path = data_dir / kFileName;
  std::ifstream in(path);
  if (!in) return 0;
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  std::int64_t value = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc() || end != s.data() + s.size() || value < 0) {
    throw StoreError(fmt::format("job id high-water mark {} holds '{}', not a job number; fix or remove it "
                                 "(removing it lets ids restart after the highest result file)",
                                 path.string(), s.substr(0, 40)));
  }
  return value;
}

void write_id_high_water(const std::filesystem::path& data_dir, std::int64_t seq) {
  const auto path = data_dir / kFileName;
  const auto tmp = data_dir / (std::string(kFileName) + ".tmp");
  const std::string text = fmt::format("{}\n", seq);
  {
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) fail(fmt::format("create {}", tmp.string()), errno);
    const ssize_t n = ::write(fd, text.data(), text.size());
    const int write_err = errno;
    const int sync_rc = n == static_cast<ssize_t>(text.size()) ? ::fsync(fd) : -1;
    const int sync_err = errno;
    ::close(fd);
    if (n != static_cast<ssize_t>(text.size())) fail(fmt::format("write {}", tmp.string()), n < 0 ? write_err : ENOSPC);
    if (sync_rc != 0) fail(fmt::format("fsync {}", tmp.string()), sync_err);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) fail(fmt::format("rename to {}", path.string()), errno);
  fsync_path(data_dir, O_RDONLY | O_DIRECTORY);
}

std::int64_t highest_result_file_seq(const std::filesystem::path& data_dir) {
  std::int64_t highest = 0;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(data_dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (!name.starts_with("job-")) continue;
    std::int64_t seq = 0;
    const char* begin = name.data() + 4;
    const auto [end, err] = std::from_chars(begin, name.data() + name.size(), seq);
    if (err == std::errc() && end != begin && seq > highest) highest = seq;
  }
  return highest;
}

}  // namespace sonodem::store
