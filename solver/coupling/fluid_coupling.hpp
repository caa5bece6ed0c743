// The fluid forces a scene asks for, applied per particle: each force of
// the effect plan is one flag set at construction, so a force the scene
// does not list costs one predictable branch and nothing else. The
// fluid is the pulse model's field around each cluster's initial centre.
#pragma once

#include <Eigen/Core>

#include <limits>
#include <vector>

#include "coupling/pulse_field.hpp"
#include "dem/fluid/fluid_forces.hpp"
#include "dem/particle_arrays.hpp"
#include "scene/scene.hpp"

namespace sonodem::dem {

// The acoustic flow at a cluster's centre over time (x and y components of
// the cluster frame), linearly interpolated: a 50 um cluster is tiny beside
// a 26 cm wavelength, so the acoustic velocity is uniform over it.
class AcousticFlowTrace {
 public:
  AcousticFlowTrace(std::vector<double> time_s, std::vector<double> vx_m_s, std::vector<double> vy_m_s);
  // Velocity and its time derivative (the acoustic material derivative,
  // -grad p / rho, to first order).
  void at(double t_s, Eigen::Vector3d& velocity, Eigen::Vector3d& rate) const;

 private:
  std::vector<double> time_s_, vx_, vy_;
};

class FluidCoupling {
 public:
  // centres_m: each cluster's pulse centre, in the frame of the particle
  // positions passed to add().
  // signals: one pulse signal per cluster (the acoustic stage's dR/dt trace
  // at each cluster centre); empty: every cluster gets the scene's pulse.
  // acoustic_flow: per cluster, the acoustic velocity at its centre (the
  // effect "acoustic_flow"), added to the pulse's flow; empty: none.
  FluidCoupling(const Scene& scene, FluidForceSet forces, const std::vector<Eigen::Vector3d>& centres_m,
                const std::vector<PulseSignal>& signals = {},
                const std::vector<AcousticFlowTrace>& acoustic_flow = {});

  bool any() const { return drag_ || buoyancy_ || pressure_gradient_ || saffman_ || magnus_ || added_mass_; }

  // With added_mass on, sets each particle's inverse_mass to
  // 1 / (m + C_A rho_f V): the implicit half of the added-mass force (see
  // added_mass_kg in fluid_forces.hpp). Called once before a system's
  // first step, so the integrator's loops stay as they are and every
  // translational force, contacts included, accelerates the particle with
  // the fluid it drags along. Without added_mass it changes nothing.
  void apply_effective_mass(ParticleArrays& particles) const;

  // The time-dependent part of the fluid, per cluster, at one time: U and
  // dU/dt of each pulse, and the acoustic flow with its rate. Looked up
  // once per step for all particles (a table search per particle was a
  // tenth of a coupled run's DEM time).
  struct SignalsAt {
    double time_s = std::numeric_limits<double>::quiet_NaN();  // NaN: not yet evaluated
    std::vector<PulseSignal::Value> pulse;
    std::vector<Eigen::Vector3d> flow_velocity, flow_rate;
  };
  // Fills `out` for time t (a no-op when it already holds t).
  void signals_at(double time_s, SignalsAt& out) const {
    if (out.time_s != time_s) fill_signals(time_s, out);
  }

  // The force coefficients that depend on a particle's radius only, kept
  // by the DEM loop for the radius it last saw (one radius in a cluster).
  struct RadiusTerms {
    double radius_m = std::numeric_limits<double>::quiet_NaN();
    DiFeliceRadiusTerms drag;
    double rubinow_keller = 0.0;   // pi R^3 rho_f
    double rotational_drag = 0.0;  // 8 pi mu R^3
  };
  // Fills `out` for this radius (a no-op when it already holds it).
  void radius_terms(double radius_m, RadiusTerms& out) const {
    if (out.radius_m != radius_m) fill_radius_terms(radius_m, out);
  }

  // Adds the fluid forces and torques on one particle of cluster `cluster`,
  // at the time `now` was evaluated for, with its radius's `terms`. The
  // kernels are fluid_forces.hpp's, in the same operations (so the same
  // bits) with what is constant in a run computed once; inline, as it runs
  // once per particle per step.
  void add(const SignalsAt& now, const RadiusTerms& terms, int cluster, const Eigen::Vector3d& x,
           const Eigen::Vector3d& v, const Eigen::Vector3d& w, double mass_kg, Eigen::Vector3d& force,
           Eigen::Vector3d& torque) const;
  // add() for every particle of a system (force and torque set, not added
  // to: they start from zero as in the DEM's force loop), several particles
  // at a time, with add()'s results to the last bit
  // (fluid_coupling_batch_inl.hpp).
  void add_all(const SignalsAt& now, const std::vector<int>& local_cluster, ParticleArrays& particles) const;
  // The same for one particle at time t (evaluates the signals itself).
  void add(int cluster, const Eigen::Vector3d& x, const Eigen::Vector3d& v, const Eigen::Vector3d& w,
           double radius_m, double mass_kg, double time_s, Eigen::Vector3d& force,
           Eigen::Vector3d& torque) const;

 private:
  bool drag_ = false, buoyancy_ = false, pressure_gradient_ = false, saffman_ = false, magnus_ = false,
       added_mass_ = false;
  void fill_signals(double time_s, SignalsAt& out) const;
  void fill_radius_terms(double radius_m, RadiusTerms& out) const;

  bool reads_fluid_ = false;
  double particle_density_kg_m3_ = 0, fluid_density_kg_m3_ = 0, fluid_viscosity_pa_s_ = 0, void_fraction_ = 1;
  // Density ratios as the kernels form them: 1 - rho_f / rho_p (buoyancy),
  // rho_f / rho_p (pressure gradient), C_A rho_f / rho_p (added mass).
  double buoyancy_factor_ = 0, pressure_gradient_factor_ = 0, added_mass_factor_ = 0;
  Eigen::Vector3d gravity_m_s2_{0.0, -9.81, 0.0};  // y is up (the paper's y < 0 below the surface)
  std::vector<PulseField> fields_;
  std::vector<AcousticFlowTrace> acoustic_flow_;
};

inline void FluidCoupling::add(const SignalsAt& now, const RadiusTerms& terms, int cluster, const Eigen::Vector3d& x,
                               const Eigen::Vector3d& v, const Eigen::Vector3d& w, double mass_kg,
                               Eigen::Vector3d& force, Eigen::Vector3d& torque) const {
  // gravity_buoyancy_force: (1 - rho_f / rho_p) m g.
  if (buoyancy_) force += buoyancy_factor_ * mass_kg * gravity_m_s2_;
  if (!reads_fluid_) return;
  const auto c = static_cast<std::size_t>(cluster);
  FluidSample fluid = fields_[c].sample(x, now.pulse[c]);
  if (!acoustic_flow_.empty()) {
    fluid.velocity += now.flow_velocity[c];
    fluid.material_derivative += now.flow_rate[c];
  }
  if (drag_) force += di_felice_drag_force(fluid, v, terms.drag, terms.radius_m, void_fraction_);
  // pressure_gradient_force: (rho_f / rho_p) m Dv/Dt.
  if (pressure_gradient_) force += pressure_gradient_factor_ * mass_kg * fluid.material_derivative;
  // The explicit half of the added mass (added_mass_force, C_A rho_f / rho_p
  // m Dv/Dt); the -C_A rho_f V du/dt half is in the particle's inverse_mass
  // (apply_effective_mass).
  if (added_mass_) force += added_mass_factor_ * mass_kg * fluid.material_derivative;
  if (saffman_) force += saffman_lift_force(fluid, v, terms.radius_m);
  if (magnus_) {
    // docs/physics.md writes the Magnus terms with (w/2 - Omega); taken
    // literally (w the particle's spin) the torque would spin a particle up
    // without bound. We use the classical forms: the rotational drag torque
    // 8 pi mu R^3 (Omega/2 - w), which opposes relative rotation, and the
    // Rubinow-Keller lift (see fluid_forces.hpp).
    force += rubinow_keller_lift_from_coefficient(fluid, v, w, terms.rubinow_keller);
    torque += rotational_drag_torque_from_coefficient(fluid, w, terms.rotational_drag);
  }
}

}  // namespace sonodem::dem

#include "coupling/fluid_coupling_batch_inl.hpp"
