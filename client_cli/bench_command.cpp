#include "bench_command.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <thread>
#include <vector>

#include "acoustic/acoustic_solver.hpp"
#include "core/thread_pool.hpp"
#include "bubble/bubble_field.hpp"
#include "bubble/bubble_parameters.hpp"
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
  if (g.json) {
    fmt::print("{{\"grid_spacing_m\": {}, \"cells\": {}, \"time_step_s\": {}, \"no_bubbles_cells_per_s\": {}, "
               "\"bubbles_1_thread_cells_per_s\": {}, \"bubbles_2_threads_cells_per_s\": {}, "
               "\"bandwidth_1_thread_bytes_per_s\": {}, \"bandwidth_2_threads_bytes_per_s\": {}, "
               "\"bandwidth_bound_cells_per_s\": {}}}\n",
               o.grid_spacing_m, cells, linear.time_step_s(), no_bubbles, with_bubbles[0], with_bubbles[1],
               bandwidth_1, bandwidth_2, bandwidth_2 / kBytesPerCellUpdate);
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
  return kExitOk;
}

}  // namespace sonodem::cli
