// Writes one job's results to an HDF5 file as the run goes (H5MD-style
// layout, see README "Result layout"):
//
//   /h5md                         attrs version = [1, 1], creator = "sonodem"
//   /parameters/scene             the scene as JSON text (scalar string)
//   /parameters/effects           the effects that ran (1-D strings)
//   /parameters/run               written by finish(): attrs status,
//                                 error, sim_time_reached_s, warnings,
//                                 stage_wall_time_s.<stage>, summary.<key>
//   /observables/<group>/<name>/time   float64 [n], unit "s"
//   /observables/<group>/<name>/value  float64 [n], attr unit
//   /particles/<group>/<name>/{step,time,value}  per-particle snapshots
//   /fields/<name>/{step,time,value}             field snapshots [frames, rows, cols]
//   /fields/grid/{r_m,z_m}                       their grid; finish() also writes
//                                                <file>.xdmf so ParaView opens them
//   /particles/<group>/<name>/step     int64 [frames]
//   /particles/<group>/<name>/time     float64 [frames], unit "s"
//   /particles/<group>/<name>/value    float64 or int32
//                                      [frames, particles, components],
//                                      attr unit
//
// Crash safety: after begin() the file is in SWMR (single writer, multiple
// readers) mode and every flush() leaves it readable by a reader opening
// with SWMR read, even if the process is killed later (kill -9): the
// ordering of metadata writes in SWMR mode guarantees that. Appends are
// buffered and written at most every flush_interval_s (or when the buffer
// is large), so the writer is cheap to call often. Frames (rare, large) are
// written to the file when appended, without a copy, and made durable like
// the series: by flush() or once flush_interval_s has passed.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/result_sink.hpp"

namespace sonodem::io {

class Hdf5ResultWriter final : public ResultSink {
 public:
  // Creates (truncates) the file and writes /h5md and /parameters/scene.
  Hdf5ResultWriter(const std::filesystem::path& path, const std::string& scene_json,
                   double flush_interval_s = 0.5);
  ~Hdf5ResultWriter() override;  // closes the file (finish() not required)
  Hdf5ResultWriter(const Hdf5ResultWriter&) = delete;
  Hdf5ResultWriter& operator=(const Hdf5ResultWriter&) = delete;

  SeriesId declare_series(const std::string& group, const std::string& name,
                          const std::string& unit) override;
  // Throws std::logic_error after begin(), std::invalid_argument for a bad
  // or repeated group/name or components == 0 (particles may be 0).
  SeriesId declare_frames(const std::string& group, const std::string& name,
                          const std::string& unit, std::size_t particles,
                          std::size_t components, FrameType type) override;
  SeriesId declare_field(const std::string& name, const std::string& unit, std::size_t rows,
                         std::size_t columns) override;
  void set_field_grid(std::span<const double> r_m, std::span<const double> z_m) override;
  void set_effects(const std::vector<std::string>& effects) override;
  void begin() override;
  void append(SeriesId series, std::span<const double> time_s,
              std::span<const double> value) override;
  // Both throw std::invalid_argument for an unknown frames id, a values size
  // other than particles * components, or the wrong call for the declared
  // type (append_frame for kFloat64, append_frame_int for kInt32).
  void append_frame(SeriesId frames, std::int64_t step, double time_s,
                    std::span<const double> values) override;
  void append_frame_int(SeriesId frames, std::int64_t step, double time_s,
                        std::span<const std::int32_t> values) override;
  void flush() override;
  // Flushes, leaves SWMR mode (closes and reopens the file) and writes
  // /parameters/run. error empty = the run ended normally.
  void finish(const RunReport& report, const std::string& error) override;

 private:
  SeriesId declare_frames_at(const std::string& root, const std::string& group, const std::string& name,
                             const std::string& unit, std::size_t particles, std::size_t components,
                             FrameType type);
  struct Impl;
  Impl* impl_;
};

}  // namespace sonodem::io
