// `sonodem bench dem`: the DEM stage's speed on three workloads, each run
// through run_simulation exactly as a job runs it (the same systems, thread
// pool, sampling and checks), timed by the stage's own wall clock.
//
// Why whole runs and not the bare kernel: what users wait for is the stage,
// and a kernel measured alone hides the per-particle fluid forces, the
// sampling and the load balance across threads. The Google benchmarks
// (bench/bench_dem.cpp) time the bare step.
//
// The workloads:
// - dense: the example `cluster-grid` with no fluid and no pulse, so the 54
//   clusters of 55 particles rest in their JKR bonds (11,664 contacts) and
//   every step is contact work; the case bench/compare_lammps.sh runs in
//   LAMMPS as grid54-rest.
// - broken: the example `pulse` (one cluster shattered by a 100 m/s drag
//   pulse): few contacts, free flight, neighbour-list rebuilds.
// - coupled: the example `paper` at gamma = 2.0 (the main job's costlier
//   half: most clusters stay intact), its Table III forces driven by the
//   acoustic stage's traces, for the first microseconds after the release.
//   The acoustic stage runs once and is replayed for every other run.
#include "bench_dem_command.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <fstream>
#include <limits>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "acoustic_stage/in_memory_acoustic_cache.hpp"
#include "core/memory_result_sink.hpp"
#include "core/run_control.hpp"
#include "io/example_scenes.hpp"
#include "plan/validation.hpp"
#include "run/simulation.hpp"
#include "io/scene_codec.hpp"

namespace sonodem::cli {
namespace {

struct Workload {
  std::string name;
  std::string description;
  Scene scene;
  AcousticReuse reuse;  // the coupled workload replays its acoustic stage
};

struct Record {
  std::string workload;
  int threads = 0;
  double systems = 0;  // independent DEM systems (at most one thread each)
  double particles = 0;
  double contacts = 0;  // mean pairs in contact per step
  double steps = 0;     // steps of each system
  double wall_s = 0;    // the DEM stage, fastest of the repeats
  double particle_steps_per_s = 0;
  double contact_steps_per_s = 0;
  double batched_fraction = 0;  // of the contact evaluations, the batched JKR path's
};

Scene example(const std::string& name) {
  const auto e = io::find_example_scene(name);
  if (!e) throw CliError(kExitNotFound, fmt::format("bench dem needs the example scene `{}`", name));
  return io::scene_from_proto(io::parse_scene_json(e->json));
}

void prepare_or_throw(Scene& s, const std::string& workload) {
  const FieldViolations problems = prepare_scene(s);
  if (!problems.empty()) {
    const auto& p = problems.front();
    throw CliError(kExitInvalidScene, fmt::format("bench dem: workload {}: {} = {} (valid {}) {}", workload, p.field,
                                                  p.value, p.valid_range, p.description));
  }
}

std::vector<Workload> make_workloads(const DemBenchOptions& o, InMemoryAcousticStageCache& cache) {
  std::vector<Workload> out;
  for (const std::string& name : o.workloads) {
    Workload w;
    w.name = name;
    if (name == "dense") {
      Scene s = example("cluster-grid");
      s.effects.fluid_forces.clear();
      s.pulse.constant_velocity_m_s = 0;
      s.outputs.snapshot_times_s.clear();
      s.numerics.dem.time_step_fraction = 0.1;
      s.end_time_s = o.dense_steps * 0.1 * rayleigh_time_s(s.particles);
      w.description = fmt::format("54 clusters of 55 particles at rest in their JKR bonds, Thornton-Yin, no fluid, "
                                  "dt 0.1 T_R, {} steps",
                                  o.dense_steps);
      w.scene = s;
    } else if (name == "broken") {
      Scene s = example("pulse");
      s.outputs.snapshot_times_s.clear();
      w.description = "one 55-particle cluster shattered by a 100 m/s drag pulse (example `pulse`), 3 us at 0.1 T_R";
      w.scene = s;
    } else if (name == "coupled") {
      Scene s = example("paper");
      s.particles.surface_energy_j_m2 = 2.0;
      s.end_time_s = s.particles.release_time_s + o.coupled_window_s;
      s.outputs.snapshot_times_s.clear();
      s.outputs.field_snapshot_times_s.clear();
      w.description = fmt::format(
          "the `paper` example at gamma 2.0: 54 clusters, Table III forces on the acoustic traces, {:.3g} us after "
          "the release at 0.1 T_R (acoustic stage computed once, replayed)",
          o.coupled_window_s * 1e6);
      w.scene = s;
      // The replayed stage must be this scene's: only end_time_s may not
      // differ between the runs that share the key, and it does not.
      w.reuse = AcousticReuse{&cache, fmt::format("bench-dem coupled end={}", s.end_time_s)};
    } else {
      throw CliError(kExitUsage, fmt::format("bench dem: --workload {}: valid are dense, broken, coupled", name));
    }
    prepare_or_throw(w.scene, name);
    out.push_back(std::move(w));
  }
  return out;
}

double value(const std::map<std::string, double>& m, const char* key) {
  const auto it = m.find(key);
  if (it == m.end()) throw CliError(kExitServerError, fmt::format("bench dem: the run reported no {}", key));
  return it->second;
}

Record measure(const Workload& w, int threads, int repeats) {
  Record r;
  r.workload = w.name;
  r.threads = threads;
  r.wall_s = std::numeric_limits<double>::infinity();
  for (int k = 0; k < repeats; ++k) {
    MemoryResultSink sink;
    RunControl control;
    control.threads = threads;
    const RunReport report = run_simulation(w.scene, sink, control, w.reuse);
    const double wall = value(report.stage_wall_time_s, "dem");
    if (wall >= r.wall_s) continue;
    const double systems = value(report.summary, "dem.systems");
    const double particle_steps = value(report.summary, "dem.particle_steps");
    const double contact_evaluations = value(report.summary, "dem.contact_evaluations");
    r.wall_s = wall;
    // Every system runs the same steps (one clock, one step for the run).
    r.steps = value(report.summary, "dem.steps") / systems;
    r.particles = particle_steps / r.steps;
    r.systems = systems;
    // The forces are evaluated once more than there are steps (at the start).
    r.contacts = contact_evaluations / (r.steps + 1);
    r.particle_steps_per_s = particle_steps / wall;
    r.contact_steps_per_s = contact_evaluations / wall;
    r.batched_fraction =
        contact_evaluations > 0 ? value(report.summary, "dem.batched_contact_evaluations") / contact_evaluations : 0.0;
  }
  return r;
}

std::string machine_line() {
  std::string model = "unknown CPU";
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string line; std::getline(cpuinfo, line);) {
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  }
  const std::time_t now = std::time(nullptr);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  return fmt::format("{}, {} hardware threads, {}", model, std::thread::hardware_concurrency(), date);
}

}  // namespace

int cmd_bench_dem(const GlobalOptions& g, const DemBenchOptions& o) {
  InMemoryAcousticStageCache cache;
  const std::vector<Workload> workloads = make_workloads(o, cache);
  if (!g.json) {
    fmt::print("DEM stage speed on {}\n", machine_line());
    fmt::print("each row: the fastest of {} runs of the stage (its own wall clock); contacts: mean pairs in contact "
               "per step\n\n",
               o.repeats);
    for (const auto& w : workloads) fmt::print("  {:<8} {}\n", w.name, w.description);
    fmt::print("\n{:<8} {:>7} {:>9} {:>9} {:>8} {:>9} {:>16} {:>16} {:>11} {:>8}\n", "workload", "threads",
               "particles", "contacts", "steps", "wall [s]", "particle-steps/s", "contact-steps/s", "ns/contact",
               "batched");
  }
  std::vector<Record> records;
  for (const auto& w : workloads) {
    double one_thread = 0;
    double systems = 0;
    for (int threads : o.threads) {
      if (systems > 0 && threads > systems) {
        // A system runs on one thread: more threads than systems measure nothing new.
        if (!g.json) fmt::print("{:<8} {:>7} (skipped: {:.0f} system(s), each on one thread)\n", w.name, threads, systems);
        continue;
      }
      const Record r = measure(w, threads, o.repeats);
      systems = r.systems;
      records.push_back(r);
      if (g.json) continue;
      if (threads == 1) one_thread = r.wall_s;
      const std::string speedup = threads > 1 && one_thread > 0 ? fmt::format("  ({:.2f}x 1 thread)", one_thread / r.wall_s) : "";
      fmt::print("{:<8} {:>7} {:>9.0f} {:>9.0f} {:>8.0f} {:>9.3f} {:>16.4g} {:>16.4g} {:>11.1f} {:>7.1f}%{}\n",
                 r.workload, r.threads, r.particles, r.contacts, r.steps, r.wall_s, r.particle_steps_per_s,
                 r.contact_steps_per_s, r.contact_steps_per_s > 0 ? 1e9 * r.threads / r.contact_steps_per_s : 0.0,
                 100 * r.batched_fraction, speedup);
    }
  }
  if (g.json) {
    fmt::print("[");
    for (std::size_t k = 0; k < records.size(); ++k) {
      const Record& r = records[k];
      fmt::print("{}\n {{\"workload\": \"{}\", \"threads\": {}, \"systems\": {}, \"particles\": {}, \"contacts\": {}, \"steps\": {}, "
                 "\"wall_s\": {}, \"particle_steps_per_s\": {}, \"contact_steps_per_s\": {}, \"batched_fraction\": {}}}",
                 k ? "," : "", r.workload, r.threads, r.systems, r.particles, r.contacts, r.steps, r.wall_s,
                 r.particle_steps_per_s, r.contact_steps_per_s, r.batched_fraction);
    }
    fmt::print("\n]\n");
  } else {
    fmt::print("\nns/contact: thread-seconds per contact-step (all of the stage's work divided by its contacts).\n"
               "batched: the share of contact evaluations the batched JKR path took (bonded, peeling, not sliding);\n"
               "the rest went through the scalar laws. Both give the same results bit for bit.\n");
  }
  return kExitOk;
}

}  // namespace sonodem::cli
