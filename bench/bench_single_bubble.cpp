// Speed of the single-bubble stage: wall time of 10 drive periods and
// integrator steps per second, for each bubble model and tolerance, with
// results kept in memory (no file I/O in the measurement).
//
//   build/bench/sonodem_bench --benchmark_filter=SingleBubble
#include <benchmark/benchmark.h>

#include "run/simulation.hpp"
#include "plan/validation.hpp"
#include "support/memory_sink.hpp"

namespace {

sonodem::Scene bench_scene(const char* model, double amplitude_pa, double tolerance) {
  sonodem::Scene s;
  s.end_time_s = 10 / 17.7e3;  // 10 periods of the sonotrode
  s.drive.waveform = sonodem::PressureDrive::Waveform::kHarmonic;
  s.drive.harmonic.amplitude_pa = amplitude_pa;
  s.effects.bubbles = model;
  s.numerics.bubble.relative_tolerance = tolerance;
  if (!sonodem::prepare_scene(s).empty()) throw std::runtime_error("invalid bench scene");
  return s;
}

void run(benchmark::State& state, const char* model, double amplitude_pa) {
  const double tolerance = std::pow(10.0, -static_cast<double>(state.range(0)));
  const sonodem::Scene scene = bench_scene(model, amplitude_pa, tolerance);
  double steps = 0;
  for (auto _ : state) {
    sonodem::test_support::MemorySink sink;
    sonodem::RunControl control;
    const auto report = sonodem::run_simulation(scene, sink, control);
    steps += report.summary.at("bubble.steps_accepted") + report.summary.at("bubble.steps_rejected");
  }
  state.counters["steps_per_s"] = benchmark::Counter(steps, benchmark::Counter::kIsRate);
  state.counters["steps"] = benchmark::Counter(steps / state.iterations());
}

void SingleBubble_RP_0p1MPa(benchmark::State& s) { run(s, "rayleigh_plesset", 0.1e6); }
void SingleBubble_KM_0p1MPa(benchmark::State& s) { run(s, "keller_miksis", 0.1e6); }
void SingleBubble_KM_0p5MPa(benchmark::State& s) { run(s, "keller_miksis", 0.5e6); }

}  // namespace

// The argument is -log10 of the relative tolerance.
BENCHMARK(SingleBubble_RP_0p1MPa)->DenseRange(6, 10, 2)->Unit(benchmark::kMillisecond);
BENCHMARK(SingleBubble_KM_0p1MPa)->DenseRange(6, 10, 2)->Unit(benchmark::kMillisecond);
BENCHMARK(SingleBubble_KM_0p5MPa)->DenseRange(6, 10, 2)->Unit(benchmark::kMillisecond);

