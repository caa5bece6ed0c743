#include "io/job_trace.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>
#include <string_view>

#include "io/hdf5_result_reader.hpp"
#include "plan/scene_caps.hpp"

namespace sonodem::io {
namespace {

struct TraceAccelerationMismatch : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A coupled job writes, beside each cluster's pulse_velocity, the bubble
// integrator's step-mean wall acceleration (pulse_acceleration, same
// times): the pulse's dU/dt taken from the bubble model rather than from
// differencing. It comes along when the trace is a pulse_velocity and the
// file has it (files written before it existed have none: the table then
// has no acceleration column, which means the same as differencing);
// any other series (the sampled wall_velocity) has none. A pulse_acceleration
// that does not match its velocity sample for sample is a damaged file.
std::vector<double> read_trace_acceleration(const Hdf5ResultReader& reader, const std::string& series,
                                            const SeriesData& velocity) {
  constexpr std::string_view kVelocity = "/pulse_velocity";
  if (series.size() <= kVelocity.size() || !series.ends_with(kVelocity)) return {};
  const std::string name = series.substr(0, series.size() - kVelocity.size()) + "/pulse_acceleration";
  const auto names = reader.series_names();
  if (std::find(names.begin(), names.end(), name) == names.end()) return {};
  SeriesData a = reader.read_series(name);
  if (a.unit != "m/s2") {
    throw TraceAccelerationMismatch(fmt::format("{} has unit '{}' (expected m/s2)", name, a.unit));
  }
  if (a.time_s != velocity.time_s) {
    throw TraceAccelerationMismatch(fmt::format("{} has {} samples at other times than {}'s {}", name,
                                                a.time_s.size(), series, velocity.time_s.size()));
  }
  return std::move(a.value);
}

}  // namespace

std::optional<FieldViolation> resolve_job_trace(v1::Scene& scene, const JobResultLocator& locate,
                                                bool allow_result_file) {
  if (scene.pulse().signal_case() != v1::Pulse::kJobTrace) return std::nullopt;
  const v1::JobTrace trace = scene.pulse().job_trace();
  const std::string series = trace.series().empty() ? "cluster_0001/pulse_velocity" : trace.series();
  std::filesystem::path file;
  std::string source;
  // Capped before any is echoed back in a violation or looked up.
  for (const auto& [field, value] : {std::pair{"pulse.job_trace.job_id", &trace.job_id()},
                                     std::pair{"pulse.job_trace.series", &trace.series()},
                                     std::pair{"pulse.job_trace.result_file", &trace.result_file()}}) {
    if (value->size() > kMaxTableSourceChars / 2 || !valid_utf8(*value)) {
      return FieldViolation{field, fmt::format("{} bytes", value->size()),
                            fmt::format("<= {} characters of UTF-8", kMaxTableSourceChars / 2), ""};
    }
  }
  if (!trace.job_id().empty() && !trace.result_file().empty()) {
    return FieldViolation{"pulse.job_trace", "job_id and result_file", "one of them", ""};
  }
  if (!trace.job_id().empty()) {
    if (!locate) {
      return FieldViolation{"pulse.job_trace.job_id", trace.job_id(), "a result_file (no server here)",
                            "`sonodem run` reads a result file; submit to a server to name a job"};
    }
    std::string why;
    const auto found = locate(trace.job_id(), why);
    if (!found) return FieldViolation{"pulse.job_trace.job_id", trace.job_id(), "a job that SUCCEEDED", why};
    file = *found;
    source = trace.job_id();
  } else if (!trace.result_file().empty()) {
    if (!allow_result_file) {
      return FieldViolation{"pulse.job_trace.result_file", trace.result_file(), "a job_id",
                            "the server reads only its own jobs' results"};
    }
    file = trace.result_file();
    source = trace.result_file();
  } else {
    return FieldViolation{"pulse.job_trace", "empty", "a job_id or a result_file", ""};
  }

  SeriesData data;
  std::vector<double> acceleration;
  try {
    // A job's file is named without the server's data directory; a
    // result_file (`sonodem run`) as the user gave it.
    Hdf5ResultReader reader(file, trace.job_id().empty() ? file.string() : file.filename().string());
    // The length first, from one sample: a long series is refused before
    // it is read (a 5e6-sample trace cost 15 s and 390 MiB, then became a
    // 181 MB scene).
    const std::uint64_t total = reader.read_series(series, 0, 1).total_samples;
    if (total > kMaxTablePoints) {
      return FieldViolation{"pulse.job_trace.series", series, fmt::format("at most {} samples", kMaxTablePoints),
                            fmt::format("it has {}; the trace becomes pulse.table, capped at {} points "
                                        "(admission cap, solver/plan/scene_caps.hpp)",
                                        total, kMaxTablePoints)};
    }
    data = reader.read_series(series);
    acceleration = read_trace_acceleration(reader, series, data);
  } catch (const TraceAccelerationMismatch& e) {
    return FieldViolation{"pulse.job_trace.series", series, "a trace whose pulse_acceleration matches it", e.what()};
  } catch (const std::exception& e) {
    return FieldViolation{"pulse.job_trace.series", series, fmt::format("a series of {}", source), e.what()};
  }
  if (data.unit != "m/s") {
    return FieldViolation{"pulse.job_trace.series", series, "a velocity series (unit m/s)",
                          fmt::format("its unit is '{}'", data.unit)};
  }
  if (data.time_s.size() < 2) {
    return FieldViolation{"pulse.job_trace.series", series, "at least 2 samples",
                          fmt::format("it has {}", data.time_s.size())};
  }
  v1::VelocityTable table;
  for (double t : data.time_s) table.add_time_s(t);
  for (double v : data.value) table.add_velocity_m_s(v);
  for (double a : acceleration) table.add_acceleration_m_s2(a);
  table.set_source(source + ":" + series);
  *scene.mutable_pulse()->mutable_table() = std::move(table);  // replaces the job_trace (one of)
  return std::nullopt;
}

}  // namespace sonodem::io
