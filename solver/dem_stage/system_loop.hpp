// One DEM system run to its end: the time loop around DemSystem::step,
// templated on the contact laws so the pair loop is composed at compile
// time. The stage supplies what happens between steps (sampling, checks,
// progress, stop) as two callables that run once per step and once per
// poll interval, never per particle or per pair; the per-particle fluid
// forces are called directly.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "coupling/fluid_coupling.hpp"
#include "dem/dem_system.hpp"

namespace sonodem::dem {

struct SystemLoop {
  DemSystem& system;
  const FluidCoupling& fluid;
  // The index of each particle's cluster among this system's fluid fields.
  const std::vector<int>& local_cluster;
  // Before every step and once at the end: records what is due at the
  // current time; true when the run has reached its end.
  std::function<bool()> observe;
  // Every poll_every_steps steps: checks the state (throws SolverError) and
  // says whether the run must stop early.
  std::function<bool()> poll;
  std::int64_t poll_every_steps = 256;
};

// The per-particle body forces of a system's loop: DemSystem calls
// add_all once per force evaluation (it has no per-particle operator()).
struct FluidBodyForce {
  const FluidCoupling& fluid;
  const std::vector<int>& local_cluster;
  FluidCoupling::SignalsAt now;
  void add_all(ParticleArrays& particles, double time_s) {
    fluid.signals_at(time_s, now);
    fluid.add_all(now, local_cluster, particles);
  }
};

template <class Normal, class Tangential>
void run_system_loop(SystemLoop& loop) {
  DemSystem& system = loop.system;
  const FluidCoupling& fluid = loop.fluid;
  const std::vector<int>& local_cluster = loop.local_cluster;
  // The fluid forces of all particles at once (FluidCoupling::add_all),
  // with the pulses' U(t) and the acoustic flow looked up once per step.
  FluidBodyForce body_force{fluid, local_cluster, {}};
  // The added mass's implicit half, before any force is applied (nothing
  // when the scene does not list added_mass).
  fluid.apply_effective_mass(system.particles());
  system.initialise<Normal, Tangential>(body_force);  // contacts at t = 0
  while (!loop.observe()) {
    system.step<Normal, Tangential>(body_force);
    if (system.step_count() % loop.poll_every_steps == 0 && loop.poll()) break;
  }
}

}  // namespace sonodem::dem
