// The knob runners of `sonodem-study accuracy`. See study_knobs.hpp and
// README "What accuracy costs" for what each measures and why.
//
// Conventions: every ladder is built coarse to fine; the finest setting is
// the baseline of the speed-ups; where the reference is a run, it is the
// finest setting of the ladder and at least two refinements finer than the
// settings whose error matters. The observed order is put on the finest
// row of a ladder, from its three finest levels: with an analytic
// reference, the least-squares slope of log(error) against log(setting);
// with a run as reference, Richardson's p = ln(|q1 - q2| / |q2 - q3|) / ln r
// of the measured quantity q on three levels at a constant ratio r (it
// needs no reference at all), or, for a whole trace, the slope of the
// errors of the three finest non-reference levels.
#include "study_knobs.hpp"

#include "coupled_outcome_knobs.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "acoustic/acoustic_settings.hpp"
#include "acoustic/acoustic_solver.hpp"
#include "acoustic/stability.hpp"
#include "acoustic_stage/acoustic_stage.hpp"
#include "analysis/adhesive_impact.hpp"
#include "analysis/crucible_modes.hpp"
#include "analysis/hertz_impact.hpp"
#include "analysis/jkr_loop_energy.hpp"
#include "analysis/rayleigh_collapse.hpp"
#include "analysis/standing_wave.hpp"
#include "plan/acoustic_settings_for.hpp"
#include "dem/contact/pair_properties.hpp"
#include "dem/dem_system.hpp"
#include "core/memory_result_sink.hpp"
#include "run/simulation.hpp"
#include "core/solver_error.hpp"
#include "plan/cost_estimate.hpp"
#include "plan/validation.hpp"

namespace sonodem::study {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kPi = std::numbers::pi;
constexpr double kInf = std::numeric_limits<double>::infinity();

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Runs f once, and again while all runs so far took less than a minimum
// total (at most 25 runs), so that a run of a few milliseconds is timed
// from several; keeps the best wall time (the one least disturbed by other
// work on a shared machine) and the last result.
template <class F>
auto timed(const StudyOptions& o, F&& f) {
  const double min_total_s = o.quick ? 0.03 : 0.25;
  using Result = decltype(f());
  std::optional<Result> result;
  double best = kInf, total = 0;
  int runs = 0;
  do {
    const auto t0 = Clock::now();
    result.emplace(f());
    const double s = seconds_since(t0);
    best = std::min(best, s);
    total += s;
    ++runs;
  } while ((total < min_total_s || (runs < 2 && best < 0.2)) && runs < 25);
  return std::pair<Result, double>(std::move(*result), best);
}

// Least-squares slope of log(y) against log(x); NaN unless there are two
// points or more, all positive.
double log_slope(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() < 2 || x.size() != y.size()) return kNaN;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(x[i] > 0 && y[i] > 0)) return kNaN;
    const double lx = std::log(x[i]), ly = std::log(y[i]);
    sx += lx;
    sy += ly;
    sxx += lx * lx;
    sxy += lx * ly;
  }
  const double n = static_cast<double>(x.size());
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

// Richardson's observed order from three levels at a constant ratio r > 1.
double richardson_order(double coarse, double mid, double fine, double ratio) {
  const double a = std::abs(coarse - mid), b = std::abs(mid - fine);
  if (!(a > 0 && b > 0)) return kNaN;
  return std::log(a / b) / std::log(ratio);
}

// The order from the errors of the last three entries (ladder coarse to
// fine): slope of log(error) against log(spacing), where spacing is the
// setting itself when finer means smaller, else its inverse.
double order_from_last_three(const std::vector<double>& setting, const std::vector<double>& error,
                             bool finer_is_smaller) {
  if (setting.size() < 3) return kNaN;
  std::vector<double> x, y;
  for (std::size_t i = setting.size() - 3; i < setting.size(); ++i) {
    x.push_back(finer_is_smaller ? setting[i] : 1.0 / setting[i]);
    y.push_back(error[i]);
  }
  return log_slope(x, y);
}

std::string g3(double v) { return fmt::format("{:.3g}", v); }

Scene prepared(Scene s) {
  const FieldViolations problems = prepare_scene(s);
  if (!problems.empty()) {
    const auto& p = problems.front();
    throw std::runtime_error(fmt::format("study scene '{}' is invalid: {} = {} (valid {}) {}", s.name, p.field,
                                         p.value, p.valid_range, p.description));
  }
  return s;
}

struct SceneRun {
  MemoryResultSink sink;
  RunReport report;
  std::string error;  // SolverError message; empty when the run succeeded
  const std::vector<double>& values(const std::string& key) const { return sink.values(key); }
  const std::vector<double>& times(const std::string& key) const { return sink.times(key); }
  double summary(const std::string& key) const {
    const auto it = report.summary.find(key);
    return it == report.summary.end() ? kNaN : it->second;
  }
};

SceneRun run_scene(const Scene& scene, int threads) {
  SceneRun r;
  RunControl control;
  control.threads = std::max(1, threads);
  try {
    r.report = run_simulation(scene, r.sink, control);
  } catch (const SolverError& e) {
    r.error = e.what();
    r.report = r.sink.report();
  }
  return r;
}

double max_of(const std::vector<double>& v) { return v.empty() ? kNaN : *std::max_element(v.begin(), v.end()); }
double min_of(const std::vector<double>& v) { return v.empty() ? kNaN : *std::min_element(v.begin(), v.end()); }

// Marks the last row of [first, rows.end()) as the baseline (the finest
// setting) and puts the observed order there.
void close_ladder(std::vector<Row>& rows, std::size_t first, double order) {
  if (rows.size() <= first) return;
  rows.back().baseline = true;
  rows.back().observed_order = order;
}

// ===========================================================================
// Acoustics: the closed crucible's eigenmodes and the 1-D standing wave
// (the references in solver/analysis, shared with the acoustic tests).

// The paper's crucible (a = 6 cm, H = 17.5 cm, liquid Al) closed: no
// sonotrode, so its modes are analytic. Built as a scene so the grid and
// the step follow numerics.acoustic exactly as in a run.
acoustic::AcousticSettings closed_crucible(double h, int order, const std::string& scheme, double courant) {
  Scene s;
  s.name = "study-closed-crucible";
  s.end_time_s = 1e-3;
  s.effects.bubbles = "off";
  s.effects.acoustic = "linear";
  s.sonotrode.tip_radius_m = 0.0;
  s.sonotrode.amplitude_m = 0.0;
  s.numerics.acoustic.grid_spacing_m = h;
  s.numerics.acoustic.spatial_order = order;
  s.numerics.acoustic.time_scheme = scheme;
  s.numerics.acoustic.courant_fraction = courant;
  return acoustic_settings_for(prepared(s));
}

struct ModeResult {
  double frequency_hz = kNaN;
  double exact_hz = kNaN;
  double cell_steps = 0;
};

// Starts the mode p = J0(j'_{0,m} r / a) sin((2n+1) pi z / 2H) at rest and
// measures its frequency from the zero crossings of the solution's
// projection onto the mode shape over `periods` periods.
ModeResult crucible_mode(const acoustic::AcousticSettings& settings, int m, int n, double periods) {
  acoustic::AcousticSolver solver(settings);
  const analysis::CrucibleMode mode = analysis::crucible_mode(m, n, settings.radius_m, settings.height_m);
  ModeResult out;
  out.exact_hz = mode.frequency_hz(settings.medium.sound_speed_m_s);
  auto shape = [&](double r, double z) { return mode.shape(r, z); };
  solver.set_state(shape);
  std::vector<double> weight(solver.pressure().size(), 0.0);
  for (int index : solver.fluid_cells()) {
    const auto [i, k] = solver.cell_ik(static_cast<std::size_t>(index));
    weight[static_cast<std::size_t>(index)] = shape(solver.cell_r_m(i), solver.cell_z_m(k)) * solver.cell_volume_m3(i);
  }
  const auto cells = solver.fluid_cells();
  auto projection = [&] {
    const auto p = std::as_const(solver).pressure();
    double sum = 0;
    for (int index : cells) sum += weight[static_cast<std::size_t>(index)] * p[static_cast<std::size_t>(index)];
    return sum;
  };
  std::vector<double> crossings;
  double previous = projection(), t_previous = solver.time_s();
  const double t_end = periods / out.exact_hz;
  while (solver.time_s() < t_end) {
    solver.step();
    const double current = projection();
    if ((previous < 0) != (current < 0)) {
      crossings.push_back(t_previous + (solver.time_s() - t_previous) * previous / (previous - current));
    }
    previous = current;
    t_previous = solver.time_s();
  }
  out.cell_steps = static_cast<double>(cells.size()) * static_cast<double>(solver.step_count());
  if (crossings.size() >= 2) {
    out.frequency_hz = static_cast<double>(crossings.size() - 1) / (2.0 * (crossings.back() - crossings.front()));
  }
  return out;
}

constexpr double kColumnHeight = 0.175;

struct ColumnResult {
  double error = kNaN;
  std::int64_t steps = 0;
};

// The 1-D standing wave p = sin(k z) cos(w t), k = 5 pi / 2H, in a column
// (planar_z) of `cells` cells, compared at t = 2.25 periods, where p's
// error is first order in the phase error (tests/physics/
// test_acoustic_solver.cpp, test 2). dt_s <= 0: courant_fraction 0.5.
ColumnResult standing_wave(int cells, int order, acoustic::TimeScheme scheme, double dt_s) {
  acoustic::AcousticSettings s;
  s.geometry = acoustic::Geometry::planar_z;
  s.height_m = kColumnHeight;
  s.axial_cells = cells;
  s.order = order;
  s.time_scheme = scheme;
  const double c = s.medium.sound_speed_m_s;
  const double h = kColumnHeight / cells;
  if (dt_s <= 0) dt_s = 0.5 * acoustic::max_stable_time_step_s(order, scheme, c, h, h, acoustic::Geometry::planar_z);
  const analysis::ColumnStandingWave wave = analysis::column_standing_wave(kColumnHeight, c);
  const double t_end = wave.comparison_time_s;
  const auto steps = static_cast<std::int64_t>(std::ceil(t_end / dt_s));
  s.time_step_s = t_end / static_cast<double>(steps);
  acoustic::AcousticSolver solver(s);
  solver.set_state([&](double, double z) { return wave.pressure(z, 0.0); });
  solver.advance(steps);
  ColumnResult out;
  out.steps = steps;
  out.error = 0;
  for (int cell = 0; cell < cells; ++cell) {
    const double exact = wave.pressure(solver.cell_z_m(cell), solver.time_s());
    out.error = std::max(out.error, std::abs(solver.pressure()[solver.cell(0, cell)] - exact));
  }
  return out;
}

std::string mode_reference(int m, int n, double f) {
  return fmt::format("analytic: f = (c/2pi) sqrt((j'_0{}/a)^2 + ({} pi/2H)^2) = {:.6g} Hz", m, 2 * n + 1, f);
}

KnobResult knob_acoustic_grid(const StudyOptions& o) {
  KnobResult k{"acoustic_grid", "acoustic grid spacing (numerics.acoustic.grid_spacing_m)", "h", {}, {}};
  {
    const std::string name = "crucible mode (1,1): leapfrog, order 6, C = 0.5 (production)";
    const std::vector<double> hs = o.quick ? std::vector<double>{4e-3, 2e-3, 1e-3}
                                           : std::vector<double>{4e-3, 2e-3, 1e-3, 0.5e-3, 0.25e-3};
    const double periods = o.quick ? 6 : 10;
    const std::size_t first = k.rows.size();
    std::vector<double> hv, err;
    for (double h : hs) {
      const auto settings = closed_crucible(h, 6, "leapfrog", 0.5);
      const auto [mode, wall] = timed(o, [&] { return crucible_mode(settings, 1, 1, periods); });
      Row r;
      r.case_name = name;
      r.value = g3(h * 1e3);
      r.value_number = h * 1e3;
      r.value_unit = "mm";
      r.error = std::abs(mode.frequency_hz / mode.exact_hz - 1);
      r.error_metric = "|f/f_exact - 1|";
      r.reference = mode_reference(1, 1, mode.exact_hz);
      r.wall_s = wall;
      r.note = fmt::format("{} x {} cells, {:.3g} cell-steps, {} periods", settings.radial_cells,
                           settings.axial_cells, mode.cell_steps, periods);
      k.rows.push_back(r);
      hv.push_back(h);
      err.push_back(r.error);
    }
    const double order = order_from_last_three(hv, err, true);
    close_ladder(k.rows, first, order);
    k.findings.push_back(fmt::format(
        "crucible mode (1,1), production numerics: observed order {:.2f} (the axis mirror is 2nd order in r and "
        "leapfrog 2nd order in time at a fixed Courant number, so the 6th-order stencil does not set the order "
        "here)",
        order));
  }
  const std::vector<int> cells = o.quick ? std::vector<int>{12, 24, 48} : std::vector<int>{12, 24, 48, 96};
  for (const bool rk4 : {true, false}) {
    const std::string name = rk4 ? "1-D standing wave: order 6, RK4 at c dt = 0.05 h_min (spatial error alone)"
                                 : "1-D standing wave: order 6, leapfrog, C = 0.5";
    const double c = 4600.0;
    const double dt_rk4 = 0.05 * (kColumnHeight / cells.back()) / c;
    const std::size_t first = k.rows.size();
    std::vector<double> hv, err;
    for (int n : cells) {
      const double h = kColumnHeight / n;
      const auto [res, wall] = timed(o, [&] {
        return standing_wave(n, 6, rk4 ? acoustic::TimeScheme::rk4 : acoustic::TimeScheme::leapfrog,
                             rk4 ? dt_rk4 : 0.0);
      });
      Row r;
      r.case_name = name;
      r.value = g3(h * 1e3);
      r.value_number = h * 1e3;
      r.value_unit = "mm";
      r.error = res.error;
      r.error_metric = "max |p - p_exact| / amplitude";
      r.reference = "analytic: p = sin(kz) cos(wt), k = 5 pi/2H, at t = 2.25 periods";
      r.wall_s = wall;
      r.note = fmt::format("{} cells, {} steps", n, res.steps);
      k.rows.push_back(r);
      hv.push_back(h);
      err.push_back(res.error);
    }
    const double order = order_from_last_three(hv, err, true);
    close_ladder(k.rows, first, order);
    k.findings.push_back(fmt::format("{}: observed order {:.2f} (design order {})", name, order, rk4 ? 6 : 2));
  }
  return k;
}

KnobResult knob_stencil_order(const StudyOptions& o) {
  KnobResult k{"stencil_order", "spatial order of the staggered stencil (numerics.acoustic.spatial_order)",
               "order", {}, {}};
  const double h = 2.5e-3, periods = o.quick ? 6 : 10;
  const int cells = 24;
  const double c = 4600.0;
  struct Case {
    std::string name;
    std::function<std::pair<double, std::string>(int)> run;  // order -> (error, note)
    std::string metric, reference;
  };
  std::vector<Case> cases;
  cases.push_back({"crucible mode (1,1), h = 2.5 mm, leapfrog, C = 0.5",
                   [&](int order) {
                     const auto settings = closed_crucible(h, order, "leapfrog", 0.5);
                     const ModeResult m = crucible_mode(settings, 1, 1, periods);
                     return std::pair{std::abs(m.frequency_hz / m.exact_hz - 1),
                                      fmt::format("{} x {} cells", settings.radial_cells, settings.axial_cells)};
                   },
                   "|f/f_exact - 1|", "analytic eigenfrequency of mode (1,1)"});
  cases.push_back({"1-D standing wave, 24 cells, RK4 at c dt = 0.05 h (spatial error alone)",
                   [&](int order) {
                     const ColumnResult r = standing_wave(cells, order, acoustic::TimeScheme::rk4,
                                                          0.05 * (kColumnHeight / cells) / c);
                     return std::pair{r.error, fmt::format("{} steps", r.steps)};
                   },
                   "max |p - p_exact| / amplitude", "analytic standing wave"});
  cases.push_back({"1-D standing wave, 24 cells, leapfrog, C = 0.5",
                   [&](int order) {
                     const ColumnResult r = standing_wave(cells, order, acoustic::TimeScheme::leapfrog, 0.0);
                     return std::pair{r.error, fmt::format("{} steps", r.steps)};
                   },
                   "max |p - p_exact| / amplitude", "analytic standing wave"});
  for (const auto& cs : cases) {
    for (int order : {2, 4, 6}) {
      const auto [res, wall] = timed(o, [&] { return cs.run(order); });
      Row r;
      r.case_name = cs.name;
      r.value = std::to_string(order);
      r.value_number = order;
      r.error = res.first;
      r.error_metric = cs.metric;
      r.reference = cs.reference;
      r.wall_s = wall;
      r.baseline = order == 6;
      r.note = res.second;
      k.rows.push_back(r);
    }
  }
  return k;
}

KnobResult knob_courant_fraction(const StudyOptions& o) {
  KnobResult k{"courant_fraction", "acoustic time step as a fraction of the stability limit "
                                   "(numerics.acoustic.courant_fraction)",
               "fraction", {}, {}};
  const std::string name = "crucible mode (0,2), h = 2.5 mm, order 6, leapfrog";
  const std::vector<double> fractions = o.quick ? std::vector<double>{0.99, 0.5, 0.4, 0.2, 0.1}
                                                : std::vector<double>{0.99, 0.8, 0.5, 0.4, 0.2, 0.1, 0.05};
  const double periods = o.quick ? 6 : 10;
  std::vector<double> f, err;
  for (double fraction : fractions) {
    const auto settings = closed_crucible(2.5e-3, 6, "leapfrog", fraction);
    const auto [mode, wall] = timed(o, [&] { return crucible_mode(settings, 0, 2, periods); });
    Row r;
    r.case_name = name;
    r.value = g3(fraction);
    r.value_number = fraction;
    r.value_unit = "of the limit";
    r.error = std::abs(mode.frequency_hz / mode.exact_hz - 1);
    r.error_metric = "|f/f_exact - 1|";
    r.reference = mode_reference(0, 2, mode.exact_hz);
    r.wall_s = wall;
    r.note = fmt::format("dt = {:.3g} s", settings.time_step_s);
    k.rows.push_back(r);
    f.push_back(mode.frequency_hz);
    err.push_back(r.error);
  }
  const std::size_t n = f.size();
  const double order = richardson_order(f[n - 3], f[n - 2], f[n - 1], fractions[n - 3] / fractions[n - 2]);
  close_ladder(k.rows, 0, order);
  const double slope = order_from_last_three(fractions, err, true);
  k.findings.push_back(fmt::format(
      "{}: observed order in dt {:.2f} (Richardson on f over fractions {:g}, {:g}, {:g}; error slope against the "
      "analytic f {:.2f}); leapfrog is 2nd order in time",
      name, order, fractions[n - 3], fractions[n - 2], fractions[n - 1], slope));
  return k;
}

// ===========================================================================
// Bubbles: the single-bubble stage through scenes.

constexpr double kDriveHz = 17.7e3;

Scene driven_bubble(const std::string& model, double amplitude_pa, double periods, double rtol,
                    double samples_per_drive_period) {
  Scene s;
  s.name = "study-bubble";
  s.effects.bubbles = model;
  s.drive.waveform = PressureDrive::Waveform::kHarmonic;
  s.drive.harmonic.amplitude_pa = amplitude_pa;
  s.drive.harmonic.frequency_hz = kDriveHz;
  s.end_time_s = periods / kDriveHz;
  s.outputs.sample_interval_s = 1.0 / (kDriveHz * samples_per_drive_period);
  s.numerics.bubble.relative_tolerance = rtol;
  return prepared(s);
}

// The empty-cavity (Rayleigh) collapse: no surface tension or viscosity,
// R(0) = 10 R0 at rest, no drive (amplitude 0): the gas (6 Pa at 10 R0) is
// negligible until the last instants, so the first minimum comes at the
// Rayleigh time 0.914681 R_max sqrt(rho / p0) (analysis/rayleigh_collapse.hpp).
double rayleigh_collapse_time(const Scene& s) {
  return analysis::rayleigh_collapse_time_s(s.bubbles.initial_radius_m, s.melt.density_kg_m3,
                                            s.melt.ambient_pressure_pa);
}

Scene empty_cavity(const std::string& model, double rtol) {
  Scene s;
  s.name = "study-empty-cavity";
  s.effects.bubbles = model;
  s.melt.surface_tension_n_m = 0;
  s.melt.viscosity_pa_s = 0;
  s.bubbles.initial_radius_m = 10 * s.bubbles.equilibrium_radius_m;
  s.drive.waveform = PressureDrive::Waveform::kHarmonic;
  s.drive.harmonic.amplitude_pa = 0;
  s.drive.harmonic.frequency_hz = kDriveHz;
  const double t_c = rayleigh_collapse_time(s);
  s.end_time_s = 1.1 * t_c;
  s.outputs.sample_interval_s = t_c / 20000;
  s.numerics.bubble.relative_tolerance = rtol;
  return prepared(s);
}

// The first minimum of R: where dR/dt first turns from negative to
// non-negative, linearly interpolated between samples.
double first_minimum_time(const SceneRun& r) {
  const auto& t = r.times("bubble/wall_velocity");
  const auto& v = r.values("bubble/wall_velocity");
  for (std::size_t i = 1; i < v.size(); ++i) {
    if (v[i - 1] < 0 && v[i] >= 0) return t[i - 1] + (t[i] - t[i - 1]) * (-v[i - 1]) / (v[i] - v[i - 1]);
  }
  return kNaN;
}

struct BubbleRun {
  SceneRun run;
  double steps = 0;
};

BubbleRun run_bubble(const Scene& s) {
  BubbleRun b{run_scene(s, 1), 0};
  b.steps = b.run.summary("bubble.steps_accepted") + b.run.summary("bubble.steps_rejected");
  return b;
}

std::string tol_text(double tol) { return fmt::format("{:.0e}", tol); }

KnobResult knob_bubble_tolerance(const StudyOptions& o) {
  KnobResult k{"bubble_tolerance", "Runge-Kutta-Merson relative tolerance (numerics.bubble.relative_tolerance)",
               "rtol", {}, {}};
  const std::vector<double> tolerances =
      o.quick ? std::vector<double>{1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-10}
              : std::vector<double>{1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-12};
  const double reference_tol = tolerances.back();
  struct Case {
    std::string name, metric;
    std::function<Scene(double)> scene;
    std::function<double(const SceneRun&)> quantity;  // a scalar (NaN: compare whole traces)
    bool trace = false;
  };
  const Scene probe = driven_bubble("rayleigh_plesset", 0.15e6, 3, 1e-8, 200);
  const double r0 = probe.bubbles.equilibrium_radius_m;
  std::vector<Case> cases = {
      {"RP, 0.15 MPa drive, 3 periods: R(t)", "max |R - R_ref| / R0 over 600 samples",
       [](double tol) { return driven_bubble("rayleigh_plesset", 0.15e6, 3, tol, 200); },
       [](const SceneRun&) { return kNaN; }, true},
      {"KM, 0.5 MPa drive (inertial collapses), 2 periods: R_max", "|R_max / R_max,ref - 1|",
       [](double tol) { return driven_bubble("keller_miksis", 0.5e6, 2, tol, 4000); },
       [](const SceneRun& r) { return max_of(r.values("bubble/radius")); }, false},
      {"RP, empty-cavity collapse from 10 R0: collapse time", "|t_c / t_c,ref - 1|",
       [](double tol) { return empty_cavity("rayleigh_plesset", tol); },
       [](const SceneRun& r) { return first_minimum_time(r); }, false},
  };
  for (const auto& cs : cases) {
    std::vector<BubbleRun> runs;
    std::vector<double> walls;
    for (double tol : tolerances) {
      const Scene scene = cs.scene(tol);
      auto [run, wall] = timed(o, [&] { return run_bubble(scene); });
      runs.push_back(std::move(run));
      walls.push_back(wall);
    }
    const SceneRun& ref = runs.back().run;
    const std::size_t first = k.rows.size();
    std::vector<double> q, err;
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const SceneRun& run = runs[i].run;
      Row r;
      r.case_name = cs.name;
      r.value = tol_text(tolerances[i]);
      r.value_number = tolerances[i];
      r.value_unit = "relative";
      r.error_metric = cs.metric;
      r.reference = fmt::format("run at rtol {}", tol_text(reference_tol));
      r.wall_s = walls[i];
      r.is_reference = i + 1 == runs.size();
      if (!run.error.empty()) {
        r.note = "failed: " + run.error;
      } else if (cs.trace) {
        const auto& a = run.values("bubble/radius");
        const auto& b = ref.values("bubble/radius");
        double worst = 0;
        for (std::size_t j = 0; j < std::min(a.size(), b.size()); ++j) worst = std::max(worst, std::abs(a[j] - b[j]));
        r.error = worst / r0;
      } else {
        const double qi = cs.quantity(run), qr = cs.quantity(ref);
        r.error = std::abs(qi / qr - 1);
        q.push_back(qi);
      }
      if (r.note.empty()) r.note = fmt::format("{:.0f} RKM steps", runs[i].steps);
      err.push_back(r.error);
      k.rows.push_back(r);
    }
    double order = kNaN;
    if (cs.trace) {
      // The errors of the three tightest tolerances below the reference.
      std::vector<double> tv(tolerances.begin(), tolerances.end() - 1), ev(err.begin(), err.end() - 1);
      order = order_from_last_three(tv, ev, true);
    } else if (q.size() >= 3) {
      const std::size_t n = q.size();
      order = richardson_order(q[n - 3], q[n - 2], q[n - 1], tolerances[n - 3] / tolerances[n - 2]);
    }
    close_ladder(k.rows, first, order);
    if (cs.name.find("empty-cavity") != std::string::npos && ref.error.empty()) {
      const double t_ref = first_minimum_time(ref), t_rayleigh = rayleigh_collapse_time(cs.scene(reference_tol));
      k.rows.back().note += fmt::format("; t_c = {:.6g} s, Rayleigh {:.6g} s ({:+.2e}: the gas cushion and sampling)",
                                        t_ref, t_rayleigh, t_ref / t_rayleigh - 1);
    }
    k.findings.push_back(fmt::format("{}: observed order in rtol {:.2f} ({})", cs.name, order,
                                     cs.trace ? "slope of the errors of the three tightest levels below the reference"
                                              : "Richardson on the three tightest levels"));
  }
  return k;
}

KnobResult knob_bubble_model(const StudyOptions& o) {
  KnobResult k{"bubble_model", "bubble model (effects.bubbles): Rayleigh-Plesset against Keller-Miksis", "model",
               {}, {}};
  const double tol = 1e-8, tight = 1e-11;
  struct Case {
    std::string name;
    double amplitude, periods;
  };
  for (const Case& cs : {Case{"0.15 MPa drive, 3 periods: R_max", 0.15e6, 3}, Case{"0.5 MPa drive, 2 periods: R_max", 0.5e6, 2}}) {
    struct Setting {
      std::string model;
      double rtol;
      bool reference;
    };
    const std::vector<Setting> settings = {{"rayleigh_plesset", tol, false}, {"keller_miksis", tol, false},
                                           {"keller_miksis", tight, true}};
    std::vector<std::pair<BubbleRun, double>> runs;
    for (const auto& st : settings) {
      const Scene s = driven_bubble(st.model, cs.amplitude, cs.periods, st.rtol, 4000);
      runs.push_back(timed(o, [&] { return run_bubble(s); }));
    }
    const double r_ref = max_of(runs.back().first.run.values("bubble/radius"));
    for (std::size_t i = 0; i < settings.size(); ++i) {
      const SceneRun& run = runs[i].first.run;
      Row r;
      r.case_name = cs.name;
      r.value = settings[i].reference ? "keller_miksis (rtol 1e-11)" : settings[i].model;
      r.error = std::abs(max_of(run.values("bubble/radius")) / r_ref - 1);
      r.error_metric = "|R_max / R_max,KM - 1|";
      r.reference = "Keller-Miksis at rtol 1e-11";
      r.wall_s = runs[i].second;
      r.baseline = settings[i].reference;
      r.is_reference = settings[i].reference;
      r.note = fmt::format("rtol {}, R_max {:.4g} um, max |dR/dt|/c {:.3g}, {:.0f} RKM steps{}", tol_text(settings[i].rtol),
                           max_of(run.values("bubble/radius")) * 1e6, run.summary("bubble.wall_mach_max"),
                           runs[i].first.steps, run.report.warnings.empty() ? "" : ", left its range of validity");
      k.rows.push_back(r);
    }
  }
  {
    const std::string name = "empty-cavity collapse from 10 R0: collapse time";
    for (const std::string model : {"rayleigh_plesset", "keller_miksis"}) {
      const Scene s = empty_cavity(model, tol);
      const auto [run, wall] = timed(o, [&] { return run_bubble(s); });
      const double t_rayleigh = rayleigh_collapse_time(s);
      Row r;
      r.case_name = name;
      r.value = model;
      r.error = std::abs(first_minimum_time(run.run) / t_rayleigh - 1);
      r.error_metric = "|t_c / t_Rayleigh - 1|";
      r.reference = fmt::format("analytic: Rayleigh t_c = 0.914681 R_max sqrt(rho/p0) = {:.6g} s", t_rayleigh);
      r.wall_s = wall;
      r.baseline = model == "keller_miksis";
      r.note = fmt::format("rtol 1e-8, max |dR/dt|/c {:.3g}, {:.0f} RKM steps", run.run.summary("bubble.wall_mach_max"),
                           run.steps);
      k.rows.push_back(r);
    }
  }
  k.findings.push_back("Rayleigh-Plesset against Keller-Miksis: the error of RP is its model error (KM's own, at "
                       "the same tolerance, is the tolerance error); beyond the inertial threshold the models "
                       "part and RP's |dR/dt| passes the sound speed");
  return k;
}

// ===========================================================================
// DEM: two-particle impacts against theory, and the 55-particle cluster.

const auto no_body_force = [](std::size_t, const Eigen::Vector3d&, const Eigen::Vector3d&, const Eigen::Vector3d&,
                              double, Eigen::Vector3d&, Eigen::Vector3d&) {};

constexpr double kParticleRadius = 5e-6;

dem::Material paper_material(double gamma) {
  dem::Material m;  // E 450 GPa, nu 0.185, rho 2600, eta 0.3: the paper's particles
  m.surface_energy_j_m2 = gamma;
  return m;
}

double paper_rayleigh_time() { return rayleigh_time_s(Particles{}); }

dem::PairProperties paper_pair(const dem::Material& m) {
  const double mass = m.density_kg_m3 * 4.0 / 3.0 * kPi * std::pow(kParticleRadius, 3);
  return dem::make_pair_properties(kParticleRadius, kParticleRadius, mass, mass, m, m);
}

// Hertz's contact duration for a head-on impact of the pair at relative
// speed v (analysis/hertz_impact.hpp).
double hertz_contact_time(const dem::PairProperties& p, double v) {
  return analysis::hertz_contact_time_s(p.effective_radius_m, p.effective_modulus_pa, p.effective_mass_kg, v);
}


struct ImpactResult {
  double contact_time_s = kNaN;
  double restitution = kNaN;
  double final_gap_m = kNaN;  // surface gap at t_end (an adhesive pair that stuck: about zero)
  std::int64_t steps = 0;
};

// Two equal spheres head on at relative speed v from a gap of 20 nm; the
// contact starts and ends where the gap crosses zero (linear
// interpolation between steps, exact for the free flight on either side).
// stop_at_separation: end once the gap opens again (Hertz); else run to
// t_end (an adhesive pair holds in tension after the gap opens).
template <class Normal>
ImpactResult head_on_impact(double v, double dt, const dem::Material& m, double range_extra, double t_end,
                            bool stop_at_separation) {
  const double r = kParticleRadius, gap = 0.02e-6;
  dem::ParticleArrays p;
  p.add({-(r + gap / 2), 0, 0}, {v / 2, 0, 0}, Eigen::Vector3d::Zero(), r, m.density_kg_m3, 0);
  p.add({r + gap / 2, 0, 0}, {-v / 2, 0, 0}, Eigen::Vector3d::Zero(), r, m.density_kg_m3, 0);
  dem::DemSettings s;
  s.time_step_s = dt;
  s.skin_m = 0.5 * r;
  dem::DemSystem sys(p, m, s, range_extra);
  auto gap_now = [&] { return (sys.particles().position_m[1] - sys.particles().position_m[0]).norm() - 2 * r; };
  double previous = gap_now(), t_previous = 0, t_in = -1, t_out = -1;
  while (sys.time_s() < t_end) {
    sys.step<Normal, dem::NoTangential>(no_body_force);
    const double g = gap_now(), t = sys.time_s();
    if (t_in < 0 && previous >= 0 && g < 0) t_in = t_previous + (t - t_previous) * previous / (previous - g);
    if (t_in >= 0 && t_out < 0 && previous < 0 && g >= 0) {
      t_out = t_previous + (t - t_previous) * previous / (previous - g);
      if (stop_at_separation) break;
    }
    previous = g;
    t_previous = t;
  }
  ImpactResult out;
  out.steps = sys.step_count();
  if (t_in >= 0 && t_out >= 0) out.contact_time_s = t_out - t_in;
  out.restitution = (sys.particles().velocity_m_s[1] - sys.particles().velocity_m_s[0]).x() / v;
  out.final_gap_m = gap_now();
  return out;
}

// The capture speed a DEM step gives a JKR pair: the impact speed below
// which the pair sticks. Scanned on a 0.5% grid from 0.6 to 1.6 times the
// analytic V_c (the first speed that rebounds, and how many speeds above it
// stick again: a step too coarse captures and releases out of order), then
// bisected between the last sticking and the first rebounding speed to
// 1e-5 V_c. A pair has rebounded when, at 40 contact times, its gap is
// beyond the reach of the JKR neck (the break separation, twice over).
struct CaptureSpeed {
  double speed_m_s = kNaN;
  int sticking_above = 0;  // grid speeds above the first rebound that stuck: non-monotonic capture
  std::int64_t steps = 0;
};

CaptureSpeed jkr_capture_speed(double dt, const dem::Material& m, double v_capture) {
  const dem::PairProperties pair = paper_pair(m);
  const double neck_reach = 2 * std::abs(pair.jkr_break_overlap_m);
  CaptureSpeed out;
  auto rebounds = [&](double v) {
    const double t_end = 40 * hertz_contact_time(pair, v);
    const ImpactResult r = head_on_impact<dem::JkrNormal>(v, dt, m, -2 * pair.jkr_break_overlap_m, t_end, false);
    out.steps += r.steps;
    return r.final_gap_m > neck_reach;
  };
  double first_rebound = kNaN;
  for (int i = 0; i <= 200; ++i) {
    const double v = (0.6 + 0.005 * i) * v_capture;
    const bool up = rebounds(v);
    if (up && std::isnan(first_rebound)) first_rebound = v;
    if (!up && !std::isnan(first_rebound)) ++out.sticking_above;
  }
  if (std::isnan(first_rebound) || first_rebound <= 0.6 * v_capture) return out;  // no capture edge on the grid
  double lo = first_rebound - 0.005 * v_capture, hi = first_rebound;
  while (hi - lo > 1e-5 * v_capture) {
    const double mid = 0.5 * (lo + hi);
    (rebounds(mid) ? hi : lo) = mid;
  }
  out.speed_m_s = 0.5 * (lo + hi);
  return out;
}

// The 55-particle FCC cluster of the paper (gamma 0.2, JKR + Thornton-Yin,
// Di Felice drag) under a constant radial pulse, as the `pulse` example.
// The end time is rounded to a multiple of 1.2 T_R so that every step
// fraction of the ladder ends exactly on it.
Scene cluster_scene(double pulse_m_s, double end_time_s, double fraction, const std::string& law) {
  Scene s;
  s.name = "study-cluster";
  const double quantum = 1.2 * paper_rayleigh_time();
  s.end_time_s = std::round(end_time_s / quantum) * quantum;
  s.effects.bubbles = "off";
  s.effects.dem = "on";
  s.effects.normal_contact = law;
  s.effects.tangential_contact = "thornton_yin";
  s.effects.fluid_forces = {"drag"};
  s.particles.surface_energy_j_m2 = 0.2;
  s.clusters.present = true;
  s.clusters.packing = "fcc";
  s.clusters.particle_count = 55;
  s.pulse.signal = Pulse::Signal::kConstant;
  s.pulse.constant_velocity_m_s = pulse_m_s;
  s.pulse.bubble_radius_m = 10e-6;
  s.numerics.dem.time_step_fraction = fraction;
  return prepared(s);
}

struct ClusterResult {
  double d_agg = kNaN;
  double pieces = kNaN, largest = kNaN;
  double steps = 0;
  std::string error;
};

ClusterResult run_cluster(const Scene& s, int threads) {
  const SceneRun run = run_scene(s, threads);
  ClusterResult c;
  c.error = run.error;
  if (run.error.empty()) {
    c.d_agg = run.values("cluster_0001/d_agg").back();
    c.pieces = run.values("cluster_0001/subclusters").back();
    c.largest = run.values("cluster_0001/largest_subcluster").back();
  }
  c.steps = run.summary("dem.steps");
  return c;
}

struct ClusterCase {
  std::string name;
  double pulse_m_s, end_time_s;
};

std::vector<ClusterCase> cluster_cases() {
  // 9 m/s sits at the breakup threshold of gamma 0.2 (8 m/s leaves the
  // cluster whole at 3 us, 9 m/s breaks it into ~13 pieces, the largest of
  // ~21), where the outcome is most sensitive to the numerics; 20 m/s
  // breaks it into pairs; 100 m/s is the `pulse` example.
  return {{"55-particle cluster, gamma 0.2, 9 m/s pulse (at the breakup threshold), 3 us: final D_agg", 9.0, 3e-6},
          {"55-particle cluster, gamma 0.2, 20 m/s pulse, 2 us: final D_agg", 20.0, 2e-6},
          {"55-particle cluster, gamma 0.2, 100 m/s pulse (`pulse` example), 3 us: final D_agg", 100.0, 3e-6}};
}

std::string pieces_text(const ClusterResult& c) {
  return fmt::format("D_agg {:.5g}, {:.0f} piece(s), largest {:.0f}", c.d_agg, c.pieces, c.largest);
}

KnobResult knob_dem_time_step(const StudyOptions& o) {
  KnobResult k{"dem_time_step", "DEM time step as a fraction of the Rayleigh time (numerics.dem.time_step_fraction)",
               "fraction", {}, {}};
  const std::vector<double> fractions = o.quick ? std::vector<double>{0.4, 0.3, 0.2, 0.1, 0.05}
                                                : std::vector<double>{0.4, 0.3, 0.2, 0.1, 0.05, 0.025, 0.0125, 0.00625};
  const double t_r = paper_rayleigh_time();
  // Geometric part of the ladder (ratio 2) for the observed order.
  auto add_row = [&](const std::string& name, double fraction, double error, double wall, const std::string& metric,
                     const std::string& reference, const std::string& note) {
    Row r;
    r.case_name = name;
    r.value = g3(fraction);
    r.value_number = fraction;
    r.value_unit = "of T_R";
    r.error = error;
    r.error_metric = metric;
    r.reference = reference;
    r.wall_s = wall;
    r.note = note;
    k.rows.push_back(r);
  };
  {
    const std::string name = "Hertz impact (gamma 0), 2 m/s head on: contact time";
    const dem::Material m = paper_material(0.0);
    const double v = 2.0, t_c = hertz_contact_time(paper_pair(m), v);
    const std::size_t first = k.rows.size();
    std::vector<double> err;
    for (double fraction : fractions) {
      const auto [res, wall] = timed(o, [&] {
        return head_on_impact<dem::HertzNormal>(v, fraction * t_r, m, 0.0, 10 * t_c, true);
      });
      const double e = std::abs(res.contact_time_s / t_c - 1);
      err.push_back(e);
      add_row(name, fraction, e, wall, "|t_c / t_Hertz - 1|",
              fmt::format("analytic: Hertz t_c = 2 I delta_max / v = {:.6g} s", t_c),
              fmt::format("{} steps, |e - 1| = {:.2e}", res.steps, std::abs(res.restitution - 1)));
    }
    std::vector<double> geometric(fractions.end() - 3, fractions.end()), e3(err.end() - 3, err.end());
    const double order = log_slope(geometric, e3);
    close_ladder(k.rows, first, order);
    k.findings.push_back(fmt::format("{}: observed order {:.2f} (velocity Verlet is 2nd order)", name, order));
  }
  {
    const std::string name = "JKR impact (gamma 0.2) at 2x the capture speed: restitution";
    const dem::Material m = paper_material(0.2);
    const dem::PairProperties pair = paper_pair(m);
    const double loss = analysis::jkr_loop_energy_j(0.2, pair.effective_radius_m, pair.effective_modulus_pa);
    const double v_capture = analysis::adhesive_capture_speed_m_s(loss, pair.effective_mass_kg), v = 2 * v_capture;
    const double e_exact = analysis::adhesive_restitution(v, v_capture);
    const double t_end = 40 * hertz_contact_time(pair, v);
    const std::size_t first = k.rows.size();
    std::vector<double> err;
    for (double fraction : fractions) {
      const auto [res, wall] = timed(o, [&] {
        return head_on_impact<dem::JkrNormal>(v, fraction * t_r, m, -2 * pair.jkr_break_overlap_m, t_end, false);
      });
      const double e = std::abs(res.restitution / e_exact - 1);
      err.push_back(e);
      add_row(name, fraction, e, wall, "|e / e_exact - 1|",
              fmt::format("analytic energy balance: e = sqrt(1 - (V_c/V)^2) = {:.6g}, V_c = {:.4g} m/s", e_exact,
                          v_capture),
              fmt::format("{} steps, e = {:.6g}", res.steps, res.restitution));
    }
    std::vector<double> geometric(fractions.end() - 3, fractions.end()), e3(err.end() - 3, err.end());
    const double order = log_slope(geometric, e3);
    close_ladder(k.rows, first, order);
    k.findings.push_back(fmt::format("{}: observed order {:.2f}", name, order));
  }
  {
    // Issue 12: at coarse steps a gamma = 2.0 pair has no clean capture
    // speed (rebounds below it, restitution not monotonic in speed). The
    // capture speed is what decides whether two particles of a broken
    // cluster stick again, so it is a physics outcome of the step.
    const std::string name = "JKR pair (gamma 2.0) head on: capture speed";
    const dem::Material m = paper_material(2.0);
    const dem::PairProperties pair = paper_pair(m);
    const double loss = analysis::jkr_loop_energy_j(2.0, pair.effective_radius_m, pair.effective_modulus_pa);
    const double v_capture = analysis::adhesive_capture_speed_m_s(loss, pair.effective_mass_kg);
    const std::vector<double> capture_fractions =
        o.quick ? std::vector<double>{0.4, 0.2, 0.1} : std::vector<double>{0.4, 0.2, 0.1, 0.05, 0.02};
    const std::size_t first = k.rows.size();
    std::string summary;
    for (double fraction : capture_fractions) {
      const auto [res, wall] = timed(o, [&] { return jkr_capture_speed(fraction * t_r, m, v_capture); });
      summary += fmt::format("{}{:g}: {:+.2e}{}", summary.empty() ? "" : ", ", fraction,
                             res.speed_m_s / v_capture - 1,
                             res.sticking_above > 0 ? fmt::format(" (not monotonic: {})", res.sticking_above) : "");
      const double e = std::isnan(res.speed_m_s) ? kInf : std::abs(res.speed_m_s / v_capture - 1);
      std::string note = std::isnan(res.speed_m_s)
                             ? "no capture edge between 0.6 and 1.6 V_c"
                             : fmt::format("V_c,DEM = {:.6g} m/s", res.speed_m_s);
      if (res.sticking_above > 0) {
        note += fmt::format("; {} speed(s) above the first rebound stick again (capture not monotonic)",
                            res.sticking_above);
      }
      note += fmt::format(", {} steps", res.steps);
      add_row(name, fraction, e, wall, "|V_c,DEM / V_c - 1|",
              fmt::format("Thornton-Ning energy balance: V_c = sqrt(2 W_JKR / m*) = {:.6g} m/s", v_capture), note);
    }
    close_ladder(k.rows, first, kNaN);
    k.findings.push_back(fmt::format("{}: V_c,DEM / V_c - 1 by step (of T_R): {}", name, summary));
  }
  for (const ClusterCase& cs : cluster_cases()) {
    std::vector<ClusterResult> results;
    std::vector<double> walls;
    for (double fraction : fractions) {
      const Scene s = cluster_scene(cs.pulse_m_s, cs.end_time_s, fraction, "jkr");
      auto [res, wall] = timed(o, [&] { return run_cluster(s, 1); });
      results.push_back(std::move(res));
      walls.push_back(wall);
    }
    const std::size_t tenth =
        static_cast<std::size_t>(std::find(fractions.begin(), fractions.end(), 0.1) - fractions.begin());
    // The chaos floor: how far D_agg moves at 0.1 when the pulse changes by
    // a part in a million or in 1e5, a change no measurement could see (a
    // cluster that breaks up is a chaotic system: a difference below this
    // is no difference).
    double chaos = 0, fewest = kInf, most = 0, smallest = kInf, largest = 0;
    for (double nudge : {1e-6, -1e-6, 1e-5}) {
      const ClusterResult c = run_cluster(cluster_scene(cs.pulse_m_s * (1 + nudge), cs.end_time_s, 0.1, "jkr"), 1);
      chaos = std::max(chaos, std::abs(c.d_agg / results.at(tenth).d_agg - 1));
      fewest = std::min(fewest, c.pieces);
      most = std::max(most, c.pieces);
      smallest = std::min(smallest, c.largest);
      largest = std::max(largest, c.largest);
    }
    const ClusterResult& ref = results.back();
    const std::size_t first = k.rows.size();
    std::vector<double> q;
    double at_tenth = kNaN;
    for (std::size_t i = 0; i < results.size(); ++i) {
      const ClusterResult& c = results[i];
      std::string note = c.error.empty() ? pieces_text(c) : "failed: " + c.error;
      note += fmt::format(", {:.0f} steps", c.steps);
      if (fractions[i] == 0.1) {
        at_tenth = c.d_agg;
        note += fmt::format("; pulse x (1 +- 1e-6, 1 + 1e-5) moves D_agg by up to {:.2e} ({:.0f}-{:.0f} pieces, "
                            "largest {:.0f}-{:.0f}): the chaos floor",
                            chaos, fewest, most, smallest, largest);
      }
      add_row(cs.name, fractions[i], std::abs(c.d_agg / ref.d_agg - 1), walls[i], "|D_agg / D_agg,ref - 1|",
              fmt::format("run at {:g} T_R", fractions.back()), note);
      k.rows.back().is_reference = i + 1 == results.size();
      // The expected errors tabulate D_agg against the 0.1 step, not the
      // finest (study_tables_writer.cpp).
      k.rows.back().quantity = c.d_agg;
      q.push_back(c.d_agg);
    }
    const std::size_t n = q.size();
    const double order = richardson_order(q[n - 3], q[n - 2], q[n - 1], 2.0);
    close_ladder(k.rows, first, order);
    std::string versus;
    for (std::size_t i = 0; i < fractions.size(); ++i) {
      if (fractions[i] < 0.2) continue;
      versus += fmt::format("{}{:g}: {:+.2e} ({:.0f} pieces, largest {:.0f})", versus.empty() ? "" : ", ",
                            fractions[i], results[i].d_agg / at_tenth - 1, results[i].pieces, results[i].largest);
    }
    k.findings.push_back(fmt::format(
        "{}: D_agg against the step 0.1 T_R ({:.5g}, {:.0f} pieces): {}; chaos floor at 0.1 (pulse x (1 +- 1e-6, "
        "1 + 1e-5)) {:.2e} ({:.0f}-{:.0f} pieces, largest {:.0f}-{:.0f}); error of 0.1 against the finest {:.2e}; "
        "Richardson order {:.2f}",
        cs.name, at_tenth, results.at(tenth).pieces, versus, chaos, fewest, most, smallest, largest,
        std::abs(at_tenth / ref.d_agg - 1), order));
  }
  {
    // At the breakup threshold one run per step says little (the outcome
    // is chaotic): an ensemble of pulses that differ by less than any
    // measurement could tell, per step, and the ensemble means compared.
    const ClusterCase cs = cluster_cases().front();
    const std::string name = "9 m/s threshold, ensemble of 6 pulses (x 1, 1 +- 1e-6, 1 +- 1e-5, 1 + 1e-4): mean D_agg";
    const std::vector<double> nudges = {0.0, 1e-6, -1e-6, 1e-5, -1e-5, 1e-4};
    const std::vector<double> ensemble = o.quick ? std::vector<double>{0.4, 0.3, 0.2, 0.1}
                                                 : std::vector<double>{0.4, 0.3, 0.2, 0.1, 0.05};
    struct Stats {
      double mean = 0, lo = kInf, hi = 0, pieces_lo = kInf, pieces_hi = 0, largest_lo = kInf, largest_hi = 0, wall = 0;
    };
    std::vector<Stats> stats;
    for (double fraction : ensemble) {
      Stats st;
      for (double nudge : nudges) {
        const Scene s = cluster_scene(cs.pulse_m_s * (1 + nudge), cs.end_time_s, fraction, "jkr");
        const auto t0 = Clock::now();
        const ClusterResult c = run_cluster(s, 1);
        st.wall += seconds_since(t0) / static_cast<double>(nudges.size());
        st.mean += c.d_agg / static_cast<double>(nudges.size());
        st.lo = std::min(st.lo, c.d_agg);
        st.hi = std::max(st.hi, c.d_agg);
        st.pieces_lo = std::min(st.pieces_lo, c.pieces);
        st.pieces_hi = std::max(st.pieces_hi, c.pieces);
        st.largest_lo = std::min(st.largest_lo, c.largest);
        st.largest_hi = std::max(st.largest_hi, c.largest);
      }
      stats.push_back(st);
    }
    const Stats& ref = stats.back();
    std::string summary;
    for (std::size_t i = 0; i < ensemble.size(); ++i) {
      const Stats& st = stats[i];
      const std::string text = fmt::format("D_agg {:.4g} (range {:.4g}-{:.4g}), {:.0f}-{:.0f} pieces, largest {:.0f}-{:.0f}",
                                           st.mean, st.lo, st.hi, st.pieces_lo, st.pieces_hi, st.largest_lo,
                                           st.largest_hi);
      add_row(name, ensemble[i], std::abs(st.mean / ref.mean - 1), st.wall, "|mean D_agg / mean D_agg,ref - 1|",
              fmt::format("the ensemble at {:g} T_R", ensemble.back()), text + "; wall per run");
      k.rows.back().is_reference = i + 1 == ensemble.size();
      summary += fmt::format("{}{:g}: {}", summary.empty() ? "" : "; ", ensemble[i], text);
    }
    close_ladder(k.rows, k.rows.size() - ensemble.size(), kNaN);
    k.findings.push_back(fmt::format("{}: {}; the spread of the reference ensemble is {:.1e} of its mean", name,
                                     summary, (ref.hi - ref.lo) / ref.mean));
  }
  return k;
}

KnobResult knob_contact_law(const StudyOptions& o) {
  KnobResult k{"contact_law", "normal contact law (effects.normal_contact) on the pulse-driven cluster", "law", {}, {}};
  for (const ClusterCase& cs : cluster_cases()) {
    std::vector<std::pair<ClusterResult, double>> runs;
    const std::vector<std::string> laws = {"jkr", "dmt", "hertz"};
    for (const auto& law : laws) {
      const Scene s = cluster_scene(cs.pulse_m_s, cs.end_time_s, 0.1, law);
      runs.push_back(timed(o, [&] { return run_cluster(s, 1); }));
    }
    const double d_jkr = runs.front().first.d_agg;
    for (std::size_t i = 0; i < laws.size(); ++i) {
      const ClusterResult& c = runs[i].first;
      Row r;
      r.case_name = cs.name;
      r.value = laws[i];
      r.error = std::abs(c.d_agg / d_jkr - 1);
      r.error_metric = "|D_agg / D_agg,JKR - 1|";
      r.reference = "JKR (the paper's law; `auto` picks it for gamma 0.2), same step 0.1 T_R";
      r.wall_s = runs[i].second;
      r.baseline = i == 0;
      r.is_reference = i == 0;
      r.note = c.error.empty() ? pieces_text(c) : "failed: " + c.error;
      k.rows.push_back(r);
    }
  }
  k.findings.push_back("contact law: Hertz has no adhesion (the cluster only touches, nothing holds it), DMT "
                       "holds with 4 pi gamma R* but without JKR's neck in tension; the D_agg difference is a model "
                       "difference, not a numerical error");
  return k;
}

// ===========================================================================
// Probes: samples per period of the sampled trace.

Scene probe_scene(double h, double periods, double samples_per_period) {
  Scene s;
  s.name = "study-probe";
  s.end_time_s = periods / s.sonotrode.frequency_hz;
  s.effects.acoustic = "linear";
  s.effects.bubbles = "rayleigh_plesset";
  // Bubbles only around the probe, 1 cm under the tip: the probe's dR/dt
  // is as in the full field's violent region, at a fraction of the cost.
  s.bubbles.region.r_max_m = 0.004;
  s.bubbles.region.z_min_m = -0.034;
  s.bubbles.region.z_max_m = -0.026;
  s.numerics.acoustic.grid_spacing_m = h;
  s.outputs.probes = {{"probe", 0.0005, -0.03}};
  s.outputs.probe_samples_per_period = samples_per_period;
  return prepared(s);
}

KnobResult knob_probe_sampling(const StudyOptions& o) {
  KnobResult k{"probe_sampling", "probe samples per period (outputs.probe_samples_per_period)", "samples/period", {}, {}};
  // Per period of the sonotrode (17.7 kHz); the acoustic step gives ~460
  // steps per period at 2 mm and ~920 at 1 mm.
  std::vector<double> values = o.quick ? std::vector<double>{5, 10, 20, 40, 80, 160, 320}
                                       : std::vector<double>{5, 10, 20, 40, 80, 160, 320, 640};
  values.push_back(1e5);  // every acoustic step: the reference
  const double h = o.quick ? 2e-3 : 1e-3, periods = o.quick ? 2 : 4;
  std::vector<std::pair<SceneRun, double>> runs;
  for (double v : values) {
    const Scene s = probe_scene(h, periods, v);
    runs.push_back(timed(o, [&] { return run_scene(s, o.threads); }));
  }
  struct Case {
    std::string name, series;
  };
  for (const Case& cs : {Case{"pressure 1 cm under the tip: peak and valley", "probe/pressure"},
                         Case{"bubble dR/dt 1 cm under the tip: peak and valley", "probe/wall_velocity"}}) {
    const SceneRun& ref = runs.back().first;
    if (!ref.error.empty()) throw std::runtime_error("probe reference run failed: " + ref.error);
    const double hi = max_of(ref.values(cs.series)), lo = min_of(ref.values(cs.series));
    const std::size_t first = k.rows.size();
    std::vector<double> err;
    for (std::size_t i = 0; i < values.size(); ++i) {
      const SceneRun& run = runs[i].first;
      const auto& trace = run.values(cs.series);
      Row r;
      r.case_name = cs.name;
      const bool reference = i + 1 == values.size();
      r.value = reference ? "every step" : g3(values[i]);
      r.value_number = reference ? std::round(1.0 / (run.summary("acoustic.time_step_s") * 17.7e3)) : values[i];
      r.value_unit = "per period";
      r.error = std::max(std::abs(max_of(trace) - hi), std::abs(min_of(trace) - lo)) / (hi - lo);
      r.error_metric = "max(|peak - peak_ref|, |valley - valley_ref|) / (peak_ref - valley_ref)";
      r.reference = "the same run sampled at every acoustic step";
      r.wall_s = runs[i].second;
      r.is_reference = reference;
      r.note = fmt::format("{} samples; peak {:.4g}, valley {:.4g}", trace.size(), max_of(trace), min_of(trace));
      k.rows.push_back(r);
      if (!reference) err.push_back(r.error);
    }
    // No order: the extremes are spikes (the impulsive start, collapses)
    // a few acoustic steps wide, not smooth maxima, so the error falls in
    // jumps as the samples start to hit them.
    close_ladder(k.rows, first, kNaN);
    std::string enough = "none short of every step";
    for (std::size_t i = 0; i < err.size(); ++i) {
      if (err[i] < 0.01) {
        enough = g3(values[i]);
        break;
      }
    }
    k.findings.push_back(fmt::format("{}: the sampling costs no solver time (the solver runs every step either way), "
                                     "only storage; the first sampling within 1% of the every-step extremes: {} per "
                                     "period (the default is 40)",
                                     cs.name, enough));
  }
  return k;
}

// ===========================================================================
// The coupled scene: one cluster under the sonotrode, end to end.

struct Preset {
  std::string name;
  double grid_m, courant, rtol, dem_fraction;
};

Scene coupled_scene(double end_time_s, const Preset& p) {
  Scene s;
  s.name = "study-coupled";
  s.end_time_s = end_time_s;
  s.effects.acoustic = "linear";
  s.effects.bubbles = "rayleigh_plesset";
  s.effects.dem = "on";
  s.effects.normal_contact = "jkr";
  s.effects.tangential_contact = "thornton_yin";
  s.effects.fluid_forces = {"drag"};
  s.bubbles.number_density_per_m3 = 1e9;
  s.particles.surface_energy_j_m2 = 0.2;
  s.clusters.present = true;
  s.clusters.packing = "fcc";
  s.clusters.particle_count = 55;
  s.clusters.grid.rows = 1;
  s.clusters.grid.columns = 1;
  s.clusters.grid.first_column_x_m = 0.0;  // the paper's cluster 1: on the axis, 1 cm under the tip
  s.clusters.grid.first_row_y_m = -0.03;
  s.outputs.peak_valley_cluster = 1;
  s.numerics.acoustic.grid_spacing_m = p.grid_m;
  s.numerics.acoustic.courant_fraction = p.courant;
  s.numerics.bubble.relative_tolerance = p.rtol;
  s.numerics.dem.time_step_fraction = p.dem_fraction;
  return prepared(s);
}

KnobResult knob_coupled(const StudyOptions& o) {
  KnobResult k{"coupled", "the coupled scene end to end: one `paper` cluster under the tip, one knob at a time",
               "numerics", {}, {}};
  const double end = o.quick ? 10e-6 : 25e-6;
  // The defaults of the `paper` scene, and one knob at a time from them.
  const Preset base = o.quick ? Preset{"", 2e-3, 0.5, 1e-8, 0.1} : Preset{"", 1e-3, 0.5, 1e-8, 0.1};
  struct Ladder {
    std::string name;      // what varies
    std::vector<Preset> presets;  // coarse to fine; the last is the reference
    double ratio;          // between consecutive levels of the three finest (Richardson), 0: no order
  };
  auto vary = [&](auto&& set, const std::vector<double>& values, const char* format) {
    std::vector<Preset> out;
    for (double v : values) {
      Preset p = base;
      set(p, v);
      p.name = fmt::format(fmt::runtime(format), v);
      out.push_back(p);
    }
    return out;
  };
  const std::vector<double> grids = o.quick ? std::vector<double>{4e-3, 2e-3, 1e-3}
                                            : std::vector<double>{2e-3, 1e-3, 0.5e-3, 0.25e-3};
  const std::vector<double> dem = o.quick ? std::vector<double>{0.4, 0.1, 0.05}
                                          : std::vector<double>{0.4, 0.3, 0.2, 0.1, 0.05, 0.025};
  const std::vector<double> tols = o.quick ? std::vector<double>{1e-6, 1e-8, 1e-10}
                                           : std::vector<double>{1e-6, 1e-8, 1e-10};
  std::vector<double> grids_mm;
  for (double g : grids) grids_mm.push_back(g * 1e3);
  std::vector<Ladder> ladders = {
      {fmt::format("grid spacing (C 0.5, rtol 1e-8, DEM 0.1), {:g} us: final D_agg", end * 1e6),
       vary([](Preset& p, double v) { p.grid_m = v * 1e-3; }, grids_mm, "{:g} mm"), 2.0},
      {fmt::format("DEM step fraction ({:g} mm, C 0.5, rtol 1e-8), {:g} us: final D_agg", base.grid_m * 1e3, end * 1e6),
       vary([](Preset& p, double v) { p.dem_fraction = v; }, dem, "DEM {:g}"), 2.0},
      {fmt::format("bubble tolerance ({:g} mm, C 0.5, DEM 0.1), {:g} us: final D_agg", base.grid_m * 1e3, end * 1e6),
       vary([](Preset& p, double v) { p.rtol = v; }, tols, "rtol {:.0e}"), 100.0},
  };
  ladders.push_back({fmt::format("all coarse against all fine, {:g} us: final D_agg", end * 1e6),
                     {{"coarse (grid x2, C 0.9, rtol 1e-6, DEM 0.4)", base.grid_m * 2, 0.9, 1e-6, 0.4},
                      {"default", base.grid_m, 0.5, 1e-8, 0.1},
                      {"fine (grid / 2, rtol 1e-10, DEM 0.05)", base.grid_m / 2, 0.5, 1e-10, 0.05}},
                     0.0});
  // A setting shared by several ladders (the defaults) runs once.
  std::map<std::tuple<double, double, double, double>, std::shared_ptr<const std::pair<SceneRun, double>>> done;
  for (const Ladder& ladder : ladders) {
    std::vector<std::shared_ptr<const std::pair<SceneRun, double>>> runs;
    std::vector<double> predicted;
    for (const auto& p : ladder.presets) {
      const Scene s = coupled_scene(end, p);
      predicted.push_back(estimate_cost(s, o.threads).total_wall_s);
      auto& slot = done[{p.grid_m, p.courant, p.rtol, p.dem_fraction}];
      if (!slot) {
        const auto t0 = Clock::now();
        SceneRun run = run_scene(s, o.threads);
        const double wall = seconds_since(t0);
        slot = std::make_shared<const std::pair<SceneRun, double>>(std::move(run), wall);
      }
      runs.push_back(slot);
    }
    const SceneRun& ref = runs.back()->first;
    if (!ref.error.empty()) throw std::runtime_error("coupled reference run failed: " + ref.error);
    const double d_ref = ref.values("cluster_0001/d_agg").back();
    std::vector<double> q;
    for (std::size_t i = 0; i < ladder.presets.size(); ++i) {
      const SceneRun& run = runs[i]->first;
      Row r;
      r.case_name = ladder.name;
      r.value = ladder.presets[i].name;
      r.error_metric = "|D_agg / D_agg,ref - 1|";
      r.reference = "the finest setting: " + ladder.presets.back().name;
      r.wall_s = runs[i]->second;
      r.is_reference = i + 1 == ladder.presets.size();
      if (!run.error.empty()) {
        r.note = "failed: " + run.error;
      } else {
        const double d = run.values("cluster_0001/d_agg").back();
        q.push_back(d);
        r.error = std::abs(d / d_ref - 1);
        auto stage = [&](const char* s) {
          const auto it = run.report.stage_wall_time_s.find(s);
          return it == run.report.stage_wall_time_s.end() ? 0.0 : it->second;
        };
        r.note = fmt::format("D_agg {:.5g}, {:.0f} piece(s), largest {:.0f}; largest dR/dt swing {:.3g} m/s; "
                             "acoustic {:.2f} s, DEM {:.2f} s; cost model {:.2f} s",
                             d, run.values("cluster_0001/subclusters").back(),
                             run.values("cluster_0001/largest_subcluster").back(),
                             run.summary("table.largest_swing_m_s"), stage("acoustic"), stage("dem"), predicted[i]);
      }
      k.rows.push_back(r);
    }
    const double order = ladder.ratio > 0 && q.size() == ladder.presets.size() && q.size() >= 3
                             ? richardson_order(q[q.size() - 3], q[q.size() - 2], q.back(), ladder.ratio)
                             : kNaN;
    close_ladder(k.rows, k.rows.size() - ladder.presets.size(), order);
    std::string spread;
    for (std::size_t i = 0; i + 1 < q.size(); ++i) {
      spread += fmt::format("{}{}: {:+.2e}", spread.empty() ? "" : ", ", ladder.presets[i].name, q[i] / d_ref - 1);
    }
    k.findings.push_back(fmt::format("{}: D_agg against the finest ({:.5g}): {}{}", ladder.name, d_ref, spread,
                                     std::isfinite(order) ? fmt::format("; Richardson order {:.2f}", order) : ""));
  }
  k.findings.push_back(fmt::format("coupled runs on {} thread(s); the cluster sits on the axis 1 cm below the tip, "
                                   "where the sound breaks clusters first", o.threads));
  return k;
}

// ===========================================================================
// Calibration of the cost model (solver/plan/cost_estimate.hpp).

Scene crucible_scene(double h, const std::string& scheme, bool bubbles, double end_time_s) {
  Scene s;
  s.name = "study-calibration-crucible";
  s.end_time_s = end_time_s;
  s.effects.acoustic = "linear";
  s.effects.bubbles = bubbles ? "rayleigh_plesset" : "off";
  s.numerics.acoustic.grid_spacing_m = h;
  s.numerics.acoustic.time_scheme = scheme;
  s.outputs.probes = {{"", 0.0005, -0.03}};
  return prepared(s);
}

Scene resting_cluster_scene(bool apart, double steps) {
  Scene s;
  s.name = apart ? "study-calibration-apart" : "study-calibration-cluster";
  s.end_time_s = steps * 0.1 * paper_rayleigh_time();
  s.effects.bubbles = "off";
  s.effects.dem = "on";
  s.effects.normal_contact = "jkr";
  s.effects.tangential_contact = "thornton_yin";
  s.effects.fluid_forces = {"drag"};
  s.pulse.signal = Pulse::Signal::kConstant;
  s.pulse.constant_velocity_m_s = 0.0;
  s.pulse.bubble_radius_m = 10e-6;
  if (apart) {
    // 55 particles 3 radii apart on a 4 x 4 x 4 lattice: no contacts.
    for (int i = 0; i < 55; ++i) {
      ExplicitParticle p;
      p.position_m = {3 * kParticleRadius * (i % 4), 3 * kParticleRadius * ((i / 4) % 4),
                      3 * kParticleRadius * (i / 16)};
      s.particles.explicit_particles.push_back(p);
    }
  } else {
    s.clusters.present = true;
  }
  return prepared(s);
}

KnobResult knob_calibration(const StudyOptions& o) {
  KnobResult k{"calibration", "per-unit costs of the cost model (solver/plan/cost_estimate.hpp), measured here",
               "calibration run", {}, {}};
  const CostCoefficients& stored = measured_cost_coefficients();
  CostCoefficients measured = stored;
  struct Measured {
    std::string name;
    Scene scene;
    SceneRun run;
    double wall = 0;  // best of the repeats (runs under 0.2 s are repeated)
  };
  std::vector<Measured> runs;
  runs.reserve(16);  // measure() hands out pointers into it
  auto measure = [&](std::string name, Scene s) {
    auto [run, wall] = timed(o, [&] { return run_scene(s, 1); });
    if (!run.error.empty()) throw std::runtime_error("calibration run '" + name + "' failed: " + run.error);
    runs.push_back({std::move(name), std::move(s), std::move(run), wall});
    return &runs.back();
  };
  auto cell_steps = [](const SceneRun& r) { return r.summary("acoustic.cells") * r.summary("acoustic.steps"); };

  // The wave update on the default 1 mm grid (10,300 melt cells; on
  // smaller grids the per-step overheads show).
  {
    const Measured* m = measure("crucible without bubbles, 1 mm, leapfrog",
                                crucible_scene(1e-3, "leapfrog", false, o.quick ? 40e-6 : 100e-6));
    measured.wave_leapfrog_ns_per_cell_step = m->wall / cell_steps(m->run) * 1e9;
  }
  {
    const Measured* m =
        measure("crucible without bubbles, 1 mm, rk4", crucible_scene(1e-3, "rk4", false, o.quick ? 20e-6 : 50e-6));
    measured.wave_rk4_ns_per_cell_step = m->wall / cell_steps(m->run) * 1e9;
  }
  {
    const double h = o.quick ? 2e-3 : 1e-3, end = o.quick ? 40e-6 : 60e-6;
    const Scene s = crucible_scene(h, "leapfrog", true, end);
    const Measured* m =
        measure(fmt::format("crucible, a bubble in every cell, {:g} mm, {:g} us", h * 1e3, end * 1e6), s);
    const double cs = cell_steps(m->run);
    const double bubble_s = m->wall - cs * measured.wave_leapfrog_ns_per_cell_step * 1e-9;
    const double substeps = m->run.summary("bubbles.substeps");
    const double per_step = std::max(1.0, std::ceil(m->run.summary("acoustic.time_step_s") / s.numerics.bubble.max_step_s));
    measured.bubble_ns_per_substep = bubble_s / substeps * 1e9;
    measured.bubble_collapse_factor = substeps / (cs * per_step);
  }
  {
    Scene s = driven_bubble("rayleigh_plesset", 0.15e6, 10, 1e-8, 40);
    const Measured* m = measure("single bubble, 0.15 MPa, 10 periods (the main job)", s);
    const double steps = m->run.summary("bubble.steps_accepted") + m->run.summary("bubble.steps_rejected");
    measured.single_bubble_ns_per_step = m->wall / steps * 1e9;
    measured.single_bubble_steps_per_max_step = steps / (s.end_time_s / s.numerics.bubble.max_step_s);
  }
  {
    const double steps = o.quick ? 2000 : 8000;
    const Measured* apart = measure("55 particles apart (no contacts), drag", resting_cluster_scene(true, steps));
    const Measured* bonded = measure("the paper's cluster at rest (216 contacts), JKR + Thornton-Yin, drag",
                                     resting_cluster_scene(false, steps));
    const double per_step_apart = apart->wall / apart->run.summary("dem.steps");
    const double per_step_bonded = bonded->wall / bonded->run.summary("dem.steps");
    measured.dem_ns_per_particle_step = per_step_apart / 55 * 1e9;
    measured.dem_ns_per_contact_step = (per_step_bonded - per_step_apart) / 216 * 1e9;
  }
  // Checks of the model on runs it was not fitted to.
  measure("check: the `pulse` example's cluster (100 m/s, breaks up), 1 us", cluster_scene(100.0, 1e-6, 0.1, "jkr"));
  measure("check: crucible, a bubble in every cell, 2 mm, 20 us", crucible_scene(2e-3, "leapfrog", true, 20e-6));

  for (const Measured& m : runs) {
    const CostEstimate with_stored = estimate_cost(m.scene, 1, stored);
    const CostEstimate with_measured = estimate_cost(m.scene, 1, measured);
    Row r;
    r.case_name = "cost model against measured wall time";
    r.value = m.name;
    r.error = std::abs(with_stored.total_wall_s / m.wall - 1);
    r.error_metric = "|predicted / measured - 1| with the stored constants";
    r.reference = "measured wall time of the run (best of repeats), one thread";
    r.wall_s = m.wall;
    r.note = fmt::format("predicted {:.3g} s with the stored constants, {:.3g} s with the ones measured now",
                         with_stored.total_wall_s, with_measured.total_wall_s);
    k.rows.push_back(r);
  }
  auto line = [&](const char* name, double now, double constant) {
    k.findings.push_back(fmt::format("  double {} = {:.3g};  // stored {:.3g}", name, now, constant));
  };
  k.findings.push_back("measured per-unit costs (CostCoefficients in solver/plan/cost_estimate.hpp; --write-tables "
                       "writes them to solver/plan/study_tables.generated.hpp):");
  line("wave_leapfrog_ns_per_cell_step", measured.wave_leapfrog_ns_per_cell_step, stored.wave_leapfrog_ns_per_cell_step);
  line("wave_rk4_ns_per_cell_step", measured.wave_rk4_ns_per_cell_step, stored.wave_rk4_ns_per_cell_step);
  line("bubble_ns_per_substep", measured.bubble_ns_per_substep, stored.bubble_ns_per_substep);
  line("bubble_collapse_factor", measured.bubble_collapse_factor, stored.bubble_collapse_factor);
  line("single_bubble_ns_per_step", measured.single_bubble_ns_per_step, stored.single_bubble_ns_per_step);
  line("single_bubble_steps_per_max_step", measured.single_bubble_steps_per_max_step,
       stored.single_bubble_steps_per_max_step);
  line("dem_ns_per_particle_step", measured.dem_ns_per_particle_step, stored.dem_ns_per_particle_step);
  line("dem_ns_per_contact_step", measured.dem_ns_per_contact_step, stored.dem_ns_per_contact_step);
  k.measured_costs = measured;
  return k;
}

}  // namespace

const std::vector<KnobSpec>& knob_specs() {
  static const std::vector<KnobSpec> specs = {
      {"acoustic_grid", "acoustic grid spacing: crucible eigenmode and 1-D standing wave (analytic)",
       knob_acoustic_grid},
      {"stencil_order", "spatial order 2, 4, 6 at a fixed grid (analytic)", knob_stencil_order},
      {"courant_fraction", "acoustic time step as a fraction of the stability limit (analytic)", knob_courant_fraction},
      {"bubble_tolerance", "Runge-Kutta-Merson tolerance (tight-tolerance reference)", knob_bubble_tolerance},
      {"bubble_model", "Rayleigh-Plesset against Keller-Miksis (KM reference; Rayleigh collapse analytic)",
       knob_bubble_model},
      {"dem_time_step", "DEM step fraction of the Rayleigh time: impacts (analytic), the cluster (finest run)",
       knob_dem_time_step},
      {"contact_law", "JKR, DMT, Hertz on the pulse-driven cluster (JKR reference)", knob_contact_law},
      {"probe_sampling", "probe samples per period: peak and valley (every-step reference)", knob_probe_sampling},
      {"coupled", "the coupled scene end to end: one cluster's D_agg, coarse to fine numerics", knob_coupled},
      {"outcome_grid", "the `paper` outcome per cluster (broken, when, D_agg, pieces) against the acoustic grid",
       knob_outcome_grid},
      {"outcome_courant", "the `paper` outcome per cluster against the acoustic time step", knob_outcome_courant},
      {"outcome_bubble_model", "the `paper` outcome per cluster: Rayleigh-Plesset against Keller-Miksis",
       knob_outcome_bubble_model},
      {"outcome_dem_step", "the `paper` outcome per cluster against the DEM step", knob_outcome_dem_step},
      {"calibration", "per-unit costs of the cost model, and its prediction against measured runs", knob_calibration},
  };
  return specs;
}

}  // namespace sonodem::study
