#include "acoustic_stage/acoustic_stage.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "analysis/peak_valley.hpp"
#include "bubble/bubble_parameters.hpp"
#include "core/solver_error.hpp"
#include "plan/acoustic_settings_for.hpp"

namespace sonodem {
namespace {

using Clock = std::chrono::steady_clock;

// A pressure this large means the scheme went unstable (no melt sees it).
constexpr double kUnstablePressurePa = 1e11;

bool in_region(const Region& region, double r, double z) {
  auto above = [](double v, double lo) { return std::isnan(lo) || v >= lo; };
  auto below = [](double v, double hi) { return std::isnan(hi) || v <= hi; };
  return above(r, region.r_min_m) && below(r, region.r_max_m) && above(z, region.z_min_m) &&
         below(z, region.z_max_m);
}

}  // namespace

struct AcousticStage::Hook final : acoustic::SourceHook {
  BubbleField* field;
  ThreadPool* pool;
  void add_source(const acoustic::StepSource& step) override {
    field->advance(step.start_time_s, step.time_step_s, step.pressure_start_pa, step.pressure_end_pa,
                   step.void_fraction_change, *pool);
  }
};

AcousticStage::AcousticStage(const Scene& scene) : AcousticStage(scene, plan_effects_as_resolved(scene)) {}

AcousticStage::AcousticStage(const Scene& scene, const EffectPlan& plan) : scene_(scene), plan_(plan) {
  solver_ = std::make_unique<acoustic::AcousticSolver>(acoustic_settings_for(scene, plan));
  const auto cells = solver_->fluid_cells();
  if (plan.bubble_field) {
    std::vector<double> n0(cells.size(), 0.0);
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const auto [i, k] = solver_->cell_ik(cells[c]);
      if (in_region(scene.bubbles.region, solver_->cell_r_m(i), solver_->cell_z_m(k))) {
        n0[c] = scene.bubbles.number_density_per_m3;
      }
    }
    BubbleFieldSettings b;
    b.model = *plan.bubble_model;
    b.bubble = make_bubble_parameters(scene.melt, scene.bubbles);
    b.relative_tolerance = scene.numerics.bubble.relative_tolerance;
    b.min_step_s = scene.numerics.bubble.min_step_s;
    b.max_step_s = scene.numerics.bubble.max_step_s;
    b.max_substeps_per_cell_step = 10'000'000;
    b.local_feedback_stiffness_pa = scene.melt.density_kg_m3 * scene.melt.sound_speed_m_s * scene.melt.sound_speed_m_s;
    bubbles_ = std::make_unique<BubbleField>(b, std::move(n0));
  }
  for (std::size_t p = 0; p < scene.outputs.probes.size(); ++p) {
    const Probe& spec = scene.outputs.probes[p];
    probes_.push_back(make_probe(spec.name.empty() ? fmt::format("probe_{:04d}", p + 1) : spec.name, spec.r_m,
                                 spec.z_m));
  }
}

AcousticStage::ProbeOutput AcousticStage::make_probe(std::string name, double r_m, double z_m) const {
  ProbeOutput out;
  out.name = std::move(name);
  out.r_m = r_m;
  out.z_m = z_m;
  if (!solver_->contains(r_m, z_m)) {
    throw std::invalid_argument(fmt::format("{} at (r = {} m, z = {} m) is not in the melt (inside the sonotrode?)",
                                            out.name, r_m, z_m));
  }
  if (bubbles_) {
    // The bubble of the cell holding the point, by its index among the
    // fluid cells (the bubble field's order).
    const int i = std::clamp(static_cast<int>(r_m / solver_->dr_m()), 0, solver_->radial_cells() - 1);
    const int k = std::clamp(static_cast<int>((z_m + scene_.crucible.liquid_height_m) / solver_->dz_m()), 0,
                             solver_->axial_cells() - 1);
    const auto cells = solver_->fluid_cells();
    const int cell = static_cast<int>(solver_->cell(i, k));
    const auto it = std::lower_bound(cells.begin(), cells.end(), cell);
    if (it != cells.end() && *it == cell) out.bubble_cell = it - cells.begin();
  }
  return out;
}

AcousticStage::~AcousticStage() = default;

void AcousticStage::add_trace_points(const std::vector<Eigen::Vector3d>& points_m,
                                       const std::vector<std::string>& names) {
  first_trace_ = probes_.size();
  for (std::size_t p = 0; p < points_m.size(); ++p) {
    probes_.push_back(make_probe(names.at(p), std::hypot(points_m[p].x(), points_m[p].z()), points_m[p].y()));
  }
  traces_.time_s.assign(points_m.size(), {});
  traces_.wall_velocity_m_s.assign(points_m.size(), {});
  traces_.wall_acceleration_m_s2.assign(points_m.size(), {});
  traces_.velocity_r_m_s.assign(points_m.size(), {});
  traces_.velocity_z_m_s.assign(points_m.size(), {});
}

void AcousticStage::declare_outputs(ResultSink& sink) {
  for (auto& p : probes_) {
    p.series.push_back(sink.declare_series(p.name, "pressure", "Pa"));
    p.series.push_back(sink.declare_series(p.name, "velocity_r", "m/s"));
    p.series.push_back(sink.declare_series(p.name, "velocity_z", "m/s"));
    if (p.bubble_cell >= 0) {
      p.series.push_back(sink.declare_series(p.name, "radius", "m"));
      p.series.push_back(sink.declare_series(p.name, "wall_velocity", "m/s"));
      p.series.push_back(sink.declare_series(p.name, "bubble_pressure", "Pa"));
      p.series.push_back(sink.declare_series(p.name, "wall_mach", "1"));
    }
  }
  trace_series_.clear();
  trace_acceleration_series_.clear();
  for (std::size_t q = first_trace_; q < probes_.size(); ++q) {
    trace_series_.push_back(sink.declare_series(probes_[q].name, "pulse_velocity", "m/s"));
    trace_acceleration_series_.push_back(sink.declare_series(probes_[q].name, "pulse_acceleration", "m/s2"));
  }
  if (table_point_) {
    const std::string& group = probes_.at(first_trace_ + *table_point_).name;
    table_valley_ = sink.declare_series(group, "dr_dt_valley", "m/s");
    table_peak_ = sink.declare_series(group, "dr_dt_peak", "m/s");
    table_swing_ = sink.declare_series(group, "dr_dt_swing", "m/s");
  }
  const std::size_t nz = solver_->axial_cells(), nr = solver_->radial_cells();
  if (!scene_.outputs.field_snapshot_times_s.empty() || bubbles_) {
    std::vector<double> r(nr), z(nz);
    for (std::size_t i = 0; i < nr; ++i) r[i] = solver_->cell_r_m(static_cast<int>(i));
    for (std::size_t k = 0; k < nz; ++k) z[k] = solver_->cell_z_m(static_cast<int>(k));
    sink.set_field_grid(r, z);
  }
  if (!scene_.outputs.field_snapshot_times_s.empty()) {
    field_pressure_ = sink.declare_field("pressure", "Pa", nz, nr);
    if (bubbles_) {
      field_radius_ = sink.declare_field("bubble_radius", "m", nz, nr);
      field_void_ = sink.declare_field("void_fraction", "1", nz, nr);
    }
  }
  // Where the bubble model left its range: the largest |dR/dt|/c of every
  // cell over the run, written once at the end.
  if (bubbles_) field_mach_ = sink.declare_field("bubble_max_wall_mach", "1", nz, nr);
}

void AcousticStage::run(ResultSink& sink, RunControl& control, RunReport& report) {
  ThreadPool pool(control.threads);
  run(sink, control, report, pool);
}

void AcousticStage::run(StageContext& context) {
  run(context.sink, context.control, context.report, context.pool);
  context.report.summary["acoustic.reused"] = 0;
}

void AcousticStage::run(ResultSink& sink, RunControl& control, RunReport& report, ThreadPool& pool) {
  const auto started = Clock::now();
  auto& solver = *solver_;
  const double dt = solver.time_step_s();
  const double end = scene_.end_time_s;
  const std::int64_t steps = static_cast<std::int64_t>(std::ceil(end / dt - 1e-9));
  const double sample_every = 1.0 / (scene_.outputs.probe_samples_per_period * scene_.sonotrode.frequency_hz);
  const auto& snapshots = scene_.outputs.field_snapshot_times_s;
  const auto cells = solver.fluid_cells();
  const std::size_t nz = solver.axial_cells(), nr = solver.radial_cells();
  const double sound_speed = scene_.melt.sound_speed_m_s;
  Hook hook;
  hook.field = bubbles_.get();
  hook.pool = &pool;

  // Probe buffers, appended in batches.
  std::vector<std::vector<double>> times(probes_.size()), values;
  for (const auto& p : probes_) values.resize(values.size() + p.series.size());
  auto flush_probes = [&] {
    std::size_t column = 0;
    for (std::size_t p = 0; p < probes_.size(); ++p) {
      for (std::size_t s = 0; s < probes_[p].series.size(); ++s, ++column) {
        if (!times[p].empty()) sink.append(probes_[p].series[s], times[p], values[column]);
        values[column].clear();
      }
      times[p].clear();
    }
  };
  auto sample_probes = [&](double t) {
    std::size_t column = 0;
    for (std::size_t p = 0; p < probes_.size(); ++p) {
      const auto& probe = probes_[p];
      const acoustic::ProbeValue v = solver.probe(probe.r_m, probe.z_m);
      times[p].push_back(t);
      values[column++].push_back(v.pressure_pa);
      values[column++].push_back(v.velocity_r_m_s);
      values[column++].push_back(v.velocity_z_m_s);
      if (probe.bubble_cell >= 0) {
        const auto c = static_cast<std::size_t>(probe.bubble_cell);
        values[column++].push_back(bubbles_->radius()[c]);
        values[column++].push_back(bubbles_->wall_velocity()[c]);
        values[column++].push_back(bubbles_->bubble_pressure(c));
        values[column++].push_back(std::abs(bubbles_->wall_velocity()[c]) / sound_speed);
      }
    }
    if (!times.empty() && times.front().size() >= 512) flush_probes();
  };
  // A field on the full (z, r) grid; non-melt cells (the sonotrode) hold 0.
  auto write_field = [&](SeriesId id, auto&& value_of_cell, std::int64_t step, double t) {
    std::vector<double> grid(nz * nr, 0.0);
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const auto [i, k] = solver.cell_ik(cells[c]);
      grid[static_cast<std::size_t>(k) * nr + static_cast<std::size_t>(i)] = value_of_cell(c);
    }
    sink.append_frame(id, step, t, grid);
  };
  auto snapshot = [&](std::int64_t step, double t) {
    const auto p = solver.pressure();
    write_field(field_pressure_, [&](std::size_t c) { return p[cells[c]]; }, step, t);
    if (bubbles_) {
      write_field(field_radius_, [&](std::size_t c) { return bubbles_->radius()[c]; }, step, t);
      write_field(field_void_, [&](std::size_t c) { return bubbles_->void_fraction()[c]; }, step, t);
    }
  };
  auto check_finite = [&](double t) {
    const auto p = solver.pressure();
    double worst = 0;
    for (std::size_t c : cells) worst = std::max(worst, std::abs(p[c]));
    if (!(worst < kUnstablePressurePa)) {
      throw SolverError(fmt::format("acoustic stage: the pressure reached {:.3g} Pa at t = {:.6e} s (unstable; the "
                                    "time step is {:.3e} s, the scheme's limit {:.3e} s)",
                                    worst, t, dt, solver.max_stable_time_step_s()),
                        t);
    }
    return worst;
  };

  std::size_t next_snapshot = 0;
  double next_sample = 0.0;
  auto last_progress = Clock::now();
  double peak_pressure = 0;
  std::int64_t step = 0;
  try {
    for (;; ++step) {
      const double t = solver.time_s();
      if (t >= next_sample - 0.5 * dt || step == steps) {
        sample_probes(t);
        next_sample += sample_every;
      }
      while (next_snapshot < snapshots.size() && t >= snapshots[next_snapshot] - 0.5 * dt) {
        snapshot(step, t);
        ++next_snapshot;
      }
      // The DEM's pulse: dR/dt at every acoustic step (the DEM step is far
      // shorter, so it interpolates this rather than the sampled series).
      for (std::size_t q = 0; q < traces_.time_s.size(); ++q) {
        const auto& probe = probes_[first_trace_ + q];
        traces_.time_s[q].push_back(t);
        traces_.wall_velocity_m_s[q].push_back(probe.bubble_cell >= 0
                                         ? bubbles_->wall_velocity()[static_cast<std::size_t>(probe.bubble_cell)]
                                         : 0.0);
        // Filled in after the step (below); 0 stays for the last sample, or
        // when the step fails or is stopped, so every column keeps one
        // value per sample.
        traces_.wall_acceleration_m_s2[q].push_back(0.0);
        const acoustic::ProbeValue v = solver.probe(probe.r_m, probe.z_m);
        traces_.velocity_r_m_s[q].push_back(v.velocity_r_m_s);
        traces_.velocity_z_m_s[q].push_back(v.velocity_z_m_s);
      }
      if (step == steps) break;
      solver.step(bubbles_ ? &hook : nullptr);
      // The step just taken is the one after the sample above: its mean
      // d2R/dt2, from the bubble integrator's own states (BubbleField).
      for (std::size_t q = 0; q < traces_.time_s.size(); ++q) {
        const auto& probe = probes_[first_trace_ + q];
        if (probe.bubble_cell >= 0) {
          traces_.wall_acceleration_m_s2[q].back() =
              bubbles_->step_mean_wall_acceleration()[static_cast<std::size_t>(probe.bubble_cell)];
        }
      }
      // A stop is honoured after every step (an atomic load; with violent
      // collapses one step can take long), the finiteness check and
      // progress every 64.
      if (control.stop_requested()) {
        report.cancelled = true;
        break;
      }
      if (step % 64 == 0) {
        peak_pressure = std::max(peak_pressure, check_finite(solver.time_s()));
        if (control.on_progress && Clock::now() - last_progress > std::chrono::duration<double>(control.progress_interval_s)) {
          last_progress = Clock::now();
          ProgressSample s;
          s.stage = "acoustic";
          s.fraction = solver.time_s() / end;
          s.sim_time_s = solver.time_s();
          s.wall_time_s = std::chrono::duration<double>(last_progress - started).count();
          s.eta_s = s.fraction > 0 ? s.wall_time_s * (1 - s.fraction) / s.fraction : 0;
          s.observables = {{"max_pressure_pa", peak_pressure}};
          if (!probes_.empty()) s.observables.emplace_back(probes_.front().name + ".pressure", solver.probe(probes_.front().r_m, probes_.front().z_m).pressure_pa);
          control.on_progress(s);
        }
      }
    }
  } catch (const SolverError&) {
    // Partial results: the probe samples taken before the failure still
    // reach the sink (the caller finishes it with the error), cut at the
    // first non-finite value so that NaN never reaches a result file.
    std::size_t keep = times.empty() ? 0 : times.front().size();
    for (const auto& column : values) {
      for (std::size_t i = 0; i < std::min(keep, column.size()); ++i) {
        if (!std::isfinite(column[i])) keep = i;
      }
    }
    for (auto& t : times) t.resize(std::min(keep, t.size()));
    for (auto& column : values) column.resize(std::min(keep, column.size()));
    flush_probes();
    throw;
  }
  flush_probes();
  check_finite(solver.time_s());
  report.sim_time_reached_s = std::max(report.sim_time_reached_s, solver.time_s());
  report.summary["acoustic.cells"] = static_cast<double>(cells.size());
  report.summary["acoustic.steps"] = static_cast<double>(step);
  report.summary["acoustic.time_step_s"] = dt;
  report.summary["acoustic.max_stable_time_step_s"] = solver.max_stable_time_step_s();
  report.summary["acoustic.max_pressure_pa"] = peak_pressure;
  if (bubbles_) {
    const auto mach = bubbles_->max_wall_mach();
    write_field(field_mach_, [&](std::size_t c) { return mach[c]; }, step, solver.time_s());
    const double worst = mach.empty() ? 0.0 : *std::max_element(mach.begin(), mach.end());
    report.summary["bubbles.substeps"] = static_cast<double>(bubbles_->substeps());
    report.summary["bubbles.max_wall_mach"] = worst;
    report.summary["bubbles.cells_out_of_validity"] = static_cast<double>(bubbles_->cells_out_of_validity());
    if (bubbles_->cells_out_of_validity() > 0) {
      const double limit = plan_.bubble_valid_wall_mach;
      report.warnings.push_back(fmt::format(
          "bubble model {} left its range of validity in {} of {} cells: |dR/dt|/c reached {:.3g} (valid below {}) "
          "first at t = {:.4e} s; see /fields/bubble_max_wall_mach",
          bubble_model_keyword(*plan_.bubble_model), bubbles_->cells_out_of_validity(), cells.size(), worst, limit,
          bubbles_->first_out_of_validity_time_s()));
    }
  }
  for (std::size_t q = 0; q < trace_series_.size() && q < traces_.time_s.size(); ++q) {
    if (traces_.time_s[q].empty()) continue;
    sink.append(trace_series_[q], traces_.time_s[q], traces_.wall_velocity_m_s[q]);
    sink.append(trace_acceleration_series_[q], traces_.time_s[q], traces_.wall_acceleration_m_s2[q]);
  }
  if (table_point_ && !traces_.time_s.empty()) {
    // Wiggles below 1% of the trace's range are not valleys or peaks.
    const auto& v = traces_.wall_velocity_m_s[*table_point_];
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    const double min_swing = v.empty() ? 0.0 : 0.01 * (*hi - *lo);
    const auto table = analysis::valley_peak_table(traces_.time_s[*table_point_], v, std::max(min_swing, 1e-12));
    std::vector<double> valley_t, valley_v, peak_t, peak_v, swing;
    for (const auto& row : table) {
      valley_t.push_back(row.valley_time_s);
      valley_v.push_back(row.valley_value);
      peak_t.push_back(row.peak_time_s);
      peak_v.push_back(row.peak_value);
      swing.push_back(row.swing());
    }
    sink.append(table_valley_, valley_t, valley_v);
    sink.append(table_peak_, peak_t, peak_v);
    sink.append(table_swing_, peak_t, swing);
    report.summary["table.largest_swing_m_s"] = swing.empty() ? 0.0 : *std::max_element(swing.begin(), swing.end());
  }
  report.stage_wall_time_s["acoustic"] = std::chrono::duration<double>(Clock::now() - started).count();
  if (control.on_progress && !report.cancelled) {
    ProgressSample s;
    s.stage = "acoustic";
    s.fraction = 1.0;
    s.sim_time_s = solver.time_s();
    s.wall_time_s = report.stage_wall_time_s["acoustic"];
    control.on_progress(s);
  }
}

}  // namespace sonodem
