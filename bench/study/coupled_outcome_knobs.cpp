// The outcome knobs of `sonodem-study accuracy` (coupled_outcome_knobs.hpp).
//
// Why these exist: every part of the coupled model converges on its own
// (the other knobs), but what a user reads off a run is which clusters
// break, when, and how far apart they end up, and that answer can hinge on
// a numerical setting even where each part is within its tolerance (a
// cluster just at its breakup threshold). So each knob here runs the
// `paper` example itself (server/io/example_scenes.cpp, parsed through the
// scene codec like a scene file: no copy of it to drift apart), changes
// one setting, and compares the outcome cluster by cluster with the
// finest level of that setting.
//
// Cost: the acoustic stage depends on the acoustic settings only, so it is
// computed once per acoustic setting and replayed (the solver's own reuse
// path, acoustic_stage_record.hpp) for the other gamma and for every DEM
// step; a row's wall time counts the acoustic stage as computed, not as
// replayed. A run shared by several knobs (the defaults) runs once per
// process.
#include "coupled_outcome_knobs.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "acoustic_stage/acoustic_stage_record.hpp"
#include "acoustic_stage/in_memory_acoustic_cache.hpp"
#include "analysis/peak_valley.hpp"
#include "core/memory_result_sink.hpp"
#include "core/solver_error.hpp"
#include "dem/cluster_builder.hpp"
#include "io/example_scenes.hpp"
#include "io/scene_codec.hpp"
#include "plan/validation.hpp"
#include "run/simulation.hpp"

namespace sonodem::study {
namespace {

using Clock = std::chrono::steady_clock;

// One point of a ladder: the settings the knobs vary (the rest is the
// `paper` example as shipped).
struct Setting {
  std::string label;
  double grid_m = 0;
  double courant = 0;
  std::string bubbles;
  double dem_fraction = 0;
};

struct ClusterOutcome {
  std::string name;
  double x_m = 0, y_m = 0;
  bool broken = false;
  double breakup_time_s = -1;  // first analysis with more pieces than at t = 0; < 0: never
  double final_d_agg = 0;
  double final_subclusters = 0;
  double largest_swing_m_s = 0;  // the largest valley-to-peak swing of the cluster's dR/dt trace
};

struct OutcomeRun {
  std::vector<ClusterOutcome> clusters;
  double acoustic_s = 0;  // as computed (also when this run replayed it)
  double dem_s = 0;
  double cells_out_of_validity = 0;
  double max_wall_mach = 0;
  std::string error;  // a SolverError's message; empty when the run succeeded
  double wall_s() const { return acoustic_s + dem_s; }
};

int broken_count(const OutcomeRun& run) {
  return static_cast<int>(std::count_if(run.clusters.begin(), run.clusters.end(),
                                        [](const ClusterOutcome& c) { return c.broken; }));
}

// The record of each acoustic setting, kept for the rest of the process so
// the second gamma and every DEM step replay it (one thread: the study
// runs its scenes one after another).
InMemoryAcousticStageCache& acoustic_memo() {
  static InMemoryAcousticStageCache memo;
  return memo;
}

// The `paper` example as a user gets it; in quick mode cut to three
// positions of its first row (on the axis and 0.5 and 1 cm off it, 1 cm
// below the tip) and the first 10 us with the clusters there from t = 0
// (the sonotrode's startup front breaks clusters as it passes), on a
// coarser grid, so CI runs every knob in seconds.
Scene paper_scene(bool quick) {
  const auto example = io::find_example_scene("paper");
  if (!example) throw std::runtime_error("the study needs the `paper` example scene, which this build lacks");
  Scene s = io::scene_from_proto(io::parse_scene_json(example->json));
  if (quick) {
    s.end_time_s = 10e-6;
    s.particles.release_time_s = 0;  // the first 10 us: the startup front breaks clusters there
    s.clusters.grid.rows = 1;
    s.clusters.grid.columns = 3;
    s.outputs.snapshot_times_s.clear();
    s.outputs.field_snapshot_times_s.clear();
  }
  return s;
}

// The example's own numerics: where every ladder starts.
Setting default_setting(bool quick) {
  const Scene s = paper_scene(quick);
  Setting d;
  d.label = "default";
  d.grid_m = quick ? 2e-3 : s.numerics.acoustic.grid_spacing_m;
  d.courant = s.numerics.acoustic.courant_fraction;
  d.bubbles = s.effects.bubbles;
  d.dem_fraction = s.numerics.dem.time_step_fraction;
  return d;
}

std::vector<ClusterOutcome> outcomes_of(const MemoryResultSink& sink, const Scene& s) {
  const auto& g = s.clusters.grid;
  const auto centres = dem::grid_centres(g.rows, g.columns, g.first_column_x_m, g.first_row_y_m, g.column_spacing_m,
                                         g.row_spacing_m);
  std::vector<ClusterOutcome> out;
  for (std::size_t c = 0; c < centres.size(); ++c) {
    ClusterOutcome o;
    o.name = fmt::format("cluster_{:04d}", c + 1);
    o.x_m = centres[c].x();
    o.y_m = centres[c].y();
    const auto& n = sink.values(o.name + "/subclusters");
    const auto& tn = sink.times(o.name + "/subclusters");
    const auto& d = sink.values(o.name + "/d_agg");
    if (n.empty() || d.empty()) throw std::runtime_error(o.name + " has no D_agg or sub-cluster samples");
    // As the DEM stage counts dem.clusters_broken: more pieces at the end
    // than at the start; broken since the first analysis that had more.
    o.broken = n.back() > n.front();
    for (std::size_t i = 0; i < n.size(); ++i) {
      if (n[i] > n.front()) {
        o.breakup_time_s = tn[i];
        break;
      }
    }
    o.final_d_agg = d.back();
    o.final_subclusters = n.back();
    const auto& u = sink.values(o.name + "/pulse_velocity");
    const auto& tu = sink.times(o.name + "/pulse_velocity");
    if (!u.empty()) {
      const auto [lo, hi] = std::minmax_element(u.begin(), u.end());
      // Wiggles under 1% of the trace's range are not extremes (as the
      // result's own Table VI series).
      for (const auto& vp : analysis::valley_peak_table(tu, u, 0.01 * (*hi - *lo))) {
        o.largest_swing_m_s = std::max(o.largest_swing_m_s, vp.swing());
      }
    }
    out.push_back(o);
  }
  return out;
}

std::shared_ptr<const OutcomeRun> run_outcome(const StudyOptions& o, const Setting& set, double gamma) {
  static std::map<std::tuple<bool, double, double, std::string, double, double>, std::shared_ptr<const OutcomeRun>>
      done;
  auto& slot = done[{o.quick, set.grid_m, set.courant, set.bubbles, set.dem_fraction, gamma}];
  if (slot) return slot;

  Scene s = paper_scene(o.quick);
  s.numerics.acoustic.grid_spacing_m = set.grid_m;
  s.numerics.acoustic.courant_fraction = set.courant;
  s.effects.bubbles = set.bubbles;
  s.numerics.dem.time_step_fraction = set.dem_fraction;
  s.particles.surface_energy_j_m2 = gamma;
  const FieldViolations problems = prepare_scene(s);
  if (!problems.empty()) {
    const auto& p = problems.front();
    throw std::runtime_error(fmt::format("outcome scene ({}) is invalid: {} = {} (valid {}) {}", set.label, p.field,
                                         p.value, p.valid_range, p.description));
  }
  // Exactly the settings the acoustic stage reads that these knobs vary
  // (everything else is the example's, the same in every run).
  const std::string acoustic_key =
      fmt::format("quick={} grid={} courant={} bubbles={}", o.quick, set.grid_m, set.courant, set.bubbles);

  auto run = std::make_shared<OutcomeRun>();
  MemoryResultSink sink;
  RunControl control;
  control.threads = std::max(1, o.threads);
  const auto t0 = Clock::now();
  try {
    const RunReport report = run_simulation(s, sink, control, AcousticReuse{&acoustic_memo(), acoustic_key});
    auto stage = [&](const char* name) {
      const auto it = report.stage_wall_time_s.find(name);
      return it == report.stage_wall_time_s.end() ? 0.0 : it->second;
    };
    auto summary = [&](const char* name) {
      const auto it = report.summary.find(name);
      return it == report.summary.end() ? 0.0 : it->second;
    };
    run->acoustic_s = summary("acoustic.reused") > 0 ? summary("acoustic.reused_wall_time_s") : stage("acoustic");
    run->dem_s = stage("dem");
    run->cells_out_of_validity = summary("bubbles.cells_out_of_validity");
    run->max_wall_mach = summary("bubbles.max_wall_mach");
    run->clusters = outcomes_of(sink, s);
  } catch (const SolverError& e) {
    run->error = e.what();
    run->dem_s = std::chrono::duration<double>(Clock::now() - t0).count();
  }
  // Each run's outcome as it ends, so a long study is read while it runs.
  std::string which;
  for (std::size_t c = 0; c < run->clusters.size(); ++c) {
    if (run->clusters[c].broken) which += fmt::format("{}{}", which.empty() ? "" : " ", c + 1);
  }
  fmt::print(stderr, "  outcome: gamma {:g}, {}: {}\n", gamma, set.label,
             run->error.empty() ? fmt::format("{} of {} clusters broken; acoustic {:.1f} s, DEM {:.1f} s; broken: {}",
                                              broken_count(*run), run->clusters.size(), run->acoustic_s, run->dem_s,
                                              which)
                                : "failed: " + run->error);
  slot = run;
  return slot;
}

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string names(const std::vector<std::string>& list, std::size_t most = 8) {
  std::string out;
  for (std::size_t i = 0; i < list.size() && i < most; ++i) out += (i ? ", " : "") + list[i];
  if (list.size() > most) out += fmt::format(" and {} more", list.size() - most);
  return out;
}

// The largest of a set of per-cluster differences, and which cluster.
struct Worst {
  double value = 0;
  std::string at;
  void offer(double v, const std::string& cluster) {
    if (v >= value) {
      value = v;
      at = cluster;
    }
  }
};

// Where a setting's outcome differs from the reference's, cluster by
// cluster.
struct Comparison {
  std::vector<std::string> broken_differs;  // "cluster_0003 (broken; intact at the reference)"
  std::vector<double> breakup_shift_s;      // |t_b - t_b,ref| of the clusters broken in both
  Worst breakup_shift_s_max;
  std::vector<double> d_agg_rel;  // |D_agg / D_agg,ref - 1| of every cluster
  Worst d_agg_rel_max;
  int subclusters_differ = 0;
  std::vector<double> swing_rel;  // |S / S_ref - 1| of every cluster with a swing at the reference
  Worst swing_rel_max;
};

Comparison compare(const OutcomeRun& run, const OutcomeRun& ref) {
  Comparison c;
  for (std::size_t i = 0; i < run.clusters.size() && i < ref.clusters.size(); ++i) {
    const ClusterOutcome& a = run.clusters[i];
    const ClusterOutcome& b = ref.clusters[i];
    if (a.broken != b.broken) {
      c.broken_differs.push_back(
          fmt::format("{} ({})", a.name, a.broken ? "broken; intact at the reference" : "intact; broken at the reference"));
    }
    if (a.breakup_time_s >= 0 && b.breakup_time_s >= 0) {
      const double shift = std::abs(a.breakup_time_s - b.breakup_time_s);
      c.breakup_shift_s.push_back(shift);
      c.breakup_shift_s_max.offer(shift, a.name);
    }
    if (b.final_d_agg > 0) {
      const double rel = std::abs(a.final_d_agg / b.final_d_agg - 1);
      c.d_agg_rel.push_back(rel);
      c.d_agg_rel_max.offer(rel, a.name);
    }
    if (a.final_subclusters != b.final_subclusters) ++c.subclusters_differ;
    if (b.largest_swing_m_s > 0) {
      const double rel = std::abs(a.largest_swing_m_s / b.largest_swing_m_s - 1);
      c.swing_rel.push_back(rel);
      c.swing_rel_max.offer(rel, a.name);
    }
  }
  return c;
}

void write_cluster_csv(const StudyOptions& o, const std::string& knob, const std::vector<double>& gammas,
                       const std::vector<Setting>& ladder,
                       const std::map<std::pair<double, std::size_t>, std::shared_ptr<const OutcomeRun>>& runs) {
  std::error_code ec;
  std::filesystem::create_directories(o.out_dir, ec);
  const auto path = std::filesystem::path(o.out_dir) / (knob + "_clusters.csv");
  std::ofstream out(path);
  out << "gamma_j_m2,setting,cluster,x_m,y_m,broken,breakup_time_s,final_d_agg,final_subclusters,"
         "largest_swing_m_s\n";
  for (double gamma : gammas) {
    for (std::size_t i = 0; i < ladder.size(); ++i) {
      const auto& run = runs.at({gamma, i});
      for (const auto& c : run->clusters) {
        out << fmt::format("{:g},{},{},{:g},{:g},{},{},{:.6g},{:g},{:.6g}\n", gamma, ladder[i].label, c.name, c.x_m,
                           c.y_m, c.broken ? 1 : 0, c.breakup_time_s >= 0 ? fmt::format("{:.6g}", c.breakup_time_s) : "",
                           c.final_d_agg, c.final_subclusters, c.largest_swing_m_s);
      }
    }
  }
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

// Runs a ladder (coarse to fine, the last is the reference) for both of
// the paper's gammas and makes the rows: per gamma, one case per part of
// the outcome.
KnobResult outcome_knob(const StudyOptions& o, std::string name, std::string title, std::string value_name,
                        const std::vector<Setting>& ladder, const std::vector<double>& values,
                        const std::string& value_unit, bool acoustic_knob) {
  KnobResult k{std::move(name), std::move(title), std::move(value_name), {}, {}};
  const std::vector<double> gammas = {0.2, 2.0};
  std::map<std::pair<double, std::size_t>, std::shared_ptr<const OutcomeRun>> runs;
  for (double gamma : gammas) {
    for (std::size_t i = 0; i < ladder.size(); ++i) runs[{gamma, i}] = run_outcome(o, ladder[i], gamma);
  }
  const std::string reference = "the finest setting: " + ladder.back().label;
  for (double gamma : gammas) {
    const OutcomeRun& ref = *runs.at({gamma, ladder.size() - 1});
    if (!ref.error.empty()) {
      throw std::runtime_error(fmt::format("{}: the reference run ({}, gamma {:g}) failed: {}", k.name,
                                           ladder.back().label, gamma, ref.error));
    }
    enum class Part { kBroken, kBreakupTime, kDagg, kSubclusters, kSwing };
    struct PartSpec {
      Part part;
      const char* what;
      const char* metric;
    };
    static constexpr PartSpec kParts[] = {
        {Part::kBroken, "which clusters break", "fraction of the clusters whose broken-or-not differs"},
        {Part::kBreakupTime, "breakup time", "median |t_b - t_b,ref| of the clusters broken in both [us]"},
        {Part::kDagg, "final D_agg", "median |D_agg / D_agg,ref - 1| over the clusters"},
        {Part::kSubclusters, "sub-cluster count", "fraction of the clusters whose final sub-cluster count differs"},
        {Part::kSwing, "largest dR/dt swing", "median |swing / swing_ref - 1| over the clusters"},
    };
    // Each setting against the reference, once for all parts.
    std::vector<Comparison> against_ref(ladder.size());
    for (std::size_t i = 0; i < ladder.size(); ++i) {
      const OutcomeRun& run = *runs.at({gamma, i});
      if (run.error.empty()) against_ref[i] = compare(run, ref);
    }
    const double n = static_cast<double>(ref.clusters.size());
    for (const PartSpec& spec : kParts) {
      if (spec.part == Part::kSwing && !acoustic_knob) continue;  // the DEM step cannot change the trace
      for (std::size_t i = 0; i < ladder.size(); ++i) {
        const OutcomeRun& run = *runs.at({gamma, i});
        Row r;
        r.case_name = fmt::format("gamma {:g}: {}", gamma, spec.what);
        r.value = ladder[i].label;
        r.value_number = values[i];
        r.value_unit = value_unit;
        r.error_metric = spec.metric;
        r.reference = reference;
        r.wall_s = run.wall_s();
        r.is_reference = i + 1 == ladder.size();
        if (!run.error.empty()) {
          r.note = "failed: " + run.error;
          k.rows.push_back(r);
          continue;
        }
        const Comparison& c = against_ref[i];
        switch (spec.part) {
          case Part::kBroken:
            r.error = static_cast<double>(c.broken_differs.size()) / n;
            r.note = fmt::format("{} of {} broken{}; acoustic {:.1f} s, DEM {:.1f} s", broken_count(run),
                                 run.clusters.size(),
                                 c.broken_differs.empty() ? std::string() : "; differs at " + names(c.broken_differs, 6),
                                 run.acoustic_s, run.dem_s);
            break;
          case Part::kBreakupTime:
            r.error = median(c.breakup_shift_s) * 1e6;
            r.note = c.breakup_shift_s.empty()
                         ? std::string("no cluster broke in both")
                         : fmt::format("{} broken in both; the largest shift {:.3g} us ({})", c.breakup_shift_s.size(),
                                       c.breakup_shift_s_max.value * 1e6, c.breakup_shift_s_max.at);
            break;
          case Part::kDagg:
            r.error = median(c.d_agg_rel);
            r.note = fmt::format("the largest {:.3g} ({})", c.d_agg_rel_max.value, c.d_agg_rel_max.at);
            break;
          case Part::kSubclusters:
            r.error = c.subclusters_differ / n;
            r.note = fmt::format("{} of {} differ", c.subclusters_differ, run.clusters.size());
            break;
          case Part::kSwing:
            r.error = median(c.swing_rel);
            r.note = fmt::format("the largest {:.3g} ({}); cells out of the bubble model's range {:g}, largest "
                                 "|dR/dt|/c {:.3g}",
                                 c.swing_rel_max.value, c.swing_rel_max.at, run.cells_out_of_validity,
                                 run.max_wall_mach);
            break;
        }
        k.rows.push_back(r);
      }
      k.rows.back().baseline = true;
    }
    // The verdict: from which level on the same clusters break as at the
    // finest, and whether the two finest levels agree at all.
    std::string levels;
    std::size_t settled = ladder.size() - 1;
    for (std::size_t i = ladder.size(); i-- > 0;) {
      if (!runs.at({gamma, i})->error.empty() || !against_ref[i].broken_differs.empty()) break;
      settled = i;
    }
    for (std::size_t i = 0; i < ladder.size(); ++i) {
      const OutcomeRun& run = *runs.at({gamma, i});
      levels += fmt::format("{}{} {}", i ? ", " : "", ladder[i].label,
                            run.error.empty() ? fmt::format("{}", broken_count(run)) : std::string("failed"));
    }
    const bool finest_two_agree = settled + 1 < ladder.size();
    k.findings.push_back(fmt::format(
        "gamma {:g}: clusters broken (of {}): {}; {}", gamma, ref.clusters.size(), levels,
        finest_two_agree
            ? fmt::format("the same clusters break as at {} from {} on", ladder.back().label, ladder[settled].label)
            : fmt::format("NOT converged: the set of broken clusters still changes between {} and {}",
                          ladder[ladder.size() - 2].label, ladder.back().label)));
  }
  write_cluster_csv(o, k.name, gammas, ladder, runs);
  k.findings.push_back(fmt::format("the `paper` example{} on {} thread(s), gamma 0.2 and 2.0; per-cluster outcomes "
                                   "in {}_clusters.csv",
                                   o.quick ? " cut to 3 positions and 10 us (quick)" : "", o.threads, k.name));
  return k;
}

std::vector<Setting> vary(const Setting& base, const std::vector<double>& values, void (*set)(Setting&, double),
                          const char* format) {
  std::vector<Setting> out;
  for (double v : values) {
    Setting s = base;
    set(s, v);
    s.label = fmt::format(fmt::runtime(format), v);
    out.push_back(s);
  }
  return out;
}

}  // namespace

KnobResult knob_outcome_grid(const StudyOptions& o) {
  const Setting base = default_setting(o.quick);
  const std::vector<double> mm = o.quick ? std::vector<double>{4, 2, 1} : std::vector<double>{2, 1, 0.5};
  return outcome_knob(o, "outcome_grid", "the `paper` outcome per cluster against the acoustic grid spacing",
                      "grid spacing", vary(base, mm, [](Setting& s, double v) { s.grid_m = v * 1e-3; }, "{:g} mm"),
                      mm, "mm", true);
}

KnobResult knob_outcome_courant(const StudyOptions& o) {
  const Setting base = default_setting(o.quick);
  const std::vector<double> c = {0.5, 0.25};
  return outcome_knob(o, "outcome_courant", "the `paper` outcome per cluster against the acoustic time step",
                      "Courant fraction", vary(base, c, [](Setting& s, double v) { s.courant = v; }, "C {:g}"), c,
                      "of the stability limit", true);
}

KnobResult knob_outcome_bubble_model(const StudyOptions& o) {
  const Setting base = default_setting(o.quick);
  std::vector<Setting> ladder = {base, base};
  ladder[0].bubbles = "rayleigh_plesset";
  ladder[0].label = "rayleigh_plesset";
  ladder[1].bubbles = "keller_miksis";
  ladder[1].label = "keller_miksis";
  return outcome_knob(o, "outcome_bubble_model",
                      "the `paper` outcome per cluster: Rayleigh-Plesset against Keller-Miksis (the compressible "
                      "model as reference)",
                      "bubble model", ladder, {kNaN, kNaN}, "", true);
}

KnobResult knob_outcome_dem_step(const StudyOptions& o) {
  const Setting base = default_setting(o.quick);
  const std::vector<double> f =
      o.quick ? std::vector<double>{0.4, 0.2, 0.1} : std::vector<double>{0.4, 0.2, 0.1, 0.05, 0.025};
  return outcome_knob(o, "outcome_dem_step", "the `paper` outcome per cluster against the DEM step",
                      "DEM step fraction",
                      vary(base, f, [](Setting& s, double v) { s.dem_fraction = v; }, "DEM {:g}"), f, "of T_R",
                      false);
}

}  // namespace sonodem::study
