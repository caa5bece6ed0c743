#include "bench_command.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "acoustic/acoustic_solver.hpp"
#include "core/thread_pool.hpp"
#include "bubble/bubble_field.hpp"
#include "bubble/bubble_parameters.hpp"
#include "core/memory_result_sink.hpp"
#include "core/run_control.hpp"
#include "io/example_scenes.hpp"
#include "io/scene_codec.hpp"
#include "plan/validation.hpp"
#include "run/simulation.hpp"
#include "scene/scene.hpp"

namespace sonodem::cli {
namespace {

using Clock = std::chrono::steady_clock;

// STREAM-style triad a = b + s c over arrays far larger than the caches, on
// `threads` threads: the sustainable memory bandwidth [bytes/s] (3 arrays x
// 8 bytes per element, the write-allocate read not counted, as STREAM does).
double triad_bandwidth(int threads) {
  const std::size_t n = std::size_t{1} << 25;  // 32 Mi doubles: 256 MiB per array
  std::vector<double> a(n, 0.0), b(n, 1.0), c(n, 2.0);
  double best = 0;
  for (int repeat = 0; repeat < 5; ++repeat) {
    const auto start = Clock::now();
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) {
      pool.emplace_back([&, t] {
        const std::size_t lo = n * t / threads, hi = n * (t + 1) / threads;
        for (std::size_t i = lo; i < hi; ++i) a[i] = b[i] + 3.0 * c[i];
      });
    }
    for (auto& th : pool) th.join();
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    best = std::max(best, 3.0 * 8.0 * static_cast<double>(n) / seconds);
  }
  if (a[n / 2] != 7.0) throw CliError(kExitServerError, "triad check failed");
  return best;
}

// As the acoustic stage does: the bubbles advance on the run's pool.
struct BubbleHook final : acoustic::SourceHook {
  BubbleField* field = nullptr;
  ThreadPool* pool = nullptr;
  void add_source(const acoustic::StepSource& step) override {
    field->advance(step.start_time_s, step.time_step_s, step.pressure_start_pa, step.pressure_end_pa,
                   step.void_fraction_change, *pool);
  }
};

// Cell updates per second of `steps` steps after a warm-up.
double measure(acoustic::AcousticSolver& solver, acoustic::SourceHook* hook, int steps) {
  for (int k = 0; k < 10; ++k) solver.step(hook);
  const auto start = Clock::now();
  for (int k = 0; k < steps; ++k) solver.step(hook);
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return static_cast<double>(solver.fluid_cells().size()) * steps / seconds;
}

// The paper scene's acoustic stage as a job runs it (run_simulation, the
// stage's own clock): the `paper` example without its particles, so only
// the sound and its bubble field run: 1 mm cells, a bubble in each, the
// collapses under the tip from 3 us on. This is the bubble field's real
// work, which the uniform "bubbles in every cell" rows above (a few hundred
// steps of a gentle start) do not show.
struct PaperStageRow {
  int threads = 0;
  double cells = 0, steps = 0, wall_s = 0, substeps = 0;
  double cell_updates_per_s() const { return cells * steps / wall_s; }
  double substeps_per_cell_step() const { return substeps / (cells * steps); }
};

Scene paper_acoustics_only(double end_time_s) {
  const auto example = io::find_example_scene("paper");
  if (!example) throw CliError(kExitNotFound, "bench acoustic: no example scene `paper`");
  Scene s = io::scene_from_proto(io::parse_scene_json(example->json));
  s.end_time_s = end_time_s;
  s.effects.dem = "off";
  const Scene defaults;
  s.effects.normal_contact = defaults.effects.normal_contact;
  s.effects.tangential_contact = defaults.effects.tangential_contact;
  s.effects.fluid_forces.clear();
  s.clusters = defaults.clusters;
  s.outputs.snapshot_times_s.clear();
  s.outputs.field_snapshot_times_s.clear();
  const FieldViolations problems = prepare_scene(s);
  if (!problems.empty()) {
    const auto& p = problems.front();
    throw CliError(kExitInvalidScene, fmt::format("bench acoustic: the paper scene without particles: {} = {} (valid {})",
                                                  p.field, p.value, p.valid_range));
  }
  return s;
}

PaperStageRow measure_paper_stage(const Scene& scene, int threads) {
  MemoryResultSink sink;
  RunControl control;
  control.threads = threads;
  const RunReport report = run_simulation(scene, sink, control);
  auto get = [](const std::map<std::string, double>& m, const char* key) {
    const auto it = m.find(key);
    if (it == m.end()) throw CliError(kExitServerError, fmt::format("bench acoustic: the run reported no {}", key));
    return it->second;
  };
  PaperStageRow r;
  r.threads = threads;
  r.cells = get(report.summary, "acoustic.cells");
  r.steps = get(report.summary, "acoustic.steps");
  r.substeps = get(report.summary, "bubbles.substeps");
  r.wall_s = get(report.stage_wall_time_s, "acoustic");
  return r;
}

}  // namespace

int cmd_bench_acoustic(const GlobalOptions& g, const BenchOptions& o) {
  const auto settings = acoustic::paper_crucible_settings(o.grid_spacing_m, 6, acoustic::TimeScheme::leapfrog, 0.9);
  std::vector<std::pair<std::string, double>> rows;

  // The wave update streams p, v_r, v_z in and out once per step: at least
  // 6 x 8 bytes per cell update from memory (neighbours come from cache).
  constexpr double kBytesPerCellUpdate = 48.0;
  const double bandwidth_1 = triad_bandwidth(1);
  const double bandwidth_2 = triad_bandwidth(2);

  acoustic::AcousticSolver linear(settings);
  const double no_bubbles = measure(linear, nullptr, o.steps);

  Scene defaults;  // liquid Al, R0 = 10 um, RP: the crucible example's bubbles
  BubbleFieldSettings b;
  b.model = BubbleModel::kRayleighPlesset;
  b.bubble = make_bubble_parameters(defaults.melt, defaults.bubbles);
  b.relative_tolerance = 1e-8;
  b.min_step_s = 1e-22;
  b.max_step_s = 1.5e-7;
  b.max_substeps_per_cell_step = 10'000'000;
  b.local_feedback_stiffness_pa = defaults.melt.density_kg_m3 * defaults.melt.sound_speed_m_s * defaults.melt.sound_speed_m_s;
  double with_bubbles[2] = {0, 0};
  for (int threads : {1, 2}) {
    acoustic::AcousticSolver solver(settings);
    BubbleField field(b, std::vector<double>(solver.fluid_cells().size(), 1e9));
    ThreadPool pool(threads);
    BubbleHook hook;
    hook.field = &field;
    hook.pool = &pool;
    with_bubbles[threads - 1] = measure(solver, &hook, std::max(40, o.steps / 2));
  }
  const std::size_t cells = linear.fluid_cells().size();
  std::vector<PaperStageRow> paper;
  if (o.paper_window_s > 0) {
    const Scene scene = paper_acoustics_only(o.paper_window_s);
    for (int threads : {1, 2}) paper.push_back(measure_paper_stage(scene, threads));
  }
  if (g.json) {
    std::string paper_rows;
    for (const PaperStageRow& r : paper) {
      paper_rows += fmt::format("{}{{\"threads\": {}, \"cells\": {}, \"steps\": {}, \"wall_s\": {}, "
                                "\"cell_updates_per_s\": {}, \"substeps_per_cell_step\": {}}}",
                                paper_rows.empty() ? "" : ", ", r.threads, r.cells, r.steps, r.wall_s,
                                r.cell_updates_per_s(), r.substeps_per_cell_step());
    }
    fmt::print("{{\"grid_spacing_m\": {}, \"cells\": {}, \"time_step_s\": {}, \"no_bubbles_cells_per_s\": {}, "
               "\"bubbles_1_thread_cells_per_s\": {}, \"bubbles_2_threads_cells_per_s\": {}, "
               "\"bandwidth_1_thread_bytes_per_s\": {}, \"bandwidth_2_threads_bytes_per_s\": {}, "
               "\"bandwidth_bound_cells_per_s\": {}, \"paper_window_s\": {}, \"paper_stage\": [{}]}}\n",
               o.grid_spacing_m, cells, linear.time_step_s(), no_bubbles, with_bubbles[0], with_bubbles[1],
               bandwidth_1, bandwidth_2, bandwidth_2 / kBytesPerCellUpdate, o.paper_window_s, paper_rows);
    return kExitOk;
  }
  fmt::print("acoustic stage, the paper's crucible: {} melt cells of {} mm, order 6 leapfrog, dt = {:.3g} s\n",
             cells, o.grid_spacing_m * 1e3, linear.time_step_s());
  fmt::print("memory bandwidth (triad): {:.2f} GB/s on 1 thread, {:.2f} GB/s on 2 threads\n", bandwidth_1 * 1e-9,
             bandwidth_2 * 1e-9);
  fmt::print("bandwidth bound of the wave update ({} bytes per cell update): {:.3g} cells/s (1 thread), {:.3g} "
             "cells/s (2 threads)\n\n",
             kBytesPerCellUpdate, bandwidth_1 / kBytesPerCellUpdate, bandwidth_2 / kBytesPerCellUpdate);
  fmt::print("{:<34} {:>8} {:>16} {:>14}\n", "case", "threads", "cell updates/s", "of bound");
  fmt::print("{:<34} {:>8} {:>16.4g} {:>13.0f}%\n", "no bubbles (wave update)", 1, no_bubbles,
             100 * no_bubbles / (bandwidth_1 / kBytesPerCellUpdate));
  fmt::print("{:<34} {:>8} {:>16.4g} {:>14}\n", "bubbles in every cell (RP)", 1, with_bubbles[0], "-");
  fmt::print("{:<34} {:>8} {:>16.4g} {:>14}\n", "bubbles in every cell (RP)", 2, with_bubbles[1], "-");
  fmt::print("\nThe wave update runs on one thread (the bubbles, the costly part, on the run's threads).\n");
  if (!paper.empty()) {
    fmt::print("\nthe paper scene's acoustic stage (example `paper` without its particles: {:.0f} cells of 1 mm, a "
               "bubble in each, Rayleigh-Plesset), 0 to {:.3g} us ({:.0f} steps), as a job runs it:\n",
               paper.front().cells, o.paper_window_s * 1e6, paper.front().steps);
    fmt::print("{:>8} {:>10} {:>16} {:>24}\n", "threads", "wall [s]", "cell updates/s", "sub-steps per cell-step");
    for (const PaperStageRow& r : paper) {
      fmt::print("{:>8} {:>10.3f} {:>16.4g} {:>24.3f}\n", r.threads, r.wall_s, r.cell_updates_per_s(),
                 r.substeps_per_cell_step());
    }
  }
  return kExitOk;
}

}  // namespace sonodem::cli
