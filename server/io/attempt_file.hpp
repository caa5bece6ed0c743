// Each attempt at a job writes its own file, renamed to the job's result
// file name only when the attempt has ended: a reader never sees a
// half-written file under the final name, an attempt killed midway never
// replaces (or truncates) a finished file, and the final name is never
// opened for writing.
//
//   job-000007.h5                      the result (after an attempt ended)
//   job-000007.attempt-2.h5.partial    attempt 2 while it runs
//
// A .partial file that exists while no server runs was left by a killed
// attempt; the server removes them at start (the job runs again anyway, and
// a crash loop must not fill the disk with them).
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

namespace sonodem::io {

// "dir/job-000007.h5", 2 -> "dir/job-000007.attempt-2.h5.partial".
std::filesystem::path attempt_path(const std::filesystem::path& result_file, int attempt);

// Makes the attempt's file durable (fsync) and renames it to `result_file`
// (atomic within the directory; fsync of the directory). An existing file of
// that name (an earlier attempt whose end the store did not record) is
// replaced by the rename, never truncated: readers holding it open keep
// reading it whole. Its XDMF sidecar, if the attempt wrote one, is written
// again for the final name. Throws std::runtime_error (with the errno's
// text) on failure; the attempt's file is then left where it was.
void publish_attempt(const std::filesystem::path& attempt_file, const std::filesystem::path& result_file);

// Removes the attempt's file and its sidecar, if any (never throws).
void drop_attempt(const std::filesystem::path& attempt_file);

// The data dir's *.partial files (and their sidecars).
std::vector<std::filesystem::path> leftover_attempts(const std::filesystem::path& data_dir);

// Bytes available to this process on the file system holding `path`
// (statvfs's f_bavail); the largest value when it cannot be asked.
std::uintmax_t free_bytes(const std::filesystem::path& path);

}  // namespace sonodem::io
