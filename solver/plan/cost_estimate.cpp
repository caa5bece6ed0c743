#include "plan/cost_estimate.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "acoustic/stability.hpp"
#include "plan/acoustic_settings_for.hpp"
#include "dem/cluster_builder.hpp"
#include "dem/contact/pair_properties.hpp"
#include "plan/effect_plan.hpp"
#include "plan/validation.hpp"

namespace sonodem {
namespace {

bool in_region(const Region& region, double r, double z) {
  auto above = [](double v, double lo) { return std::isnan(lo) || v >= lo; };
  auto below = [](double v, double hi) { return std::isnan(hi) || v <= hi; };
  return above(r, region.r_min_m) && below(r, region.r_max_m) && above(z, region.z_min_m) &&
         below(z, region.z_max_m);
}

// Pairs closer than `contact_distance` (their initial contacts): exact for
// up to kExactContactCount particles, else the bulk FCC estimate of 6 per
// particle (12 neighbours, each pair counted once).
constexpr std::size_t kExactContactCount = 3000;
std::int64_t count_contacts(const std::vector<Eigen::Vector3d>& x, const std::vector<double>& radii,
                            double slack) {
  if (x.size() > kExactContactCount) return static_cast<std::int64_t>(6 * x.size());
  std::int64_t contacts = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    for (std::size_t j = i + 1; j < x.size(); ++j) {
      if ((x[i] - x[j]).norm() <= (radii[i] + radii[j]) * (1 + slack)) ++contacts;
    }
  }
  return contacts;
}

// Bytes one series takes in the result file: time and value datasets,
// each in chunks of 4096 float64 (server/io/hdf5_result_writer.cpp), and
// even an empty series allocates its first chunks.
constexpr double kSeriesChunkSamples = 4096;
double series_bytes(double samples) {
  return 2.0 * std::max(1.0, std::ceil(samples / kSeriesChunkSamples)) * kSeriesChunkSamples * 8.0;
}

std::string human_bytes(double b) {
  if (b >= 1e9) return fmt::format("{:.2f} GB", b * 1e-9);
  if (b >= 1e6) return fmt::format("{:.1f} MB", b * 1e-6);
  return fmt::format("{:.0f} kB", b * 1e-3);
}

std::string human_seconds(double s) {
  if (s >= 3600) return fmt::format("{:.1f} h", s / 3600);
  if (s >= 120) return fmt::format("{:.1f} min", s / 60);
  if (s >= 1) return fmt::format("{:.1f} s", s);
  return fmt::format("{:.0f} ms", s * 1e3);
}

}  // namespace

const CostCoefficients& measured_cost_coefficients() {
  static const CostCoefficients coefficients;
  return coefficients;
}

CostEstimate estimate_cost(const Scene& scene, int threads, const CostCoefficients& k) {
  CostEstimate e;
  e.threads = std::max(1, threads);
  const double end = scene.end_time_s;
  const EffectPlan plan = plan_effects_as_resolved(scene);

  if (plan.acoustic_stage) {
    const acoustic::AcousticSettings a = acoustic_settings_for(scene, plan);
    const int nr = a.radial_cells, nz = a.axial_cells;
    const double dr = a.radius_m / nr, dz = a.height_m / nz;
    int ns = 0, nd = 0;
    if (a.sonotrode.tip_radius_m > 0) {
      ns = static_cast<int>(std::lround(a.sonotrode.tip_radius_m / dr));
      nd = static_cast<int>(std::lround(a.sonotrode.immersion_depth_m / dz));
    }
    e.acoustic_cells = static_cast<std::int64_t>(nr) * nz - static_cast<std::int64_t>(ns) * nd;
    e.acoustic_time_step_s = a.time_step_s;
    e.acoustic_steps = static_cast<std::int64_t>(std::ceil(end / a.time_step_s - 1e-9));
    const double cell_steps = static_cast<double>(e.acoustic_cells) * static_cast<double>(e.acoustic_steps);
    const bool rk4 = a.time_scheme == acoustic::TimeScheme::rk4;
    e.acoustic_wall_s = cell_steps * (rk4 ? k.wave_rk4_ns_per_cell_step : k.wave_leapfrog_ns_per_cell_step) * 1e-9;
    // Fields: p, v_r, v_z on the padded grid, plus leapfrog's scratch (RK4
    // keeps four stages of all three).
    const double padded = static_cast<double>(nr + 1) * static_cast<double>(nz + 1 + 6);
    e.memory_bytes += padded * 8.0 * (rk4 ? 15.0 : 6.0);
    if (plan.bubble_field) {
      for (int kk = 0; kk < nz; ++kk) {
        for (int i = 0; i < nr; ++i) {
          const bool body = i < ns && kk >= nz - nd;
          if (!body && in_region(scene.bubbles.region, (i + 0.5) * dr, -a.height_m + (kk + 0.5) * dz)) {
            ++e.bubble_cells;
          }
        }
      }
      const double bubble_cell_steps = static_cast<double>(e.bubble_cells) * static_cast<double>(e.acoustic_steps);
      // At least one sub-step per max_step_s of each acoustic step, more
      // where the bubbles collapse.
      const double per_step = std::max(1.0, std::ceil(a.time_step_s / scene.numerics.bubble.max_step_s));
      e.bubble_substeps = bubble_cell_steps * per_step * k.bubble_collapse_factor;
      e.bubble_wall_s = e.bubble_substeps * k.bubble_ns_per_substep * 1e-9 / e.threads;
      // Per cell: R, dR/dt, phi and the step size (double-buffered), n0,
      // the largest Mach number, the cell pressures of the step, and the
      // integrator's stages: 22 doubles as measured (peak RSS of a 1e6-cell
      // run, tests/unit/test_job_limits_measured.cpp; 14 counted by hand
      // fell 35% short), and 2 more for the step-mean d2R/dt2
      // (double-buffered, not re-measured).
      e.memory_bytes += static_cast<double>(e.acoustic_cells) * 8.0 * 24.0;
      e.notes.push_back("bubble sub-steps are rough: a violent collapse takes thousands per acoustic step, a quiet "
                        "cell one");
    }
    e.memory_bytes += static_cast<double>(e.acoustic_cells) * 8.0 * 2.0;  // p_start/p_end of the source protocol
    // Output of the stage: each probe (and each cluster's trace point in a
    // coupled scene) 3 series, 7 with bubbles, at probe_samples_per_period
    // of the sonotrode; a trace point's pulse_velocity and pulse_acceleration
    // at every step; the
    // field snapshots (pressure; with bubbles also radius and void fraction).
    const double probe_samples =
        std::floor(end * scene.outputs.probe_samples_per_period * scene.sonotrode.frequency_hz) + 2;
    const double series_per_point = plan.bubble_field ? 7.0 : 3.0;
    double points = static_cast<double>(scene.outputs.probes.size());
    double stage_output = 0;
    if (plan.coupled) {
      const Clusters& c = scene.clusters;
      const double clusters = c.centres_m.empty() ? static_cast<double>(c.grid.rows) * c.grid.columns
                                                  : static_cast<double>(c.centres_m.size());
      points += clusters;
      stage_output += 2.0 * clusters * series_bytes(static_cast<double>(e.acoustic_steps) + 1);
    }
    stage_output += points * series_per_point * series_bytes(probe_samples);
    e.field_frame_bytes = static_cast<double>(scene.outputs.field_snapshot_times_s.size()) *
                          static_cast<double>(nr) * nz * 8.0 * (plan.bubble_field ? 3.0 : 1.0);
    stage_output += e.field_frame_bytes;
    e.output_bytes += stage_output;
    // The recorder (acoustic_stage_recorder.hpp) holds all of it until the
    // stage ends; counted whether or not the server reuses the stage.
    e.recorder_bytes = stage_output;
    e.memory_bytes += stage_output;
  } else if (plan.single_bubble) {
    const double max_step = scene.numerics.bubble.max_step_s;
    e.single_bubble_steps = std::ceil(end / max_step) * k.single_bubble_steps_per_max_step;
    e.single_bubble_wall_s = e.single_bubble_steps * k.single_bubble_ns_per_step * 1e-9;
    const double samples = std::ceil(end / scene.outputs.sample_interval_s) + 1;
    e.memory_bytes += samples * 5 * 16.0;
    e.output_bytes += 5 * series_bytes(samples);
  }

  if (plan.dem && plan.normal_law != nullptr) {
    const dem::Material material = dem_material(scene);
    const double radius = scene.particles.radius_m;
    const double mass = material.density_kg_m3 * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
    const dem::PairProperties pair = dem::make_pair_properties(radius, radius, mass, mass, material, material);
    const double overlap = plan.normal_law->rest_overlap_m(pair);
    e.dem_time_step_s = scene.numerics.dem.time_step_fraction * rayleigh_time_s(scene.particles);
    // The DEM runs from the particles' release to the end.
    e.dem_steps = static_cast<std::int64_t>(std::ceil((end - scene.particles.release_time_s) / e.dem_time_step_s - 0.5));
    struct SystemWork {
      double particles, contacts;
    };
    std::vector<SystemWork> systems;
    if (scene.clusters.present) {
      const Clusters& c = scene.clusters;
      e.dem_clusters = c.centres_m.empty() ? static_cast<std::int64_t>(c.grid.rows) * c.grid.columns
                                           : static_cast<std::int64_t>(c.centres_m.size());
      const double neighbour_distance = 2 * radius - overlap;
      std::int64_t contacts = 6 * static_cast<std::int64_t>(c.particle_count);
      if (static_cast<std::size_t>(c.particle_count) <= kExactContactCount) {
        const auto x = c.packing == "random"
                           ? dem::random_dense_cluster(c.particle_count, radius, neighbour_distance, c.seed)
                           : dem::fcc_cluster(c.particle_count, neighbour_distance);
        contacts = count_contacts(x, std::vector<double>(x.size(), radius), 1e-9);
      }
      for (std::int64_t i = 0; i < e.dem_clusters; ++i) {
        systems.push_back({static_cast<double>(c.particle_count), static_cast<double>(contacts)});
      }
      e.dem_particles += e.dem_clusters * c.particle_count;
      e.dem_contacts += e.dem_clusters * contacts;
    }
    const auto& explicit_particles = scene.particles.explicit_particles;
    if (!explicit_particles.empty()) {
      std::vector<Eigen::Vector3d> x;
      std::vector<double> radii;
      for (const auto& p : explicit_particles) {
        x.emplace_back(p.position_m.x, p.position_m.y, p.position_m.z);
        radii.push_back(std::isnan(p.radius_m) ? radius : p.radius_m);
      }
      const std::int64_t contacts = count_contacts(x, radii, 1e-9);
      systems.push_back({static_cast<double>(x.size()), static_cast<double>(contacts)});
      e.dem_particles += static_cast<std::int64_t>(x.size());
      e.dem_contacts += contacts;
    }
    e.dem_systems = static_cast<std::int64_t>(systems.size());
    // Systems run whole on one thread each: the longest-first greedy
    // schedule over the threads (equal systems: ceil(systems / threads)
    // rounds).
    std::vector<double> seconds;
    for (const auto& s : systems) {
      seconds.push_back(static_cast<double>(e.dem_steps) *
                        (s.particles * k.dem_ns_per_particle_step + s.contacts * k.dem_ns_per_contact_step) * 1e-9);
    }
    std::sort(seconds.rbegin(), seconds.rend());
    std::vector<double> load(static_cast<std::size_t>(e.threads), 0.0);
    for (double s : seconds) *std::min_element(load.begin(), load.end()) += s;
    e.dem_wall_s = load.empty() ? 0.0 : *std::max_element(load.begin(), load.end());
    // Per particle: the structure of arrays (~22 doubles), its neighbour
    // list entries with contact history (~12 per particle, ~120 bytes each).
    e.memory_bytes += static_cast<double>(e.dem_particles) * (22 * 8.0 + 12 * 120.0);
    // Output: per cluster (and the explicit particles' system) d_agg,
    // subclusters and largest_subcluster at each sample and snapshot; per
    // snapshot, each particle's position and velocity (float64 x 3) and
    // its sub-cluster label (int32).
    const double snapshots = static_cast<double>(scene.outputs.snapshot_times_s.size());
    const double dem_samples =
        std::ceil((end - scene.particles.release_time_s) / scene.outputs.dem_sample_interval_s) + 2 + snapshots;
    const double groups = static_cast<double>(e.dem_clusters) + (explicit_particles.empty() ? 0.0 : 1.0);
    e.particle_frame_bytes = snapshots * static_cast<double>(e.dem_particles) * (6 * 8.0 + 4.0);
    e.output_bytes += groups * 3 * series_bytes(dem_samples) + e.particle_frame_bytes;
    if (plan.coupled) {
      // The coupled scene keeps dR/dt, v_r, v_z and t of every acoustic
      // step for each cluster.
      e.memory_bytes += static_cast<double>(e.dem_clusters) * static_cast<double>(e.acoustic_steps) * 4 * 8.0;
    }
    e.notes.push_back("DEM contacts are those at t = 0; a cluster that breaks up has fewer");
  }
  e.total_wall_s = e.acoustic_wall_s + e.bubble_wall_s + e.single_bubble_wall_s + e.dem_wall_s;
  return e;
}

std::string describe_cost(const CostEstimate& e) {
  std::string out = fmt::format("cost estimate (per-unit costs from `sonodem-study accuracy --knob calibration`, "
                                "solver/plan/cost_estimate.hpp):\n");
  if (e.acoustic_cells > 0) {
    out += fmt::format("  acoustic: {} melt cells x {} steps of {:.3g} s = {:.3g} cell-steps: {}\n", e.acoustic_cells,
                       e.acoustic_steps, e.acoustic_time_step_s,
                       static_cast<double>(e.acoustic_cells) * static_cast<double>(e.acoustic_steps),
                       human_seconds(e.acoustic_wall_s));
  }
  if (e.bubble_cells > 0) {
    out += fmt::format("  bubbles: {} cells with a bubble, ~{:.2g} sub-steps (rough): {}\n", e.bubble_cells,
                       e.bubble_substeps, human_seconds(e.bubble_wall_s));
  }
  if (e.single_bubble_steps > 0) {
    out += fmt::format("  single bubble: ~{:.3g} Runge-Kutta-Merson steps: {}\n", e.single_bubble_steps,
                       human_seconds(e.single_bubble_wall_s));
  }
  if (e.dem_particles > 0) {
    out += fmt::format("  DEM: {} particles ({} clusters), {} contacts at t = 0, {} steps of {:.3g} s in each of {} "
                       "system(s): {}\n",
                       e.dem_particles, e.dem_clusters, e.dem_contacts, e.dem_steps, e.dem_time_step_s, e.dem_systems,
                       human_seconds(e.dem_wall_s));
  }
  out += fmt::format("  memory: ~{}", human_bytes(e.memory_bytes));
  if (e.recorder_bytes > 0) out += fmt::format(" (of which the acoustic-stage recorder ~{})", human_bytes(e.recorder_bytes));
  out += fmt::format("\n  result file: ~{}", human_bytes(e.output_bytes));
  if (e.field_frame_bytes > 0) out += fmt::format(" (field snapshots ~{})", human_bytes(e.field_frame_bytes));
  if (e.particle_frame_bytes > 0) out += fmt::format(" (particle snapshots ~{})", human_bytes(e.particle_frame_bytes));
  out += "\n";
  out += fmt::format("  predicted wall time: ~{} on {} thread(s) (a guide, within a factor of about 2)\n",
                     human_seconds(e.total_wall_s), e.threads);
  for (const auto& n : e.notes) out += "  note: " + n + "\n";
  return out;
}

}  // namespace sonodem
