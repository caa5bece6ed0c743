#include "plan/validation.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "bubble/bubble_parameters.hpp"
#include "acoustic/stability.hpp"
#include "plan/acoustic_settings_for.hpp"
#include "plan/effect_plan.hpp"
#include "plan/scene_caps.hpp"

namespace sonodem {
namespace {

// Largest number of stored samples per series: beyond this a result file
// runs to gigabytes, which is never what a user meant.
constexpr double kMaxSamplesPerSeries = 5e7;

std::string text(double v) { return fmt::format("{}", v); }

// Records a violation unless lo <= v <= hi (NaN always violates).
void check_range(FieldViolations& out, const char* field, double v, double lo, double hi,
                 const char* why = "") {
  if (!(v >= lo && v <= hi)) {
    out.push_back({field, text(v), fmt::format("[{}, {}]", lo, hi), why});
  }
}

// Records a violation unless lo < v <= hi.
void check_open_low(FieldViolations& out, const char* field, double v, double lo, double hi,
                    const char* why = "") {
  if (!(v > lo && v <= hi)) {
    out.push_back({field, text(v), fmt::format("({}, {}]", lo, hi), why});
  }
}

bool finite_positive(double v) { return std::isfinite(v) && v > 0; }

// The bubble's natural angular frequency, if its inputs are sane.
double natural_frequency_or_nan(const Scene& s) {
  if (!finite_positive(s.melt.density_kg_m3) || !finite_positive(s.bubbles.equilibrium_radius_m) ||
      !finite_positive(s.bubbles.polytropic_exponent) || !finite_positive(s.melt.ambient_pressure_pa)) {
    return kUnset;
  }
  const double w0 = natural_angular_frequency(make_bubble_parameters(s.melt, s.bubbles));
  return finite_positive(w0) ? w0 : kUnset;
}

// The shortest period the bubble stage must resolve: the drive's or the
// bubble's own.
double shortest_period_or_nan(const Scene& s, const EffectPlan& plan) {
  const double w0 = natural_frequency_or_nan(s);
  double period = std::isfinite(w0) ? 2 * std::numbers::pi / w0 : kUnset;
  double drive_frequency = kUnset;
  if (plan.acoustic_stage) {
    drive_frequency = s.sonotrode.frequency_hz;  // the bubbles see the sonotrode's sound
  } else if (s.drive.waveform == PressureDrive::Waveform::kHarmonic) {
    drive_frequency = s.drive.harmonic.frequency_hz;
  }
  if (finite_positive(drive_frequency)) {
    const double drive_period = 1.0 / drive_frequency;
    period = std::isfinite(period) ? std::min(period, drive_period) : drive_period;
  }
  return period;
}

void check_table(FieldViolations& out, const std::string& field, const std::vector<double>& time_s,
                 const std::vector<double>& values, const char* values_name, double max_abs) {
  if (time_s.size() != values.size()) {
    out.push_back({field + "." + values_name, fmt::format("{} values", values.size()),
                   fmt::format("{} values (one per time_s)", time_s.size()), "equal lengths"});
    return;
  }
  if (time_s.size() < 2) {
    out.push_back({field + ".time_s", fmt::format("{} points", time_s.size()), ">= 2 points", ""});
    return;
  }
  for (std::size_t i = 0; i < time_s.size(); ++i) {
    if (!std::isfinite(time_s[i]) || (i > 0 && !(time_s[i] > time_s[i - 1]))) {
      out.push_back({fmt::format("{}.time_s[{}]", field, i), text(time_s[i]), "finite, strictly increasing", ""});
      return;
    }
    if (!(std::abs(values[i]) <= max_abs)) {
      out.push_back({fmt::format("{}.{}[{}]", field, values_name, i), text(values[i]),
                     fmt::format("[-{}, {}]", max_abs, max_abs), ""});
      return;
    }
  }
}

// pulse.table.acceleration_m_s2: optional; when given, one finite value per
// time_s within +-kMaxPulseAccelerationM_S2. A collapse moves the wall by a
// few hundred m/s within one acoustic step of ~10-100 ns (step means up to
// ~1e10 m/s2); the bound leaves three decades above that and refuses only
// values no bubble produces.
constexpr double kMaxPulseAccelerationM_S2 = 1e13;

void check_pulse_acceleration(FieldViolations& out, const Pulse& p) {
  const auto& a = p.table_acceleration_m_s2;
  if (a.empty()) return;
  if (a.size() != p.table_time_s.size()) {
    out.push_back({"pulse.table.acceleration_m_s2", fmt::format("{} values", a.size()),
                   fmt::format("none, or {} values (one per time_s)", p.table_time_s.size()), "equal lengths"});
    return;
  }
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!(std::abs(a[i]) <= kMaxPulseAccelerationM_S2)) {
      out.push_back({fmt::format("pulse.table.acceleration_m_s2[{}]", i), text(a[i]),
                     fmt::format("[-{:g}, {:g}]", kMaxPulseAccelerationM_S2, kMaxPulseAccelerationM_S2),
                     "the mean dU/dt over [time_s[i], time_s[i+1])"});
      return;
    }
  }
}

// The largest stable DEM step, as a fraction of the Rayleigh time: the
// velocity-Verlet contact oscillation stays resolved below it (Thornton's
// usual 0.2-0.4 band; above, stiff impacts blow up).
constexpr double kMaxDemStepFraction = 0.4;
// Refuse runs that could never finish: steps per particle system.
constexpr double kMaxDemSteps = 5e9;

void check_dem(const Scene& s, FieldViolations& out) {
  const Particles& p = s.particles;
  check_range(out, "particles.radius_m", p.radius_m, 1e-9, 1e-2);
  check_range(out, "particles.youngs_modulus_pa", p.youngs_modulus_pa, 1e6, 1e13);
  check_range(out, "particles.poisson_ratio", p.poisson_ratio, 0.0, 0.499);
  check_range(out, "particles.density_kg_m3", p.density_kg_m3, 100.0, 3e4);
  check_range(out, "particles.friction_coefficient", p.friction_coefficient, 0.0, 10.0);
  check_range(out, "particles.surface_energy_j_m2", p.surface_energy_j_m2, 0.0, 100.0);
  // Before the end, so the DEM takes at least one step.
  if (!(p.release_time_s >= 0 && p.release_time_s < s.end_time_s)) {
    out.push_back({"particles.release_time_s", text(p.release_time_s), fmt::format("[0, {}) (end_time_s)", text(s.end_time_s)),
                   "the particles must be released before the run ends"});
  }
  for (std::size_t i = 0; i < p.explicit_particles.size(); ++i) {
    const auto& e = p.explicit_particles[i];
    check_range(out, fmt::format("particles.explicit_particles[{}].radius_m", i).c_str(), e.radius_m, 1e-9, 1e-2);
    for (const auto& [name, v] : {std::pair{"position_m", e.position_m}, std::pair{"velocity_m_s", e.velocity_m_s},
                                  std::pair{"angular_velocity_rad_s", e.angular_velocity_rad_s}}) {
      if (!(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z))) {
        out.push_back({fmt::format("particles.explicit_particles[{}].{}", i, name), "non-finite", "finite", ""});
      }
    }
  }
  std::size_t total = p.explicit_particles.size();
  if (s.clusters.present) {
    const Clusters& c = s.clusters;
    if (c.packing != "fcc" && c.packing != "random") {
      out.push_back({"clusters.packing", c.packing, "one of [fcc, random]", "unknown packing"});
    }
    if (!(c.particle_count >= 1 && c.particle_count <= 100000)) {
      out.push_back({"clusters.particle_count", std::to_string(c.particle_count), "[1, 100000]", ""});
    }
    std::size_t clusters = c.centres_m.size();
    if (c.centres_m.empty()) {
      // rows and columns are admission caps (plan/scene_caps.cpp), checked
      // before this runs.
      check_range(out, "clusters.grid.column_spacing_m", c.grid.column_spacing_m, 0.0, 10.0);
      check_range(out, "clusters.grid.row_spacing_m", c.grid.row_spacing_m, 0.0, 10.0);
      check_range(out, "clusters.grid.first_column_x_m", c.grid.first_column_x_m, -10.0, 10.0);
      check_range(out, "clusters.grid.first_row_y_m", c.grid.first_row_y_m, -10.0, 10.0);
      // In 64 bits: rows x columns of int would overflow before a range check.
      clusters = static_cast<std::size_t>(std::max(0, c.grid.rows)) * static_cast<std::size_t>(std::max(0, c.grid.columns));
    }
    total += clusters * static_cast<std::size_t>(std::max(0, c.particle_count));
    if (total > 10'000'000) {
      out.push_back({"clusters", fmt::format("{} particles", total), "<= 1e7 particles", "too many particles"});
    }
  }
  if (s.pulse.signal == Pulse::Signal::kConstant) {
    check_range(out, "pulse.constant_velocity_m_s", s.pulse.constant_velocity_m_s, -1e4, 1e4);
  } else if (s.pulse.signal == Pulse::Signal::kTable) {
    check_table(out, "pulse.table", s.pulse.table_time_s, s.pulse.table_velocity_m_s, "velocity_m_s", 1e4);
    check_pulse_acceleration(out, s.pulse);
  }
  check_range(out, "pulse.bubble_radius_m", s.pulse.bubble_radius_m, 1e-9, 1.0);

  const DemNumerics& n = s.numerics.dem;
  const double rayleigh = rayleigh_time_s(s.particles);
  // The step count only for a positive Rayleigh time: 0 comes from a
  // particle field reported above, and "end_time_s <= 0 s" would mislead.
  if (!(n.time_step_fraction > 0 && n.time_step_fraction <= kMaxDemStepFraction)) {
    out.push_back({"numerics.dem.time_step_fraction", text(n.time_step_fraction),
                   fmt::format("(0, {}]", kMaxDemStepFraction),
                   fmt::format("the DEM step must stay below {} Rayleigh times: at most {:.4g} s for these "
                               "particles (T_R = {:.4g} s)",
                               kMaxDemStepFraction, kMaxDemStepFraction * rayleigh, rayleigh)});
  } else if (std::isfinite(s.end_time_s) && std::isfinite(rayleigh) && rayleigh > 0 &&
             s.end_time_s / (n.time_step_fraction * rayleigh) > kMaxDemSteps) {
    out.push_back({"end_time_s", text(s.end_time_s),
                   fmt::format("<= {:.4g} s with this DEM step", kMaxDemSteps * n.time_step_fraction * rayleigh),
                   "more than 5e9 DEM steps"});
  }
  check_open_low(out, "numerics.dem.skin_fraction", n.skin_fraction, 0.0, 2.0);
  check_range(out, "numerics.dem.normal_damping_ratio", n.normal_damping_ratio, 0.0, 1.0);
  check_open_low(out, "numerics.dem.void_fraction", n.void_fraction, 0.0, 1.0);

  const Outputs& o = s.outputs;
  if (std::isfinite(s.end_time_s) && s.end_time_s > 0) {
    check_range(out, "outputs.dem_sample_interval_s", o.dem_sample_interval_s, s.end_time_s / 1e6, s.end_time_s,
                "at most 1e6 samples, at most end_time_s");
    if (o.snapshot_times_s.size() > 1000) {
      out.push_back({"outputs.snapshot_times_s", fmt::format("{} times", o.snapshot_times_s.size()), "<= 1000", ""});
    }
    for (std::size_t i = 0; i < o.snapshot_times_s.size(); ++i) {
      const double t = o.snapshot_times_s[i];
      if (!(t >= 0 && t <= s.end_time_s) || (i > 0 && !(t > o.snapshot_times_s[i - 1]))) {
        out.push_back({fmt::format("outputs.snapshot_times_s[{}]", i), text(t),
                       fmt::format("[0, {}], increasing", s.end_time_s), ""});
        break;
      }
    }
  }
}

void check_bubble_numerics(const Scene& s, FieldViolations& out, bool single_bubble);
void check_acoustic(const Scene& s, const EffectPlan& plan, FieldViolations& out);
void check_acoustic_time_step(const Scene& s, const EffectPlan& plan, FieldViolations& out);

// Largest acoustic grid a job may ask for (cells): ~2 GB of fields.
constexpr double kMaxAcousticCells = 5e7;

void check_acoustic(const Scene& s, const EffectPlan& plan, FieldViolations& out) {
  const Crucible& c = s.crucible;
  check_open_low(out, "crucible.radius_m", c.radius_m, 0.0, 10.0);
  check_open_low(out, "crucible.liquid_height_m", c.liquid_height_m, 0.0, 10.0);
  const Sonotrode& so = s.sonotrode;
  if (!(so.tip_radius_m >= 0 && so.tip_radius_m < c.radius_m)) {
    out.push_back({"sonotrode.tip_radius_m", text(so.tip_radius_m), fmt::format("[0, {})", c.radius_m),
                   "inside the crucible (crucible.radius_m)"});
  }
  if (!(so.immersion_depth_m >= 0 && so.immersion_depth_m < c.liquid_height_m)) {
    out.push_back({"sonotrode.immersion_depth_m", text(so.immersion_depth_m),
                   fmt::format("[0, {})", c.liquid_height_m), "above the bottom (crucible.liquid_height_m)"});
  }
  check_open_low(out, "sonotrode.frequency_hz", so.frequency_hz, 0.0, 1e7);
  check_range(out, "sonotrode.amplitude_m", so.amplitude_m, 0.0, 1e-3);
  check_range(out, "bubbles.number_density_per_m3", s.bubbles.number_density_per_m3, 0.0, 1e18);
  // The bubble field is a dilute bubbly liquid (the melt's rho c^2, each
  // bubble alone in an unbounded melt): at a void fraction of 0.1 at rest
  // the bubbles are 3.5 R0 apart. Beyond it the model means nothing, and
  // the cells' stiff local feedback makes the run crawl (at the old limit
  // 1e18 /m3, phi = 4e3 for R0 = 10 um: on a 5 mm grid no progress in 15 s
  // and a stop request still unanswered 45 s later).
  if (plan.bubble_field && finite_positive(s.bubbles.equilibrium_radius_m)) {
    constexpr double kMaxVoidFraction = 0.1;
    const double r0 = s.bubbles.equilibrium_radius_m;
    const double bubble_volume = 4.0 / 3.0 * std::numbers::pi * r0 * r0 * r0;
    if (s.bubbles.number_density_per_m3 * bubble_volume > kMaxVoidFraction) {
      out.push_back({"bubbles.number_density_per_m3", text(s.bubbles.number_density_per_m3),
                     fmt::format("[0, {:.4g}] for equilibrium_radius_m = {}", kMaxVoidFraction / bubble_volume, r0),
                     fmt::format("void fraction 4/3 pi n0 R0^3 = {:.3g}; the bubble field is valid up to {}",
                                 s.bubbles.number_density_per_m3 * bubble_volume, kMaxVoidFraction)});
    }
  }

  const AcousticNumerics& n = s.numerics.acoustic;
  check_range(out, "numerics.acoustic.grid_spacing_m", n.grid_spacing_m, 1e-5, 0.1);
  if (n.spatial_order != 2 && n.spatial_order != 4 && n.spatial_order != 6) {
    out.push_back({"numerics.acoustic.spatial_order", std::to_string(n.spatial_order), "one of [2, 4, 6]", ""});
  }
  if (n.time_scheme != "rk4" && n.time_scheme != "leapfrog") {
    out.push_back({"numerics.acoustic.time_scheme", n.time_scheme, "one of [rk4, leapfrog]", ""});
  }
  check_open_low(out, "numerics.acoustic.courant_fraction", n.courant_fraction, 0.0, 1.0,
                 "a fraction of the scheme's stability limit");
  // The bubble source enters after the wave update; leapfrog's pressure
  // update is centred on it, RK4's velocity stages never see it, which
  // mis-damps the bubbly mode and lets it grow (tests/physics/
  // test_bubbly_dispersion.cpp shows both).
  if (n.time_scheme == "rk4" && plan.bubble_field) {
    out.push_back({"numerics.acoustic.time_scheme", "rk4", "leapfrog (with bubbles)",
                   "the bubble source is coupled by splitting, stable and 2nd order only with leapfrog; use "
                   "rk4 for bubble-free runs"});
  }
  if (finite_positive(n.grid_spacing_m) && finite_positive(c.radius_m) && finite_positive(c.liquid_height_m)) {
    const double cells = std::ceil(c.radius_m / n.grid_spacing_m) * std::ceil(c.liquid_height_m / n.grid_spacing_m);
    if (cells > kMaxAcousticCells) {
      out.push_back({"numerics.acoustic.grid_spacing_m", text(n.grid_spacing_m),
                     fmt::format(">= {:.3g} for this crucible", n.grid_spacing_m * std::sqrt(cells / kMaxAcousticCells)),
                     fmt::format("{:.3g} cells; at most 5e7", cells)});
    }
  }
  check_acoustic_time_step(s, plan, out);

  const Outputs& o = s.outputs;
  check_range(out, "outputs.probe_samples_per_period", o.probe_samples_per_period, 2.0, 1e5);
  // Points the acoustic stage samples must lie in the melt, not in the
  // sonotrode's body (r < tip radius, above the tip).
  auto in_sonotrode = [&](double r, double z) { return r < so.tip_radius_m && z > -so.immersion_depth_m; };
  for (std::size_t i = 0; i < o.probes.size(); ++i) {
    const auto& p = o.probes[i];
    check_range(out, fmt::format("outputs.probes[{}].r_m", i).c_str(), p.r_m, 0.0, c.radius_m, "inside the crucible");
    check_range(out, fmt::format("outputs.probes[{}].z_m", i).c_str(), p.z_m, -c.liquid_height_m, 0.0,
                "in the melt: between -liquid_height_m and the free surface at 0");
    if (in_sonotrode(p.r_m, p.z_m)) {
      out.push_back({fmt::format("outputs.probes[{}]", i), fmt::format("(r = {}, z = {})", p.r_m, p.z_m),
                     fmt::format("outside the sonotrode (r >= {} or z <= -{})", so.tip_radius_m, so.immersion_depth_m),
                     "the point lies inside the sonotrode's body"});
    }
  }
  // The coupled scene samples the melt at every cluster centre.
  if (plan.coupled) {
    // Computed one at a time, never built: the grid's counts are capped
    // (plan/scene_caps.cpp) but still up to a million clusters.
    const auto& g = s.clusters.grid;
    const bool from_grid = s.clusters.centres_m.empty();
    const std::size_t count = from_grid ? static_cast<std::size_t>(std::max(0, g.rows)) *
                                              static_cast<std::size_t>(std::max(0, g.columns))
                                        : s.clusters.centres_m.size();
    auto centre = [&](std::size_t k) -> Vec3 {
      if (!from_grid) return s.clusters.centres_m[k];
      const auto row = static_cast<double>(k / static_cast<std::size_t>(g.columns));
      const auto col = static_cast<double>(k % static_cast<std::size_t>(g.columns));
      return {g.first_column_x_m + col * g.column_spacing_m, g.first_row_y_m - row * g.row_spacing_m, 0.0};
    };
    for (std::size_t k = 0; k < count; ++k) {
      const Vec3 ck = centre(k);
      const double r = std::hypot(ck.x, ck.z), z = ck.y;
      if (!(r <= c.radius_m && z >= -c.liquid_height_m && z <= 0) || in_sonotrode(r, z)) {
        out.push_back({from_grid ? std::string("clusters.grid") : fmt::format("clusters.centres_m[{}]", k),
                       fmt::format("cluster {} at (x = {}, y = {}, z = {})", k + 1, ck.x, ck.y, ck.z),
                       fmt::format("in the melt: hypot(x, z) <= {}, -{} <= y <= 0, outside the sonotrode",
                                   c.radius_m, c.liquid_height_m),
                       "the acoustic stage gives each cluster the sound at its centre"});
        break;
      }
    }
  }
  if (o.peak_valley_cluster < 1) {
    out.push_back({"outputs.peak_valley_cluster", std::to_string(o.peak_valley_cluster), ">= 1",
                   "clusters are numbered from 1"});
  }
  for (std::size_t i = 0; i < o.field_snapshot_times_s.size(); ++i) {
    const double t = o.field_snapshot_times_s[i];
    if (!(t >= 0 && t <= s.end_time_s) || (i > 0 && !(t > o.field_snapshot_times_s[i - 1]))) {
      out.push_back({fmt::format("outputs.field_snapshot_times_s[{}]", i), text(t),
                     fmt::format("[0, {}], increasing", s.end_time_s), ""});
      break;
    }
  }
}

void check_acoustic_time_step(const Scene& s, const EffectPlan& plan, FieldViolations& out) {
  if (!out.empty()) return;  // the grid and scheme must be valid to know the limit
  const acoustic::AcousticSettings settings = acoustic_settings_for(s, plan);
  const double limit = acoustic::max_stable_time_step_s(settings);
  const double dt = s.numerics.acoustic.time_step_s;
  if (!std::isnan(dt) && !(dt > 0 && dt <= limit)) {
    out.push_back({"numerics.acoustic.time_step_s", text(dt), fmt::format("(0, {:.6g}]", limit),
                   fmt::format("the largest stable step of {} with order {} on this grid is {:.6g} s",
                               s.numerics.acoustic.time_scheme, s.numerics.acoustic.spatial_order, limit)});
  }
  const double steps = s.end_time_s / (std::isnan(dt) ? s.numerics.acoustic.courant_fraction * limit : dt);
  // !(<=) refuses an infinite count too: a courant_fraction of 1e-320 makes
  // the step underflow to 0 (found by tests/unit/test_scene_fuzz.cpp).
  if (!(steps <= 1e9)) {
    out.push_back({"end_time_s", text(s.end_time_s), "at most 1e9 acoustic steps", "the run would never finish"});
  }
}

}  // namespace

double rayleigh_time_s(const Particles& p) {
  const double shear_modulus = p.youngs_modulus_pa / (2 * (1 + p.poisson_ratio));
  return std::numbers::pi * p.radius_m * std::sqrt(p.density_kg_m3 / shear_modulus) /
         (0.1631 * p.poisson_ratio + 0.8766);
}

void resolve_defaults(Scene& s) {
  if (std::isnan(s.bubbles.initial_radius_m)) s.bubbles.initial_radius_m = s.bubbles.equilibrium_radius_m;
  if (std::isnan(s.pulse.bubble_radius_m)) s.pulse.bubble_radius_m = s.bubbles.equilibrium_radius_m;
  for (auto& p : s.particles.explicit_particles) {
    if (std::isnan(p.radius_m)) p.radius_m = s.particles.radius_m;
  }
  if (std::isnan(s.outputs.dem_sample_interval_s) && finite_positive(s.end_time_s)) {
    s.outputs.dem_sample_interval_s = s.end_time_s / 400.0;
  }
  const double period = shortest_period_or_nan(s, plan_effects_as_resolved(s));
  if (std::isnan(s.numerics.bubble.max_step_s) && std::isfinite(period)) {
    s.numerics.bubble.max_step_s = period / 20.0;
  }
  if (std::isnan(s.outputs.sample_interval_s) && finite_positive(s.outputs.samples_per_period)) {
    // Resolve the shortest period in play, the drive's or the bubble's own
    // ring-down (a 10 um bubble in Al rings at ~320 kHz under a 17.7 kHz
    // drive): sampled by the drive alone, the ringing would alias into
    // slow false oscillations.
    if (std::isfinite(period)) s.outputs.sample_interval_s = period / s.outputs.samples_per_period;
  }
}

FieldViolations validate(const Scene& s) {
  // The caps first, and alone when one fails: the checks below loop over
  // the repeated fields and grid counts these bound.
  FieldViolations out = check_scene_caps(s);
  if (!out.empty()) return out;

  if (std::isnan(s.end_time_s)) {
    out.push_back({"end_time_s", "(unset)", "(0, 100]", "the simulated time span is required"});
  } else {
    check_open_low(out, "end_time_s", s.end_time_s, 0.0, 100.0);
  }

  const Melt& m = s.melt;
  check_range(out, "melt.density_kg_m3", m.density_kg_m3, 1.0, 3e4);
  check_range(out, "melt.sound_speed_m_s", m.sound_speed_m_s, 1.0, 2e4);
  check_range(out, "melt.viscosity_pa_s", m.viscosity_pa_s, 0.0, 10.0);
  check_range(out, "melt.surface_tension_n_m", m.surface_tension_n_m, 0.0, 10.0);
  check_range(out, "melt.ambient_pressure_pa", m.ambient_pressure_pa, 1.0, 1e9);
  check_range(out, "melt.bulk_modulus_pa", m.bulk_modulus_pa, 0.0, 1e13);
  check_open_low(out, "melt.temperature_k", m.temperature_k, 0.0, 1e4);
  // The gas must be under positive pressure at rest: p_g0 = p_0 + 2 sigma/R0 - p_v > 0.
  {
    const double max_vapour = m.ambient_pressure_pa +
                              2 * m.surface_tension_n_m / s.bubbles.equilibrium_radius_m;
    if (!(m.vapour_pressure_pa >= 0 && m.vapour_pressure_pa < max_vapour)) {
      out.push_back({"melt.vapour_pressure_pa", text(m.vapour_pressure_pa),
                     fmt::format("[0, {}) (below p_0 + 2 sigma / R0)", max_vapour),
                     "the gas pressure at rest must stay positive"});
    }
  }

  const Bubbles& b = s.bubbles;
  check_range(out, "bubbles.equilibrium_radius_m", b.equilibrium_radius_m, 1e-9, 1e-2);
  check_range(out, "bubbles.polytropic_exponent", b.polytropic_exponent, 1.0, 5.0 / 3.0,
              "between isothermal (1) and adiabatic monatomic gas (5/3)");
  if (std::isfinite(b.equilibrium_radius_m) && b.equilibrium_radius_m > 0) {
    check_range(out, "bubbles.initial_radius_m", b.initial_radius_m, 1e-3 * b.equilibrium_radius_m,
                1e3 * b.equilibrium_radius_m, "within 1e-3 to 1e3 times equilibrium_radius_m");
  }
  check_range(out, "bubbles.initial_wall_velocity_m_s", b.initial_wall_velocity_m_s,
              -m.sound_speed_m_s, m.sound_speed_m_s, "|dR/dt| below the sound speed");

  // The effects, resolved once; their violations follow the range checks.
  FieldViolations effect_violations;
  const EffectPlan plan = plan_effects(s, &effect_violations);
  const bool bubble_stage = plan.bubble_model.has_value();
  // One bubble under a prescribed drive (no wave solver).
  const bool single_bubble = plan.single_bubble;
  const PressureDrive& d = s.drive;
  if (single_bubble) {
  check_range(out, "drive.static_pressure_pa", d.static_pressure_pa, -m.ambient_pressure_pa, 1e9,
              "ambient plus static pressure must not be negative");
  if (d.waveform == PressureDrive::Waveform::kHarmonic) {
    check_range(out, "drive.harmonic.amplitude_pa", d.harmonic.amplitude_pa, 0.0, 1e9);
    check_open_low(out, "drive.harmonic.frequency_hz", d.harmonic.frequency_hz, 0.0, 1e9);
    check_range(out, "drive.harmonic.phase_rad", d.harmonic.phase_rad, -1e3, 1e3);
  } else if (d.waveform == PressureDrive::Waveform::kTable) {
    const auto& t = d.table;
    if (t.time_s.size() != t.pressure_pa.size()) {
      out.push_back({"drive.table.pressure_pa", fmt::format("{} values", t.pressure_pa.size()),
                     fmt::format("{} values (one per time_s)", t.time_s.size()),
                     "time_s and pressure_pa must have equal length"});
    } else if (t.time_s.size() < 2) {
      out.push_back({"drive.table.time_s", fmt::format("{} points", t.time_s.size()), ">= 2 points",
                     "a table needs at least two points"});
    }
    for (std::size_t i = 0; i < t.time_s.size(); ++i) {
      const bool increasing = i == 0 || t.time_s[i] > t.time_s[i - 1];
      if (!std::isfinite(t.time_s[i]) || !increasing) {
        out.push_back({fmt::format("drive.table.time_s[{}]", i), text(t.time_s[i]),
                       i == 0 ? "finite" : fmt::format("> {}", t.time_s[i - 1]),
                       "times must be finite and strictly increasing"});
        break;
      }
    }
    for (std::size_t i = 0; i < t.pressure_pa.size(); ++i) {
      if (!(std::abs(t.pressure_pa[i]) <= 1e9)) {
        out.push_back({fmt::format("drive.table.pressure_pa[{}]", i), text(t.pressure_pa[i]),
                       "[-1e9, 1e9]", ""});
        break;
      }
    }
  }
  }  // single_bubble

  out.insert(out.end(), effect_violations.begin(), effect_violations.end());
  if (plan.acoustic_stage) check_acoustic(s, plan, out);
  if (plan.dem) check_dem(s, out);

  if (bubble_stage) check_bubble_numerics(s, out, single_bubble);
  return out;
}

namespace {
void check_bubble_numerics(const Scene& s, FieldViolations& out, bool single_bubble) {
  const BubbleNumerics& n = s.numerics.bubble;
  check_range(out, "numerics.bubble.relative_tolerance", n.relative_tolerance, 1e-14, 1e-2);
  check_range(out, "numerics.bubble.min_step_s", n.min_step_s, 1e-30, 1e-9);
  // A derived default is missing only when its inputs are invalid, which
  // is then reported already; say it only if nothing else explains it.
  const bool inputs_reported = !out.empty();
  if (std::isnan(n.max_step_s)) {
    if (!inputs_reported) {
      out.push_back({"numerics.bubble.max_step_s", "(unset)", "> min_step_s",
                     "no default can be derived from the bubble and drive fields"});
    }
  } else if (!(n.max_step_s > n.min_step_s && n.max_step_s <= 1.0)) {
    out.push_back({"numerics.bubble.max_step_s", text(n.max_step_s),
                   fmt::format("({}, 1]", n.min_step_s), "must exceed min_step_s"});
  }
  if (!(n.initial_step_s >= n.min_step_s && n.initial_step_s <= 1.0)) {
    out.push_back({"numerics.bubble.initial_step_s", text(n.initial_step_s),
                   fmt::format("[{}, 1]", n.min_step_s), "at least min_step_s"});
  }
  if (n.max_step_count < 1000) {
    out.push_back({"numerics.bubble.max_step_count", fmt::format("{}", n.max_step_count), ">= 1000", ""});
  }

  if (!single_bubble) return;  // the sampled series below are the single bubble's
  const Outputs& o = s.outputs;
  check_range(out, "outputs.samples_per_period", o.samples_per_period, 2.0, 1e5);
  if (std::isnan(o.sample_interval_s)) {
    if (!inputs_reported) {
      out.push_back({"outputs.sample_interval_s", "(unset)", "> 0",
                     "no default can be derived from the bubble and drive fields"});
    }
  } else if (std::isfinite(s.end_time_s) && s.end_time_s > 0) {
    const double min_interval = s.end_time_s / kMaxSamplesPerSeries;
    check_range(out, "outputs.sample_interval_s", o.sample_interval_s, min_interval, s.end_time_s,
                "at most 5e7 samples per series, at most end_time_s");
  }
}
}  // namespace

FieldViolations prepare_scene(Scene& scene) {
  resolve_defaults(scene);
  return validate(scene);
}

}  // namespace sonodem
