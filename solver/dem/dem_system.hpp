// One DEM system: particles that may touch one another, advanced with
// velocity Verlet (positions and rotations). The pair loop is a template on
// the normal and tangential laws, chosen once per system by the law's
// registry entry (dem/contact/normal_law_entry.hpp), so there is no virtual
// call per pair and "none" costs nothing.
// Per-particle body forces (fluid, gravity) come from a callable the stage
// passes in, evaluated once per particle per step.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products

#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "dem/contact/bonded_jkr_batch.hpp"
#include "dem/contact/contact_laws.hpp"
#include "dem/neighbour_list.hpp"
#include "dem/particle_arrays.hpp"

namespace sonodem::dem {

struct DemSettings {
  double time_step_s = 1e-10;
  // Viscous normal damping as a fraction of critical damping of the
  // linearised contact (0: none; the laws' own hysteresis dissipates).
  double normal_damping_ratio = 0.0;
  double skin_m = 1e-6;
  double start_time_s = 0.0;  // the clock at the first step (the scene's particles.release_time_s)
  // JKR + Thornton-Yin: evaluate the bonded, peeling contacts many at a
  // time (dem/contact/bonded_jkr_batch.hpp), bit for bit the scalar laws'
  // results. false sends every pair through the scalar laws: the
  // reference the batched path is tested against.
  bool batched_contacts = true;
};

struct StepDiagnostics {
  double max_overlap_ratio = 0;  // max delta / min(R_i, R_j) seen
  // Pairs whose contact law ran and left them in contact, summed over
  // every force evaluation: the work count behind contact-steps per second
  // (`sonodem bench dem`). One add per contact, nothing else.
  std::int64_t contact_evaluations = 0;
  // Of those, the ones the batched JKR path evaluated (the rest went
  // through the scalar laws).
  std::int64_t batched_contact_evaluations = 0;
};

class DemSystem {
 public:
  DemSystem(ParticleArrays particles, Material material, DemSettings settings, double range_extra_m);

  ParticleArrays& particles() { return particles_; }
  const ParticleArrays& particles() const { return particles_; }
  const NeighbourList& neighbours() const { return neighbours_; }
  double time_s() const { return time_s_; }
  std::int64_t step_count() const { return steps_; }
  const StepDiagnostics& diagnostics() const { return diagnostics_; }
  const Material& material() const { return material_; }

  // Bonded pairs (i, j) now: the contact graph for sub-clusters.
  std::vector<std::pair<int, int>> bonded_pairs() const;

  // One velocity-Verlet step. body_force(k, position, velocity,
  // angular_velocity, time, force_out, torque_out) adds the per-particle
  // forces (fluid, gravity) of particle k to its zeroed force and torque;
  // or, where body_force has add_all(particles, time), that sets every
  // particle's force and torque at once.
  template <class Normal, class Tangential, class BodyForce>
  void step(BodyForce&& body_force);

  // Computes the forces (and so the contacts) at the current state, once,
  // so the contact graph is known before the first step.
  template <class Normal, class Tangential, class BodyForce>
  void initialise(BodyForce&& body_force) {
    compute_forces<Normal, Tangential>(body_force);
    forces_valid_ = true;
  }

  // Kinetic (translational + rotational) energy.
  double kinetic_energy_j() const;

 private:
  template <class Normal, class Tangential, class BodyForce>
  void compute_forces(BodyForce&& body_force);
  PairProperties pair_properties(int i, int j) const;

  ParticleArrays particles_;
  Material material_;
  DemSettings settings_;
  NeighbourList neighbours_;
  double time_s_ = 0.0;
  std::int64_t steps_ = 0;
  bool forces_valid_ = false;
  StepDiagnostics diagnostics_;
};

template <class Normal, class Tangential, class BodyForce>
void DemSystem::compute_forces(BodyForce&& body_force) {
  auto& p = particles_;
  const std::size_t n = p.size();
  if (neighbours_.needs_rebuild(p)) {
    neighbours_.rebuild(p, [this](int i, int j) { return pair_properties(i, j); });
  }
  if constexpr (requires { body_force.add_all(p, time_s_); }) {
    // All particles at once (the fluid coupling's batch): it sets each
    // particle's force and torque as the per-particle form below adds them
    // to zero.
    body_force.add_all(p, time_s_);
  } else {
    for (std::size_t k = 0; k < n; ++k) {
      p.force_n[k].setZero();
      p.torque_n_m[k].setZero();
      body_force(k, p.position_m[k], p.velocity_m_s[k], p.angular_velocity_rad_s[k], time_s_, p.force_n[k],
                 p.torque_n_m[k]);
    }
  }
  const double dt = settings_.time_step_s;
  // One pair through the scalar laws (adds its forces to the particles).
  auto scalar_pair = [&](PairEntry& pair) {
    const int i = pair.i, j = pair.j;
    const Eigen::Vector3d d = p.position_m[j] - p.position_m[i];
    const double distance = d.norm();
    const double ri = p.radius_m[i], rj = p.radius_m[j];
    const double overlap = ri + rj - distance;
    if (!pair.history.bonded && overlap < 0) return;  // apart: nothing acts
    const NormalResult normal = Normal::evaluate(pair.properties, overlap, pair.history);
    if (!normal.in_contact) {
      pair.history = ContactHistory{};
      return;
    }
    const Eigen::Vector3d unit = d / distance;  // from i to j
    // Velocity of i's contact point relative to j's (lever arms to the
    // contact point at each surface).
    const Eigen::Vector3d relative = p.velocity_m_s[i] - p.velocity_m_s[j] +
                                     (ri * p.angular_velocity_rad_s[i] + rj * p.angular_velocity_rad_s[j]).cross(unit);
    const double normal_speed = relative.dot(unit);  // > 0 approaching
    double normal_force = normal.force_n;
    if (settings_.normal_damping_ratio > 0) {
      // Critical damping of the local contact stiffness 2 E* a (Hertz's
      // dP/ddelta), as in the linear-spring-dashpot convention.
      const double stiffness = 2 * pair.properties.effective_modulus_pa * normal.contact_radius_m;
      normal_force += 2 * settings_.normal_damping_ratio *
                      std::sqrt(stiffness * pair.properties.effective_mass_kg) * normal_speed;
    }
    const Eigen::Vector3d tangential_increment = (relative - normal_speed * unit) * dt;
    const Eigen::Vector3d tangential =
        Tangential::template update<Normal>(pair.properties, normal, unit, tangential_increment, pair.history);
    pair.history.normal_force_n = normal.force_n;
    pair.history.contact_radius_m = normal.contact_radius_m;
    ++diagnostics_.contact_evaluations;
    // P > 0 pushes i away from j.
    const Eigen::Vector3d on_i = -normal_force * unit + tangential;
    p.force_n[i] += on_i;
    p.force_n[j] -= on_i;
    // The tangential force acts at each contact point: r_i n on i, -r_j n on j.
    add_lever_torque(p.torque_n_m[i], ri, unit.x(), unit.y(), unit.z(), tangential.x(), tangential.y(), tangential.z());
    add_lever_torque(p.torque_n_m[j], rj, unit.x(), unit.y(), unit.z(), tangential.x(), tangential.y(), tangential.z());
    const double ratio = overlap / std::min(ri, rj);
    if (ratio > diagnostics_.max_overlap_ratio) diagnostics_.max_overlap_ratio = ratio;
  };
  if constexpr (std::is_same_v<Normal, JkrNormal> && std::is_same_v<Tangential, ThorntonYinTangential>) {
    // The batch has no viscous damping term: with damping, the scalar laws.
    if (settings_.batched_contacts && !(settings_.normal_damping_ratio > 0)) {
      bonded_jkr_batch::compute_contact_forces(p, neighbours_.pairs(), dt, diagnostics_.max_overlap_ratio,
                                               diagnostics_.contact_evaluations,
                                               diagnostics_.batched_contact_evaluations, scalar_pair);
      return;
    }
  }
  for (PairEntry& pair : neighbours_.pairs()) scalar_pair(pair);
}

template <class Normal, class Tangential, class BodyForce>
void DemSystem::step(BodyForce&& body_force) {
  auto& p = particles_;
  const std::size_t n = p.size();
  const double dt = settings_.time_step_s;
  if (!forces_valid_) {
    compute_forces<Normal, Tangential>(body_force);
    forces_valid_ = true;
  }
  for (std::size_t k = 0; k < n; ++k) {
    p.velocity_m_s[k] += 0.5 * dt * p.inverse_mass[k] * p.force_n[k];
    p.angular_velocity_rad_s[k] += 0.5 * dt * p.inverse_inertia[k] * p.torque_n_m[k];
    p.position_m[k] += dt * p.velocity_m_s[k];
  }
  time_s_ += dt;
  compute_forces<Normal, Tangential>(body_force);
  for (std::size_t k = 0; k < n; ++k) {
    p.velocity_m_s[k] += 0.5 * dt * p.inverse_mass[k] * p.force_n[k];
    p.angular_velocity_rad_s[k] += 0.5 * dt * p.inverse_inertia[k] * p.torque_n_m[k];
  }
  ++steps_;
}

}  // namespace sonodem::dem
