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

template <class Normal, class Tangential>
void run_system_loop(SystemLoop& loop) {
  DemSystem& system = loop.system;
  const FluidCoupling& fluid = loop.fluid;
  const std::vector<int>& local_cluster = loop.local_cluster;
  // The pulses' U(t) and the acoustic flow, looked up once per step (the
  // first particle of a step finds a new t) and shared by every particle.
  // Likewise the coefficients of a radius, once per radius.
  FluidCoupling::SignalsAt now;
  FluidCoupling::RadiusTerms terms;
  auto body_force = [&](std::size_t k, const Eigen::Vector3d& x, const Eigen::Vector3d& v,
                        const Eigen::Vector3d& w, double t, Eigen::Vector3d& force, Eigen::Vector3d& torque) {
    const auto& p = system.particles();
    fluid.signals_at(t, now);
    fluid.radius_terms(p.radius_m[k], terms);
    fluid.add(now, terms, local_cluster[p.cluster[k]], x, v, w, p.mass_kg[k], force, torque);
  };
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
