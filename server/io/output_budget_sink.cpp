#include "io/output_budget_sink.hpp"

#include <fmt/format.h>

#include "core/solver_error.hpp"

namespace sonodem::io {

void OutputBudgetSink::charge(double bytes, double t) {
  if (bytes_ + bytes > limit_.value) {
    throw SolverError(fmt::format("the result file would pass the per-job output limit of {:.3g} GiB ({}): {:.3g} "
                                  "GiB written, the next batch {:.3g} MiB; the run was stopped",
                                  limit_.value / 1073741824.0, limit_.option, bytes_ / 1073741824.0,
                                  bytes / 1048576.0),
                      t);
  }
  bytes_ += bytes;
}

void OutputBudgetSink::append(SeriesId series, std::span<const double> time_s, std::span<const double> value) {
  charge(8.0 * static_cast<double>(time_s.size() + value.size()), time_s.empty() ? 0.0 : time_s.front());
  target_.append(series, time_s, value);
}

void OutputBudgetSink::append_frame(SeriesId frames, std::int64_t step, double time_s,
                                    std::span<const double> values) {
  charge(16.0 + 8.0 * static_cast<double>(values.size()), time_s);
  target_.append_frame(frames, step, time_s, values);
}

void OutputBudgetSink::append_frame_int(SeriesId frames, std::int64_t step, double time_s,
                                        std::span<const std::int32_t> values) {
  charge(16.0 + 4.0 * static_cast<double>(values.size()), time_s);
  target_.append_frame_int(frames, step, time_s, values);
}

}  // namespace sonodem::io
