// Plain C++ form of the scene (proto/sonodem/v1/scene.proto), used by the
// solver library. The solver never sees protobuf: the server and the CLI
// convert (server/io/scene_codec), so the physics can be tested and
// benchmarked alone.
//
// Member initialisers are the defaults. A value that depends on other fields
// is NaN here and is resolved by resolve_defaults() (plan/validation.hpp).
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace sonodem {

inline constexpr double kUnset = std::numeric_limits<double>::quiet_NaN();

struct Melt {
  double density_kg_m3 = 2375.0;
  double sound_speed_m_s = 4600.0;
  double viscosity_pa_s = 1.0e-3;
  double surface_tension_n_m = 0.860;
  double vapour_pressure_pa = 0.0;
  double ambient_pressure_pa = 101325.0;
  double bulk_modulus_pa = 41.2e9;  // information only, see scene.proto
  double temperature_k = 973.0;
};

// Bounds of a region in (r, z); unset bounds are open.
struct Region {
  double r_min_m = kUnset, r_max_m = kUnset, z_min_m = kUnset, z_max_m = kUnset;
};

struct Bubbles {
  double equilibrium_radius_m = 10e-6;
  double polytropic_exponent = 1.4;
  double initial_radius_m = kUnset;  // -> equilibrium_radius_m
  double initial_wall_velocity_m_s = 0.0;
  double number_density_per_m3 = 1e9;  // the acoustic stage's bubble field
  Region region;
};

struct Crucible {
  double radius_m = 0.06;
  double liquid_height_m = 0.175;
};

struct Sonotrode {
  double tip_radius_m = 0.01;
  double immersion_depth_m = 0.02;
  double frequency_hz = 17.7e3;
  double amplitude_m = 5e-6;
};

struct Probe {
  std::string name;  // -> probe_NNNN
  double r_m = 0, z_m = 0;
};

struct HarmonicDrive {
  double amplitude_pa = 0.1e6;
  double frequency_hz = 17.7e3;
  double phase_rad = 0.0;
};

struct PressureTable {
  std::vector<double> time_s;
  std::vector<double> pressure_pa;
};

struct PressureDrive {
  enum class Waveform { kNone, kHarmonic, kTable };
  Waveform waveform = Waveform::kNone;
  HarmonicDrive harmonic;
  PressureTable table;
  double static_pressure_pa = 0.0;
};

// Effect keywords as the user wrote them; plan/effect_registry.cpp lists
// the valid ones, and plan_effects() resolves them (nothing past it reads
// these strings but the result's /parameters/effects).
struct Effects {
  std::string bubbles = "rayleigh_plesset";
  std::string acoustic = "off";
  std::string dem = "off";
  std::string normal_contact = "auto";
  std::string tangential_contact = "thornton_yin";
  std::vector<std::string> fluid_forces;  // empty: none
};

struct Vec3 {
  double x = 0, y = 0, z = 0;
};

struct ExplicitParticle {
  Vec3 position_m, velocity_m_s, angular_velocity_rad_s;
  double radius_m = kUnset;  // -> particles.radius_m
};

struct Particles {
  double radius_m = 5e-6;
  double youngs_modulus_pa = 450e9;
  double poisson_ratio = 0.185;
  double density_kg_m3 = 2600.0;
  double friction_coefficient = 0.3;
  double surface_energy_j_m2 = 0.2;
  std::vector<ExplicitParticle> explicit_particles;
  // The DEM runs from here to end_time_s (the acoustic stage from 0).
  double release_time_s = 0.0;
};

struct ClusterGrid {
  int rows = 1, columns = 1;
  double first_column_x_m = 0, first_row_y_m = 0;
  double column_spacing_m = 0.005, row_spacing_m = 0.01;
};

struct Clusters {
  std::string packing = "fcc";
  int particle_count = 55;
  std::uint64_t seed = 1;
  ClusterGrid grid;
  std::vector<Vec3> centres_m;  // when given, replaces the grid
  bool present = false;         // the scene has a clusters section
};

struct Pulse {
  enum class Signal { kNone, kConstant, kTable };
  Signal signal = Signal::kNone;
  double constant_velocity_m_s = 0;
  std::vector<double> table_time_s, table_velocity_m_s;
  // Optional: the mean dU/dt over [t_i, t_i+1) per point (empty: the slope
  // of the velocity's linear interpolant; coupling/pulse_field.hpp).
  std::vector<double> table_acceleration_m_s2;
  double bubble_radius_m = kUnset;  // -> bubbles.equilibrium_radius_m
};

struct DemNumerics {
  double time_step_fraction = 0.1;
  double skin_fraction = 0.2;
  double normal_damping_ratio = 0.0;
  double void_fraction = 1.0;
};

struct BubbleNumerics {
  double relative_tolerance = 1e-8;
  double initial_step_s = 1e-10;
  double min_step_s = 1e-22;
  double max_step_s = kUnset;  // -> 1/20 of the shortest period
  std::int64_t max_step_count = 2'000'000'000;
};

struct AcousticNumerics {
  double grid_spacing_m = 1e-3;
  int spatial_order = 6;
  std::string time_scheme = "leapfrog";
  double courant_fraction = 0.5;
  double time_step_s = kUnset;  // -> courant_fraction x the stability limit
};

struct Numerics {
  BubbleNumerics bubble;
  DemNumerics dem;
  AcousticNumerics acoustic;
};

struct Outputs {
  double sample_interval_s = kUnset;  // -> shortest period / samples_per_period
  double samples_per_period = 40.0;
  double dem_sample_interval_s = kUnset;  // -> end_time_s / 400
  std::vector<double> snapshot_times_s;
  std::vector<Probe> probes;
  double probe_samples_per_period = 40.0;
  std::vector<double> field_snapshot_times_s;
  int peak_valley_cluster = 23;  // clamped to the clusters there are
};

struct Scene {
  std::string name;
  std::string description;
  double end_time_s = kUnset;  // required
  Melt melt;
  Bubbles bubbles;
  PressureDrive drive;
  Effects effects;
  Numerics numerics;
  Outputs outputs;
  Particles particles;
  Clusters clusters;
  Pulse pulse;
  Crucible crucible;
  Sonotrode sonotrode;
};

}  // namespace sonodem
