#include "coupling/fluid_coupling.hpp"

#include <algorithm>
#include <stdexcept>

namespace sonodem::dem {
namespace {

PulseSignal make_signal(const Pulse& pulse) {
  if (pulse.signal == Pulse::Signal::kTable) {
    return PulseSignal::table(pulse.table_time_s, pulse.table_velocity_m_s, pulse.table_acceleration_m_s2);
  }
  return PulseSignal::constant(pulse.signal == Pulse::Signal::kConstant ? pulse.constant_velocity_m_s : 0.0);
}

}  // namespace

AcousticFlowTrace::AcousticFlowTrace(std::vector<double> time_s, std::vector<double> vx_m_s,
                                     std::vector<double> vy_m_s)
    : time_s_(std::move(time_s)), vx_(std::move(vx_m_s)), vy_(std::move(vy_m_s)) {
  if (time_s_.size() < 2 || vx_.size() != time_s_.size() || vy_.size() != time_s_.size()) {
    throw std::invalid_argument("acoustic flow trace: at least two samples, equal lengths");
  }
}

void AcousticFlowTrace::at(double t, Eigen::Vector3d& velocity, Eigen::Vector3d& rate) const {
  // The segment holding t (held at the ends, with zero rate).
  if (t <= time_s_.front() || t >= time_s_.back()) {
    const std::size_t k = t <= time_s_.front() ? 0 : time_s_.size() - 1;
    velocity = {vx_[k], vy_[k], 0.0};
    rate.setZero();
    return;
  }
  const std::size_t k = static_cast<std::size_t>(std::upper_bound(time_s_.begin(), time_s_.end(), t) - time_s_.begin()) - 1;
  const double dt = time_s_[k + 1] - time_s_[k];
  const double f = (t - time_s_[k]) / dt;
  velocity = {vx_[k] + f * (vx_[k + 1] - vx_[k]), vy_[k] + f * (vy_[k + 1] - vy_[k]), 0.0};
  rate = {(vx_[k + 1] - vx_[k]) / dt, (vy_[k + 1] - vy_[k]) / dt, 0.0};
}

FluidCoupling::FluidCoupling(const Scene& scene, FluidForceSet forces, const std::vector<Eigen::Vector3d>& centres_m,
                             const std::vector<PulseSignal>& signals,
                             const std::vector<AcousticFlowTrace>& acoustic_flow)
    : acoustic_flow_(acoustic_flow) {
  drag_ = forces.has(FluidForce::kDrag);
  buoyancy_ = forces.has(FluidForce::kBuoyancy);
  pressure_gradient_ = forces.has(FluidForce::kPressureGradient);
  saffman_ = forces.has(FluidForce::kSaffman);
  magnus_ = forces.has(FluidForce::kMagnus);
  added_mass_ = forces.has(FluidForce::kAddedMass);
  reads_fluid_ = drag_ || pressure_gradient_ || saffman_ || magnus_ || added_mass_;
  particle_density_kg_m3_ = scene.particles.density_kg_m3;
  fluid_density_kg_m3_ = scene.melt.density_kg_m3;
  fluid_viscosity_pa_s_ = scene.melt.viscosity_pa_s;
  void_fraction_ = scene.numerics.dem.void_fraction;
  buoyancy_factor_ = 1.0 - fluid_density_kg_m3_ / particle_density_kg_m3_;
  pressure_gradient_factor_ = fluid_density_kg_m3_ / particle_density_kg_m3_;
  added_mass_factor_ = kAddedMassCoefficient * fluid_density_kg_m3_ / particle_density_kg_m3_;
  if (reads_fluid_) {
    // Built only when some force reads the fluid.
    for (std::size_t k = 0; k < centres_m.size(); ++k) {
      fields_.emplace_back(centres_m[k], scene.pulse.bubble_radius_m,
                           signals.empty() ? make_signal(scene.pulse) : signals.at(k), scene.melt.density_kg_m3,
                           scene.melt.viscosity_pa_s);
    }
  }
}

void FluidCoupling::apply_effective_mass(ParticleArrays& p) const {
  if (!added_mass_) return;
  // Only the translational mass: a sphere turning in place moves no fluid,
  // so inverse_inertia keeps the particle's own moment of inertia.
  for (std::size_t k = 0; k < p.size(); ++k) {
    p.inverse_mass[k] =
        1.0 / (p.mass_kg[k] + added_mass_kg(p.mass_kg[k], particle_density_kg_m3_, fluid_density_kg_m3_));
  }
}

void FluidCoupling::fill_signals(double time_s, SignalsAt& out) const {
  out.time_s = time_s;
  out.pulse.resize(fields_.size());
  for (std::size_t k = 0; k < fields_.size(); ++k) out.pulse[k] = fields_[k].signal().at(time_s);
  out.flow_velocity.resize(acoustic_flow_.size());
  out.flow_rate.resize(acoustic_flow_.size());
  for (std::size_t k = 0; k < acoustic_flow_.size(); ++k) {
    acoustic_flow_[k].at(time_s, out.flow_velocity[k], out.flow_rate[k]);
  }
}

void FluidCoupling::fill_radius_terms(double radius_m, RadiusTerms& out) const {
  out.radius_m = radius_m;
  out.drag = di_felice_radius_terms(fluid_density_kg_m3_, fluid_viscosity_pa_s_, radius_m, void_fraction_);
  out.rubinow_keller = rubinow_keller_coefficient(fluid_density_kg_m3_, radius_m);
  out.rotational_drag = rotational_drag_coefficient(fluid_viscosity_pa_s_, radius_m);
}

void FluidCoupling::add(int cluster, const Eigen::Vector3d& x, const Eigen::Vector3d& v, const Eigen::Vector3d& w,
                        double radius_m, double mass_kg, double time_s, Eigen::Vector3d& force,
                        Eigen::Vector3d& torque) const {
  SignalsAt now;
  signals_at(time_s, now);
  RadiusTerms terms;
  radius_terms(radius_m, terms);
  add(now, terms, cluster, x, v, w, mass_kg, force, torque);
}

}  // namespace sonodem::dem
