// Job ids are never handed out twice, even when jobs.sqlite is deleted and
// created again: the highest seq ever used is also kept outside the
// database, in DATA_DIR/job-ids.high-water (a decimal number, replaced
// atomically), and the result files already in the data dir count too. A
// reused id would name another job's result file, and the new run would
// overwrite it.
#pragma once

#include <cstdint>
#include <filesystem>

namespace sonodem::store {

// The file's value, 0 if it does not exist; throws StoreError if it exists
// but does not hold a number (better to stop than to guess low).
std::int64_t read_id_high_water(const std::filesystem::path& data_dir);

// Writes the value durably (temporary file, fsync, rename, fsync of the
// directory). Throws StoreError (kind kDiskFull for ENOSPC) on failure.
void write_id_high_water(const std::filesystem::path& data_dir, std::int64_t seq);

// The highest N among the data dir's files named job-NNNNNN* (result files,
// their attempts and sidecars); 0 if none.
std::int64_t highest_result_file_seq(const std::filesystem::path& data_dir);

}  // namespace sonodem::store
