#include "plan/job_limits.hpp"

#include <fmt/format.h>

#include <cmath>

namespace sonodem {
namespace {

std::string gib(double bytes) { return fmt::format("{:.3g} GiB", bytes / 1073741824.0); }
std::string hours(double s) { return fmt::format("{:.3g} h", s / 3600.0); }

// What an over-limit estimate is mostly made of, so the user knows which
// field to change.
std::string memory_why(const CostEstimate& e) {
  std::string why = fmt::format("estimated memory {}", gib(e.memory_bytes));
  if (e.acoustic_cells > 0) why += fmt::format("; {} acoustic cells (numerics.acoustic.grid_spacing_m)", e.acoustic_cells);
  if (e.recorder_bytes > 0) why += fmt::format("; the acoustic-stage recorder {}", gib(e.recorder_bytes));
  if (e.dem_particles > 0) why += fmt::format("; {} particles", e.dem_particles);
  return why;
}

std::string wall_why(const CostEstimate& e) {
  return fmt::format("estimated wall time {} on {} thread(s): acoustic {}, bubbles {}, single bubble {}, DEM {}",
                     hours(e.total_wall_s), e.threads, hours(e.acoustic_wall_s), hours(e.bubble_wall_s),
                     hours(e.single_bubble_wall_s), hours(e.dem_wall_s));
}

std::string output_why(const CostEstimate& e) {
  std::string why = fmt::format("estimated result file {}", gib(e.output_bytes));
  if (e.field_frame_bytes > 0) why += fmt::format("; field snapshots {} (outputs.field_snapshot_times_s)", gib(e.field_frame_bytes));
  if (e.particle_frame_bytes > 0) why += fmt::format("; particle snapshots {} (outputs.snapshot_times_s)", gib(e.particle_frame_bytes));
  return why;
}

}  // namespace

FieldViolations check_job_limits(const CostEstimate& e, const JobLimits& limits) {
  FieldViolations out;
  // !(x <= limit) also refuses a NaN estimate.
  if (!(e.memory_bytes <= limits.memory_bytes.value)) {
    out.push_back({"cost_estimate.memory_bytes", gib(e.memory_bytes),
                   fmt::format("<= {} ({})", gib(limits.memory_bytes.value), limits.memory_bytes.option),
                   memory_why(e)});
  }
  if (!(e.total_wall_s <= limits.wall_s.value)) {
    out.push_back({"cost_estimate.total_wall_s", hours(e.total_wall_s),
                   fmt::format("<= {} ({})", hours(limits.wall_s.value), limits.wall_s.option), wall_why(e)});
  }
  if (!(e.output_bytes <= limits.output_bytes.value)) {
    out.push_back({"cost_estimate.output_bytes", gib(e.output_bytes),
                   fmt::format("<= {} ({})", gib(limits.output_bytes.value), limits.output_bytes.option),
                   output_why(e)});
  }
  return out;
}

}  // namespace sonodem
