// One server per data dir: an exclusive flock on DATA_DIR/server.lock,
// held for the process's lifetime, with the holder's pid in the file. Two
// servers on one data dir would both run the same job, lose cancels and
// write one result file twice; the second one refuses to start instead.
//
// flock, not the file's existence: the kernel drops the lock when the
// holder dies (kill -9 included), so a stale file never blocks a restart.
#pragma once

#include <filesystem>
#include <stdexcept>

namespace sonodem::store {

class DataDirInUse : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class DataDirLock {
 public:
  // Creates the directory if needed and takes the lock; throws DataDirInUse
  // ("data dir X is in use by sonodem-server pid N") when another process
  // holds it, std::runtime_error when the lock file cannot be opened.
  explicit DataDirLock(const std::filesystem::path& data_dir);
  ~DataDirLock();
  DataDirLock(const DataDirLock&) = delete;
  DataDirLock& operator=(const DataDirLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace sonodem::store
