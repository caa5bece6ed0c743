#include "io/attempt_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "io/xdmf_sidecar.hpp"

namespace sonodem::io {
namespace {

void fsync_or_throw(const std::filesystem::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error(fmt::format("open {}: {}", path.string(), std::strerror(errno)));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) throw std::runtime_error(fmt::format("fsync {}: {}", path.string(), std::strerror(err)));
}

std::filesystem::path sidecar_of(const std::filesystem::path& h5) { return h5.string() + ".xdmf"; }

}  // namespace

std::filesystem::path attempt_path(const std::filesystem::path& result_file, int attempt) {
  // stem + ".attempt-N" + extension + ".partial": still starts with the job
  // id (the id high-water scan counts it) and never ends in ".h5".
  const std::string name = fmt::format("{}.attempt-{}{}.partial", result_file.stem().string(), attempt,
                                       result_file.extension().string());
  return result_file.parent_path() / name;
}

void publish_attempt(const std::filesystem::path& attempt_file, const std::filesystem::path& result_file) {
  fsync_or_throw(attempt_file, O_RDONLY);
  if (::rename(attempt_file.c_str(), result_file.c_str()) != 0) {
    throw std::runtime_error(fmt::format("rename {} to {}: {}", attempt_file.string(),
                                         result_file.filename().string(), std::strerror(errno)));
  }
  fsync_or_throw(result_file.parent_path().empty() ? "." : result_file.parent_path(), O_RDONLY | O_DIRECTORY);
  // The sidecar names its HDF5 file; the attempt's named the .partial.
  std::error_code ec;
  if (std::filesystem::remove(sidecar_of(attempt_file), ec)) write_xdmf_sidecar(result_file);
}

void drop_attempt(const std::filesystem::path& attempt_file) {
  std::error_code ec;
  std::filesystem::remove(attempt_file, ec);
  std::filesystem::remove(sidecar_of(attempt_file), ec);
}

std::vector<std::filesystem::path> leftover_attempts(const std::filesystem::path& data_dir) {
  std::vector<std::filesystem::path> out;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(data_dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.ends_with(".partial") || name.ends_with(".partial.xdmf")) out.push_back(entry.path());
  }
  return out;
}

std::uintmax_t free_bytes(const std::filesystem::path& path) {
  std::error_code ec;
  const auto info = std::filesystem::space(path, ec);
  // Unknown is not "full": a failed question must not stop all work.
  return ec ? UINTMAX_MAX : info.available;
}

}  // namespace sonodem::io
