// Reads a result file written by Hdf5ResultWriter: a finished one (opened
// plainly), or one a writer still has open or left open when it was killed
// (opened in SWMR read mode, with few metadata read retries). Readers may be
// used from many threads at once, on one file or several; a damaged file
// fails each call with ResultFileDamaged at once (no retry loop).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace sonodem::io {

class ResultFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The file is there but HDF5 cannot read it: damaged or truncated metadata
// (or not HDF5 at all). The server answers DATA_LOSS.
class ResultFileDamaged : public ResultFileError {
 public:
  using ResultFileError::ResultFileError;
};

struct DatasetSummary {
  std::string path;                 // /observables/bubble/radius/value
  std::vector<std::uint64_t> shape;
  std::string dtype;                // "float64", "int64", "string", ...
  std::string unit;                 // the "unit" attribute, or empty
};

struct SeriesData {
  std::string name;                 // "bubble/radius"
  std::string unit;
  std::vector<double> time_s;
  std::vector<double> value;
  std::uint64_t total_samples = 0;
};

// Per-particle snapshot frames (/particles/<group>/<name>). values holds
// frames x particles x components entries, row-major (frame, then particle,
// then component); int32 frames are converted to double (exactly).
struct FrameData {
  std::string name;                 // "dem/position"
  std::string unit;
  std::string dtype;                // dtype of the stored value: "float64", "int32"
  std::uint64_t particles = 0;
  std::uint64_t components = 0;
  std::vector<std::int64_t> steps;
  std::vector<double> times;        // s
  std::vector<double> values;
  std::uint64_t total_frames = 0;   // in the file, whatever window was read
};

class Hdf5ResultReader {
 public:
  // Throws ResultFileError when the file is missing or not a result file,
  // ResultFileDamaged when it cannot be read. display_name names the file
  // in every message (default: the path): the server gives the file's name
  // so that no message shows its data directory.
  explicit Hdf5ResultReader(const std::filesystem::path& path, std::string display_name = {});
  ~Hdf5ResultReader();
  Hdf5ResultReader(const Hdf5ResultReader&) = delete;
  Hdf5ResultReader& operator=(const Hdf5ResultReader&) = delete;

  // Every dataset in the file, depth first, sorted by path.
  std::vector<DatasetSummary> datasets() const;
  // Names of the time series, "group/name", sorted.
  std::vector<std::string> series_names() const;
  // name: "group/name" or "/observables/group/name". Samples
  // [offset, offset + limit), limit 0 = to the end. Throws ResultFileError
  // (message names the series and lists the valid ones) if absent.
  SeriesData read_series(const std::string& name, std::uint64_t offset = 0,
                         std::uint64_t limit = 0) const;
  // Names of the per-particle frame arrays, "group/name", sorted.
  std::vector<std::string> frame_names() const;
  // name: "group/name" or "/particles/group/name". Frames
  // [offset, offset + limit), limit 0 = to the end. Throws ResultFileError
  // (message names the frames and lists the valid ones) if absent. A file
  // left by a killed writer holds every flushed frame; a frame appended
  // after the last flush may be missing or read as fill (NaN, or INT32_MIN
  // for int32 frames).
  FrameData read_frames(const std::string& name, std::uint64_t offset = 0,
                        std::uint64_t limit = 0) const;
  // Field snapshots (/fields/<name>), as FrameData with particles = rows (z)
  // and components = columns (r).
  std::vector<std::string> field_names() const;
  // /fields/grid: column (r) and row (z) coordinates; empty if absent.
  std::pair<std::vector<double>, std::vector<double>> field_grid() const;
  FrameData read_field(const std::string& name, std::uint64_t offset = 0, std::uint64_t limit = 0) const;
  std::string scene_json() const;
  std::vector<std::string> effects() const;
  // The attributes of /parameters/run as text; empty if the run did not
  // finish (a partial file).
  std::map<std::string, std::string> run_info() const;

 private:
  std::vector<std::string> frame_names_under(const char* root) const;
  FrameData read_frames_under(const char* root, const std::string& name, std::uint64_t offset,
                              std::uint64_t limit) const;
  long long file_;  // hid_t, kept out of the header
  bool swmr_ = false;  // opened in SWMR read mode: a writer has or had it open
  std::string path_;   // as opened; replaced by name_ in HDF5's messages
  std::string name_;   // the file in messages
  // Shared by every reader of this file in the process, held across each
  // call (hdf5_result_reader.cpp, lock_of_file, says why).
  std::shared_ptr<std::recursive_mutex> file_lock_;
};

}  // namespace sonodem::io
