#include "regression/regression_cases.hpp"

namespace sonodem::regression {
namespace {

Scene single_bubble(const std::string& model, double amplitude_pa, double periods) {
  Scene s;
  s.effects.bubbles = model;
  s.drive.waveform = PressureDrive::Waveform::kHarmonic;
  s.drive.harmonic.amplitude_pa = amplitude_pa;
  s.end_time_s = periods / s.drive.harmonic.frequency_hz;
  return s;
}

// One FCC cluster in a constant pulse with every fluid force of the paper.
Scene pulsed_cluster(const std::string& normal, const std::string& tangential) {
  Scene s;
  s.effects.bubbles = "off";
  s.effects.dem = "on";
  s.effects.normal_contact = normal;
  s.effects.tangential_contact = tangential;
  s.effects.fluid_forces = {"drag", "buoyancy", "pressure_gradient", "saffman", "magnus"};
  s.clusters.present = true;
  s.clusters.particle_count = 13;
  s.pulse.signal = Pulse::Signal::kConstant;
  s.pulse.constant_velocity_m_s = 12.0;
  s.end_time_s = 1.5e-6;
  s.outputs.snapshot_times_s = {0.0, 0.75e-6, 1.5e-6};
  return s;
}

// Two particles meeting off-centre, so the tangential law works too: they
// touch at about 0.7 us (centres 0.8 r apart sideways) and the record's 2 us
// hold the impact and what follows. (They started 2.4 r apart until
// 2026-12-17 and never met within the run, so the contact laws were not in
// these records: the summary's dem.contact_evaluations showed it.)
Scene oblique_impact(const std::string& normal, const std::string& tangential) {
  Scene s;
  s.effects.bubbles = "off";
  s.effects.dem = "on";
  s.effects.normal_contact = normal;
  s.effects.tangential_contact = tangential;
  const double r = s.particles.radius_m;
  ExplicitParticle a, b;
  a.position_m = {-1.0 * r, 0.4 * r, 0};
  a.velocity_m_s = {0.6, 0, 0};
  b.position_m = {1.0 * r, -0.4 * r, 0};
  b.velocity_m_s = {-0.6, 0, 0};
  b.angular_velocity_rad_s = {0, 0, 2e4};
  s.particles.explicit_particles = {a, b};
  s.end_time_s = 2e-6;
  s.outputs.snapshot_times_s = {1e-6, 2e-6};
  return s;
}

Scene crucible_sound(const std::string& acoustic, int order, const std::string& scheme) {
  Scene s;
  s.effects.acoustic = acoustic;
  s.effects.bubbles = "off";
  s.numerics.acoustic.grid_spacing_m = 2e-3;
  s.numerics.acoustic.spatial_order = order;
  s.numerics.acoustic.time_scheme = scheme;
  s.end_time_s = 3e-5;
  s.outputs.probes = {{"under_tip", 0.0, -0.035}, {"wall", 0.05, -0.1}};
  s.outputs.field_snapshot_times_s = {3e-5};
  return s;
}

// The coupled scene, one way: sound, a bubble in every cell, two clusters
// driven by the dR/dt under their centres, with the acoustic flow.
Scene coupled(const std::string& bubbles) {
  Scene s;
  s.end_time_s = 6e-6;
  s.sonotrode.amplitude_m = 5e-6;
  s.bubbles.number_density_per_m3 = 1e9;
  s.effects.acoustic = "linear";
  s.effects.bubbles = bubbles;
  s.effects.dem = "on";
  s.effects.normal_contact = "jkr";
  s.effects.fluid_forces = {"drag", "pressure_gradient", "acoustic_flow"};
  s.clusters.present = true;
  s.clusters.particle_count = 13;
  s.clusters.grid.rows = 2;
  s.clusters.grid.columns = 1;
  s.clusters.grid.first_row_y_m = -0.03;
  s.numerics.acoustic.grid_spacing_m = 2e-3;
  s.outputs.probes = {{"under_tip", 0.0, -0.035}};
  s.outputs.field_snapshot_times_s = {6e-6};
  s.outputs.snapshot_times_s = {6e-6};
  return s;
}

}  // namespace

std::vector<RegressionCase> regression_cases() {
  std::vector<RegressionCase> cases;
  cases.push_back({"bubble_rayleigh_plesset", single_bubble("rayleigh_plesset", 0.12e6, 3)});
  cases.push_back({"bubble_keller_miksis", single_bubble("keller_miksis", 0.15e6, 3)});
  cases.push_back({"cluster_pulse_jkr_thornton_yin", pulsed_cluster("jkr", "thornton_yin"), 2});
  cases.push_back({"cluster_pulse_dmt_none", pulsed_cluster("dmt", "none")});
  cases.push_back({"impact_hertz_thornton_yin", oblique_impact("hertz", "thornton_yin")});
  cases.push_back({"impact_jkr_none", oblique_impact("jkr", "none")});
  cases.push_back({"sound_linear_order6_leapfrog", crucible_sound("linear", 6, "leapfrog")});
  cases.push_back({"sound_nonlinear_order4_rk4", crucible_sound("nonlinear", 4, "rk4")});
  cases.push_back({"coupled_rayleigh_plesset", coupled("rayleigh_plesset"), 2});
  return cases;
}

}  // namespace sonodem::regression
