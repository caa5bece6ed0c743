// Where a run puts its results. The solver writes through this interface
// and knows nothing of the file format; the server and the CLI pass an HDF5
// writer (server/io/hdf5_result_writer), tests pass an in-memory sink.
//
// Protocol: declare every series and the effects first, then begin(), then
// append() as the run goes, then finish(). All declarations come before
// begin() because the HDF5 writer switches to single-writer/multi-reader
// mode there, after which no new dataset may be created.
//
// One virtual call per appended batch, never per particle or per pair.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

namespace sonodem {

using SeriesId = std::size_t;

// What the run reports at its end (also recorded in the result file).
struct RunReport {
  std::vector<std::string> effects;   // "slot=model", what ran
  std::vector<std::string> warnings;  // e.g. a model that left its valid range
  std::map<std::string, double> stage_wall_time_s;
  std::map<std::string, double> summary;  // e.g. bubble.radius_max_m
  bool cancelled = false;
  double sim_time_reached_s = 0.0;
};

class ResultSink {
 public:
  virtual ~ResultSink() = default;

  // A time series, stored as /observables/<group>/<name>/{time,value}.
  virtual SeriesId declare_series(const std::string& group, const std::string& name,
                                  const std::string& unit) = 0;
  // A per-particle snapshot array, stored H5MD-style as
  // /particles/<group>/<name>/{step,time,value}: value has shape
  // [frames, particles, components] (components 1 for a scalar such as a
  // sub-cluster label). Frames are appended with append_frame.
  enum class FrameType { kFloat64, kInt32 };
  virtual SeriesId declare_frames(const std::string& group, const std::string& name,
                                  const std::string& unit, std::size_t particles,
                                  std::size_t components, FrameType type) = 0;

  // A field snapshot array on the acoustic grid, stored as
  // /fields/<name>/{step,time,value} with value [frames, rows, columns]
  // (rows along z, columns along r). Frames go through append_frame.
  virtual SeriesId declare_field(const std::string& name, const std::string& unit, std::size_t rows,
                                 std::size_t columns) = 0;

  // The coordinates of the field grid's columns (r) and rows (z) [m], once,
  // before begin(): /fields/grid/{r_m,z_m}, and the XDMF sidecar's mesh.
  virtual void set_field_grid(std::span<const double> r_m, std::span<const double> z_m) = 0;

  // The effects that will run (/parameters/effects).
  virtual void set_effects(const std::vector<std::string>& effects) = 0;
  virtual void begin() = 0;
  // Appends samples; time and value have equal length. The sink may buffer.
  virtual void append(SeriesId series, std::span<const double> time_s,
                      std::span<const double> value) = 0;
  // One frame: values has particles * components entries (row-major),
  // as float64 or, for kInt32 frames, int32 through append_frame_int.
  virtual void append_frame(SeriesId frames, std::int64_t step, double time_s,
                            std::span<const double> values) = 0;
  virtual void append_frame_int(SeriesId frames, std::int64_t step, double time_s,
                                std::span<const std::int32_t> values) = 0;
  // Makes everything appended so far durable (readable after a crash).
  virtual void flush() = 0;
  // The run ended (succeeded, cancelled, or failed when error is non-empty).
  virtual void finish(const RunReport& report, const std::string& error) = 0;
};

}  // namespace sonodem
