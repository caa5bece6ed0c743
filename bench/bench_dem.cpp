// Speed of the DEM: particle-steps per second for the paper's 55-particle
// cluster (JKR + Thornton-Yin), with and without the drag of a pulse, and
// of the neighbour-list rebuild alone.
//
//   build/bench/sonodem_bench --benchmark_filter=Dem
#include <benchmark/benchmark.h>

#include <random>

#include "dem/cluster_builder.hpp"
#include "dem/dem_system.hpp"
#include "run/simulation.hpp"
#include "plan/validation.hpp"
#include "support/memory_sink.hpp"

namespace {

using namespace sonodem;
using namespace sonodem::dem;

DemSystem make_cluster(double jiggle_m_s, bool batched = true) {
  Material m;
  const double r = 5e-6;
  const double mass = m.density_kg_m3 * 4.0 / 3.0 * 3.14159265358979 * r * r * r;
  const PairProperties pair = make_pair_properties(r, r, mass, mass, m, m);
  std::mt19937_64 rng(3);
  ParticleArrays p;
  for (const auto& x : fcc_cluster(55, 2 * r - pair.jkr_zero_load_overlap_m)) {
    auto u = [&] { return static_cast<double>(rng() % 2001) / 1000.0 - 1.0; };
    p.add(x, jiggle_m_s * Eigen::Vector3d(u(), u(), u()), Eigen::Vector3d::Zero(), r, m.density_kg_m3, 0);
  }
  DemSettings s;
  const double g = m.youngs_modulus_pa / (2 * (1 + m.poisson_ratio));
  s.time_step_s = 0.1 * 3.14159265358979 * r * std::sqrt(m.density_kg_m3 / g) / (0.1631 * m.poisson_ratio + 0.8766);
  s.skin_m = 0.2 * r;
  s.batched_contacts = batched;
  return DemSystem(p, m, s, -2 * pair.jkr_break_overlap_m);
}

// Arg 1: the batched contact path (bonded_jkr_batch.hpp); 0: every pair
// through the scalar laws, the same results bit for bit: the before and
// after of the batch in one run.
void Dem_Cluster55_JkrThorntonYin(benchmark::State& state) {
  DemSystem system = make_cluster(0.02, state.range(0) != 0);  // below capture speed: contacts load and unload, the cluster holds
  auto none = [](std::size_t, const Eigen::Vector3d&, const Eigen::Vector3d&, const Eigen::Vector3d&, double,
                 Eigen::Vector3d&, Eigen::Vector3d&) {};
  for (auto _ : state) system.step<JkrNormal, ThorntonYinTangential>(none);
  state.counters["particle_steps_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * 55, benchmark::Counter::kIsRate);
  state.counters["contacts"] = static_cast<double>(system.bonded_pairs().size());
}

void Dem_Cluster55_HertzNoFriction(benchmark::State& state) {
  DemSystem system = make_cluster(0.02);
  auto none = [](std::size_t, const Eigen::Vector3d&, const Eigen::Vector3d&, const Eigen::Vector3d&, double,
                 Eigen::Vector3d&, Eigen::Vector3d&) {};
  for (auto _ : state) system.step<HertzNormal, NoTangential>(none);
  state.counters["particle_steps_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * 55, benchmark::Counter::kIsRate);
}

// The whole stage as a job runs it: the `pulse` example's physics (drag of
// a 100 m/s pulse), 0.5 us of simulated time, results in memory.
void Dem_PulseScene(benchmark::State& state) {
  Scene s;
  s.end_time_s = 5e-7;
  s.effects.bubbles = "off";
  s.effects.dem = "on";
  s.effects.normal_contact = "jkr";
  s.effects.fluid_forces = {"drag"};
  s.clusters.present = true;
  s.pulse.signal = Pulse::Signal::kConstant;
  s.pulse.constant_velocity_m_s = 100;
  s.pulse.bubble_radius_m = 1e-5;
  if (!prepare_scene(s).empty()) throw std::runtime_error("invalid bench scene");
  double steps = 0;
  for (auto _ : state) {
    test_support::MemorySink sink;
    RunControl control;
    steps += run_simulation(s, sink, control).summary.at("dem.steps");
  }
  state.counters["particle_steps_per_s"] = benchmark::Counter(steps * 55, benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK(Dem_Cluster55_JkrThorntonYin)->ArgName("batched")->Arg(0)->Arg(1);
BENCHMARK(Dem_Cluster55_HertzNoFriction);
BENCHMARK(Dem_PulseScene)->Unit(benchmark::kMillisecond)->UseRealTime();  // runs on worker threads
