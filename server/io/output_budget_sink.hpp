// The per-job output cap at run time (--max-job-output-gib): a sink in
// front of the result file that counts the bytes of every appended sample
// and frame, and stops the run with a SolverError naming the limit when
// the next batch would pass it. Admission refuses scenes whose estimate is
// over the cap already; this holds a run the estimate got wrong.
#pragma once

#include <cstdint>
#include <string>

#include "core/result_sink.hpp"
#include "plan/job_limits.hpp"

namespace sonodem::io {

class OutputBudgetSink final : public ResultSink {
 public:
  OutputBudgetSink(ResultSink& target, JobLimit limit) : target_(target), limit_(std::move(limit)) {}

  SeriesId declare_series(const std::string& group, const std::string& name, const std::string& unit) override {
    return target_.declare_series(group, name, unit);
  }
  SeriesId declare_frames(const std::string& group, const std::string& name, const std::string& unit,
                          std::size_t particles, std::size_t components, FrameType type) override {
    return target_.declare_frames(group, name, unit, particles, components, type);
  }
  SeriesId declare_field(const std::string& name, const std::string& unit, std::size_t rows,
                         std::size_t columns) override {
    return target_.declare_field(name, unit, rows, columns);
  }
  void set_field_grid(std::span<const double> r_m, std::span<const double> z_m) override {
    target_.set_field_grid(r_m, z_m);
  }
  void set_effects(const std::vector<std::string>& effects) override { target_.set_effects(effects); }
  void begin() override { target_.begin(); }
  void append(SeriesId series, std::span<const double> time_s, std::span<const double> value) override;
  void append_frame(SeriesId frames, std::int64_t step, double time_s, std::span<const double> values) override;
  void append_frame_int(SeriesId frames, std::int64_t step, double time_s,
                        std::span<const std::int32_t> values) override;
  void flush() override { target_.flush(); }
  void finish(const RunReport& report, const std::string& error) override { target_.finish(report, error); }

  double bytes_written() const { return bytes_; }

 private:
  // Counts `bytes` at simulated time t, or throws before anything is written.
  void charge(double bytes, double t);

  ResultSink& target_;
  JobLimit limit_;
  double bytes_ = 0;
};

}  // namespace sonodem::io
