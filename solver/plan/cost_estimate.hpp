// What a scene will cost before it runs: the work it asks for (acoustic
// cells and steps, bubble sub-steps, DEM particles, contacts and steps),
// the memory it needs, and a predicted wall time from per-unit costs
// measured on the project's machine.
//
// The per-unit costs are named constants below, each measured by
// `sonodem-study accuracy --knob calibration` (bench/study/study_knobs.cpp)
// and kept in study_tables.generated.hpp; the study also prints how far
// this model's prediction is from the measured wall time of its
// calibration runs. The work counts are exact where they
// follow from the scene (cells, steps, particles, initial contacts); the
// bubble sub-steps are rough (they depend on how violently the bubbles
// collapse, which only the run knows), and contacts are those at t = 0
// (an upper bound once a cluster breaks up). Take the wall time as a guide
// to within a factor of about 2.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "plan/study_tables.generated.hpp"
#include "scene/scene.hpp"

namespace sonodem {

// Measured by `sonodem-study accuracy` (its knob "calibration", full run,
// one thread; Release build with -march=native) on the project's machine:
// 2 cores of an AMD EPYC, Debian 12, shared with other engineers' builds
// while measured (two full runs a few minutes apart differed by up to
// 1.8x, the contact cost most; take them as +-50%). The numbers are in
// study_tables.generated.hpp (study_tables::kCostsSource says which run
// measured them).
struct CostCoefficients {
  // Acoustic wave update (no bubbles), per melt cell and step, order 6 on
  // the 1 mm crucible (orders 2 and 4 are as fast: the update is
  // memory-bound; on grids below ~5000 cells per-step overheads add ~2x).
  double wave_leapfrog_ns_per_cell_step = study_tables::kWaveLeapfrogNsPerCellStep;
  double wave_rk4_ns_per_cell_step = study_tables::kWaveRk4NsPerCellStep;
  // The bubbles of the acoustic stage, per Runge-Kutta-Merson sub-step of
  // one cell, and how many sub-steps a cell takes per acoustic step beyond
  // the max(1, ceil(dt / max_step_s)) it always takes (the collapses'; the
  // paper's crucible at 1 mm over 60 us, 5 um tip amplitude, R0 = 10 um,
  // RP, rtol 1e-8; rough: it grows with the drive, the simulated time and
  // a finer grid, whose cells under the tip collapse harder).
  double bubble_ns_per_substep = study_tables::kBubbleNsPerSubstep;
  double bubble_collapse_factor = study_tables::kBubbleCollapseFactor;
  // The single-bubble stage: per Runge-Kutta-Merson step (accepted or
  // rejected), and steps per max_step_s of simulated time (the main job:
  // 0.15 MPa, 10 periods; a violent collapse adds a few hundred).
  double single_bubble_ns_per_step = study_tables::kSingleBubbleNsPerStep;
  double single_bubble_steps_per_max_step = study_tables::kSingleBubbleStepsPerMaxStep;
  // The DEM: per particle and step (velocity Verlet, the neighbour list,
  // Di Felice drag), and per contact and step (JKR + Thornton-Yin): from 55
  // particles apart and the paper's 55-particle cluster at rest.
  double dem_ns_per_particle_step = study_tables::kDemNsPerParticleStep;
  double dem_ns_per_contact_step = study_tables::kDemNsPerContactStep;
};

// The constants above.
const CostCoefficients& measured_cost_coefficients();

struct CostEstimate {
  // Acoustic stage (0 when off).
  std::int64_t acoustic_cells = 0;  // melt cells (the sonotrode's body excluded)
  std::int64_t acoustic_steps = 0;
  double acoustic_time_step_s = 0;
  std::int64_t bubble_cells = 0;        // melt cells holding a bubble
  double bubble_substeps = 0;           // rough
  // Single-bubble stage (0 when off).
  double single_bubble_steps = 0;       // rough
  // DEM (0 when off).
  std::int64_t dem_particles = 0;
  std::int64_t dem_contacts = 0;        // at t = 0
  std::int64_t dem_clusters = 0;
  std::int64_t dem_systems = 0;         // estimate: each cluster its own system, explicit particles one
  std::int64_t dem_steps = 0;           // per system
  double dem_time_step_s = 0;
  // Memory of the solver's state [bytes] (fields, bubbles, particles,
  // neighbour lists, the coupled scene's traces, and the acoustic-stage
  // recorder, which keeps every series and field frame the stage writes
  // for reuse by later jobs; results stream out otherwise).
  double memory_bytes = 0;
  // Bytes of the result file's data: every series (probes, trace points,
  // cluster series, the single bubble's) as its HDF5 chunks of 4096
  // samples, field snapshots, particle snapshots. The file's own metadata
  // (a few hundred kB) is left out.
  double output_bytes = 0;
  double field_frame_bytes = 0;     // of output_bytes: the acoustic field snapshots
  double particle_frame_bytes = 0;  // of output_bytes: the DEM snapshots
  double recorder_bytes = 0;        // of memory_bytes: the acoustic-stage recorder
  // Predicted wall time [s] per stage and in all, on `threads` threads
  // (bubble cells and independent DEM systems run in parallel; the wave
  // update on one thread).
  int threads = 1;
  double acoustic_wall_s = 0;  // the wave update
  double bubble_wall_s = 0;    // the bubbles of the acoustic stage
  double single_bubble_wall_s = 0;
  double dem_wall_s = 0;
  double total_wall_s = 0;
  std::vector<std::string> notes;
};

// The scene must have its defaults resolved and be valid (prepare_scene);
// threads < 1 counts as 1.
CostEstimate estimate_cost(const Scene& scene, int threads, const CostCoefficients& coefficients);
inline CostEstimate estimate_cost(const Scene& scene, int threads = 1) {
  return estimate_cost(scene, threads, measured_cost_coefficients());
}

// A few lines of text for `sonodem validate`.
std::string describe_cost(const CostEstimate& estimate);

}  // namespace sonodem
