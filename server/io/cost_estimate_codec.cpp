#include "io/cost_estimate_codec.hpp"

#include <algorithm>

namespace sonodem::io {

v1::CostEstimate to_proto(const CostEstimate& e, const std::vector<ExpectedError>& errors) {
  v1::CostEstimate m;
  m.set_acoustic_cells(e.acoustic_cells);
  m.set_acoustic_steps(e.acoustic_steps);
  m.set_acoustic_time_step_s(e.acoustic_time_step_s);
  m.set_bubble_cells(e.bubble_cells);
  m.set_bubble_substeps(e.bubble_substeps);
  m.set_single_bubble_steps(e.single_bubble_steps);
  m.set_dem_particles(e.dem_particles);
  m.set_dem_contacts(e.dem_contacts);
  m.set_dem_clusters(e.dem_clusters);
  m.set_dem_systems(e.dem_systems);
  m.set_dem_steps(e.dem_steps);
  m.set_dem_time_step_s(e.dem_time_step_s);
  m.set_memory_bytes(e.memory_bytes);
  m.set_output_bytes(e.output_bytes);
  m.set_threads(e.threads);
  m.set_acoustic_wall_s(e.acoustic_wall_s);
  m.set_bubble_wall_s(e.bubble_wall_s);
  m.set_single_bubble_wall_s(e.single_bubble_wall_s);
  m.set_dem_wall_s(e.dem_wall_s);
  m.set_total_wall_s(e.total_wall_s);
  for (const auto& note : e.notes) m.add_notes(note);
  for (const auto& x : errors) {
    auto* out = m.add_expected_errors();
    out->set_knob(x.knob);
    out->set_setting(x.setting);
    out->set_error(x.error);
    out->set_measure(x.measure);
  }
  return m;
}

void accumulate(v1::CostEstimate& a, const v1::CostEstimate& b) {
  a.set_acoustic_cells(a.acoustic_cells() + b.acoustic_cells());
  a.set_acoustic_steps(a.acoustic_steps() + b.acoustic_steps());
  a.set_bubble_cells(a.bubble_cells() + b.bubble_cells());
  a.set_bubble_substeps(a.bubble_substeps() + b.bubble_substeps());
  a.set_single_bubble_steps(a.single_bubble_steps() + b.single_bubble_steps());
  a.set_dem_particles(a.dem_particles() + b.dem_particles());
  a.set_dem_contacts(a.dem_contacts() + b.dem_contacts());
  a.set_dem_clusters(a.dem_clusters() + b.dem_clusters());
  a.set_dem_systems(a.dem_systems() + b.dem_systems());
  a.set_dem_steps(a.dem_steps() + b.dem_steps());
  a.set_memory_bytes(std::max(a.memory_bytes(), b.memory_bytes()));
  a.set_output_bytes(a.output_bytes() + b.output_bytes());
  a.set_threads(std::max(a.threads(), b.threads()));
  a.set_acoustic_wall_s(a.acoustic_wall_s() + b.acoustic_wall_s());
  a.set_bubble_wall_s(a.bubble_wall_s() + b.bubble_wall_s());
  a.set_single_bubble_wall_s(a.single_bubble_wall_s() + b.single_bubble_wall_s());
  a.set_dem_wall_s(a.dem_wall_s() + b.dem_wall_s());
  a.set_total_wall_s(a.total_wall_s() + b.total_wall_s());
  if (a.acoustic_time_step_s() == 0) a.set_acoustic_time_step_s(b.acoustic_time_step_s());
  if (a.dem_time_step_s() == 0) a.set_dem_time_step_s(b.dem_time_step_s());
  for (const auto& note : b.notes()) {
    if (std::find(a.notes().begin(), a.notes().end(), note) == a.notes().end()) a.add_notes(note);
  }
  for (const auto& err : b.expected_errors()) {
    const bool known = std::any_of(a.expected_errors().begin(), a.expected_errors().end(), [&](const auto& e) {
      return e.knob() == err.knob() && e.setting() == err.setting();
    });
    if (!known) *a.add_expected_errors() = err;
  }
}

}  // namespace sonodem::io
