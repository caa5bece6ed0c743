#include "io/example_scenes.hpp"

#include <algorithm>

#include "io/scene_codec.hpp"

namespace sonodem::io {

namespace {

// The `paper` scene plus what the paper leaves out, made from `paper`
// itself so the two cannot drift apart: the bubbles compressible
// (Keller-Miksis, valid to |dR/dt|/c of about 0.3, where the paper's
// Rayleigh-Plesset stops at 0.1) and the added-mass force, which for
// particles only 1.09 times as dense as the melt is as large as the
// pressure-gradient force.
ExampleScene paper_plus(const ExampleScene& paper) {
  v1::Scene plus = parse_scene_json(paper.json);
  plus.set_name("paper-plus");
  plus.set_description(
      "The `paper` scene (Manoylov et al. 2017; its crucible, sonotrode, bubbles, clusters, window and numerics) "
      "with what the paper leaves out: compressible Keller-Miksis bubbles instead of Rayleigh-Plesset, and besides "
      "the paper's Table III forces the added-mass force (C_A = 1/2), which for particles only 1.09 times as dense "
      "as the melt is as large as the pressure-gradient force.");
  plus.mutable_effects()->set_bubbles("keller_miksis");
  plus.mutable_effects()->add_fluid_forces("added_mass");
  return {"paper-plus",
          "the paper scene with Keller-Miksis bubbles and, besides the paper's forces, added mass (not in the paper)",
          scene_to_json(plus) + "\n"};
}

std::vector<ExampleScene> make_example_scenes() {
  std::vector<ExampleScene> scenes = {
      {"single-bubble",
       "one 10 um hydrogen bubble in liquid Al at 973 K, driven at 17.7 kHz and 0.15 MPa "
       "(Rayleigh-Plesset), 10 periods",
       R"({
  "name": "single-bubble",
  "description": "One hydrogen bubble (R0 = 10 um) in liquid aluminium at 973 K, driven by p(t) = -0.15 MPa sin(2 pi 17.7 kHz t): the sonotrode's frequency, just below the inertial threshold (about 0.2 MPa for this bubble).",
  "end_time_s": 5.65e-4,
  "melt": {
    "density_kg_m3": 2375,
    "sound_speed_m_s": 4600,
    "viscosity_pa_s": 0.001,
    "surface_tension_n_m": 0.86,
    "vapour_pressure_pa": 0,
    "ambient_pressure_pa": 101325
  },
  "bubbles": {
    "equilibrium_radius_m": 1e-05,
    "polytropic_exponent": 1.4
  },
  "drive": {
    "harmonic": { "amplitude_pa": 150000, "frequency_hz": 17700 }
  },
  "effects": { "bubbles": "rayleigh_plesset", "acoustic": "off" },
  "numerics": { "bubble": { "relative_tolerance": 1e-08 } },
  "outputs": { "samples_per_period": 40 }
}
)"},
      {"single-bubble-keller-miksis",
       "the same bubble at 0.5 MPa, where Rayleigh-Plesset collapses beyond its range: "
       "Keller-Miksis (compressible liquid)",
       R"({
  "name": "single-bubble-keller-miksis",
  "description": "R0 = 10 um in liquid Al driven at 17.7 kHz and 0.5 MPa: inertial collapses with |dR/dt| near the sound speed, so the compressible Keller-Miksis model.",
  "end_time_s": 2.825e-4,
  "bubbles": { "equilibrium_radius_m": 1e-05 },
  "drive": {
    "harmonic": { "amplitude_pa": 500000, "frequency_hz": 17700 }
  },
  "effects": { "bubbles": "keller_miksis", "acoustic": "off" },
  "outputs": { "samples_per_period": 400 }
}
)"},
      {"pulse",
       "the paper's Fig. 6: one 55-particle cluster (gamma 0.2 J/m2) under a 100 m/s velocity pulse",
       R"({
  "name": "pulse",
  "description": "One densely packed 55-particle cluster (FCC centre and four shells, R_p = 5 um, touching at the zero-load JKR overlap) under a radial velocity pulse of 100 m/s from its centre (the pulse model of the paper, R_b = 10 um): the cluster breaks up.",
  "end_time_s": 3e-06,
  "effects": {
    "bubbles": "off",
    "dem": "on",
    "normal_contact": "jkr",
    "tangential_contact": "thornton_yin",
    "fluid_forces": ["drag"]
  },
  "particles": {
    "radius_m": 5e-06,
    "youngs_modulus_pa": 4.5e11,
    "poisson_ratio": 0.185,
    "density_kg_m3": 2600,
    "friction_coefficient": 0.3,
    "surface_energy_j_m2": 0.2
  },
  "clusters": { "packing": "fcc", "particle_count": 55 },
  "pulse": { "constant_velocity_m_s": 100, "bubble_radius_m": 1e-05 },
  "numerics": { "dem": { "time_step_fraction": 0.1 } },
  "outputs": { "snapshot_times_s": [0, 1e-06, 2e-06, 3e-06] }
}
)"},
      {"impact",
       "two particles head on at 1 m/s each (JKR, gamma 0.2 J/m2): a contact-law experiment",
       R"({
  "name": "impact",
  "description": "Two 5 um particles approach head on at 1 m/s each and collide under JKR adhesion with Thornton-Yin friction; no fluid. Snapshots every 20 ns show approach, contact and rebound (or capture).",
  "end_time_s": 2e-07,
  "effects": { "bubbles": "off", "dem": "on", "normal_contact": "jkr", "tangential_contact": "thornton_yin" },
  "particles": {
    "surface_energy_j_m2": 0.2,
    "explicit_particles": [
      { "position_m": { "x": -5.05e-06 }, "velocity_m_s": { "x": 1 } },
      { "position_m": { "x": 5.05e-06 }, "velocity_m_s": { "x": -1 } }
    ]
  },
  "outputs": {
    "dem_sample_interval_s": 1e-09,
    "snapshot_times_s": [0, 2e-08, 4e-08, 6e-08, 8e-08, 1e-07, 1.2e-07, 1.4e-07, 1.6e-07, 1.8e-07, 2e-07]
  }
}
)"},
      {"cluster-grid",
       "the paper's 54 clusters (6 rows x 9 columns) each under the same prescribed 50 m/s pulse",
       R"({
  "name": "cluster-grid",
  "description": "54 clusters of 55 particles on the paper's grid (rows 1 cm apart from y = -3 cm, columns 0.5 cm apart from the axis), each under the same prescribed pulse of 50 m/s from its own centre. The clusters cannot touch one another, so they run in parallel.",
  "end_time_s": 3e-06,
  "effects": {
    "bubbles": "off",
    "dem": "on",
    "normal_contact": "jkr",
    "tangential_contact": "thornton_yin",
    "fluid_forces": ["drag"]
  },
  "particles": { "surface_energy_j_m2": 0.2 },
  "clusters": {
    "packing": "fcc",
    "particle_count": 55,
    "grid": {
      "rows": 6, "columns": 9,
      "first_column_x_m": 0, "first_row_y_m": -0.03,
      "column_spacing_m": 0.005, "row_spacing_m": 0.01
    }
  },
  "pulse": { "constant_velocity_m_s": 50, "bubble_radius_m": 1e-05 },
  "outputs": { "snapshot_times_s": [0, 3e-06] }
}
)"},
      {"crucible",
       "the paper's crucible and sonotrode at 17.7 kHz with a hydrogen bubble in every cell (order 6, leapfrog)",
       R"({
  "name": "crucible",
  "description": "Liquid Al in the paper's crucible (12 cm diameter, 17.5 cm of melt), a 20 mm sonotrode tip immersed 2 cm, 17.7 kHz at 5 um amplitude, bubbles of R0 = 10 um at 1e9 per m3 in every cell (Rayleigh-Plesset, fed back as the volume source). Probes at the axis under the tip (probe_0001) and at cluster 23's position (probe_0002).",
  "end_time_s": 2.5e-04,
  "crucible": { "radius_m": 0.06, "liquid_height_m": 0.175 },
  "sonotrode": { "tip_radius_m": 0.01, "immersion_depth_m": 0.02, "frequency_hz": 17700, "amplitude_m": 5e-06 },
  "bubbles": { "equilibrium_radius_m": 1e-05, "number_density_per_m3": 1e9 },
  "effects": { "acoustic": "linear", "bubbles": "rayleigh_plesset" },
  "numerics": { "acoustic": { "grid_spacing_m": 0.001, "spatial_order": 6, "time_scheme": "leapfrog", "courant_fraction": 0.5 } },
  "outputs": {
    "probes": [
      { "r_m": 0.0005, "z_m": -0.03 },
      { "r_m": 0.02, "z_m": -0.05 }
    ],
    "probe_samples_per_period": 40,
    "field_snapshot_times_s": [1.24e-04, 1.45e-04, 2.5e-04]
  }
}
)"},
      {"crucible-linear",
       "the paper's crucible and sonotrode without bubbles: the linear standing-wave field",
       R"({
  "name": "crucible-linear",
  "description": "The crucible scene without bubbles: the sound field of the sonotrode in the closed crucible (rigid wall and bottom, free surface).",
  "end_time_s": 2.5e-04,
  "crucible": { "radius_m": 0.06, "liquid_height_m": 0.175 },
  "sonotrode": { "tip_radius_m": 0.01, "immersion_depth_m": 0.02, "frequency_hz": 17700, "amplitude_m": 5e-06 },
  "effects": { "acoustic": "linear", "bubbles": "off" },
  "numerics": { "acoustic": { "grid_spacing_m": 0.001, "spatial_order": 6, "time_scheme": "leapfrog", "courant_fraction": 0.5 } },
  "outputs": {
    "probes": [
      { "r_m": 0.0005, "z_m": -0.03 },
      { "r_m": 0.02, "z_m": -0.05 }
    ],
    "field_snapshot_times_s": [1.24e-04, 1.45e-04, 2.5e-04]
  }
}
)"},
      {"paper",
       "the paper's coupled scene: crucible, sonotrode, bubbles, and 54 clusters (6 x 9) driven by the dR/dt under "
       "each (gamma 0.2; set particles.surface_energy_j_m2 to 2.0 for the paper's other case)",
       R"({
  "name": "paper",
  "description": "Manoylov et al. 2017: liquid Al in the 12 cm x 17.5 cm crucible, a 20 mm sonotrode tip 2 cm deep at 17.7 kHz and 5 um, hydrogen bubbles of 10 um at 1e9 per m3, and 54 clusters of 55 particles (R_p = 5 um, gamma = 0.2 J/m2) in 6 rows x 9 columns from 1 cm below the tip; each cluster's pulse is the dR/dt of the bubble cell at its centre, and the particles feel the fluid forces of the paper's Table III (drag, buoyancy, pressure gradient, Saffman and Magnus lift). The sound runs from 0; the clusters are released at 0.12 ms, the start of the window the paper shows (its Fig. 8 and Table VI: 0.12 to 0.25 ms). The DEM steps at 0.1 of the Rayleigh time, where a JKR capture speed is within about 1% (README, What accuracy costs).",
  "end_time_s": 2.5e-04,
  "crucible": { "radius_m": 0.06, "liquid_height_m": 0.175 },
  "sonotrode": { "tip_radius_m": 0.01, "immersion_depth_m": 0.02, "frequency_hz": 17700, "amplitude_m": 5e-06 },
  "bubbles": { "equilibrium_radius_m": 1e-05, "number_density_per_m3": 1e9 },
  "effects": {
    "acoustic": "linear",
    "bubbles": "rayleigh_plesset",
    "dem": "on",
    "normal_contact": "jkr",
    "tangential_contact": "thornton_yin",
    "fluid_forces": ["drag", "buoyancy", "pressure_gradient", "saffman", "magnus"]
  },
  "particles": { "radius_m": 5e-06, "surface_energy_j_m2": 0.2, "release_time_s": 1.2e-04 },
  "clusters": {
    "packing": "fcc",
    "particle_count": 55,
    "grid": {
      "rows": 6, "columns": 9,
      "first_column_x_m": 0, "first_row_y_m": -0.03,
      "column_spacing_m": 0.005, "row_spacing_m": 0.01
    }
  },
  "numerics": {
    "acoustic": { "grid_spacing_m": 0.001, "spatial_order": 6, "time_scheme": "leapfrog" },
    "dem": { "time_step_fraction": 0.1 }
  },
  "outputs": {
    "snapshot_times_s": [1.24e-04, 1.45e-04],
    "field_snapshot_times_s": [1.24e-04, 1.45e-04]
  }
}
)"},
  };
  const auto paper = std::find_if(scenes.begin(), scenes.end(), [](const ExampleScene& e) { return e.name == "paper"; });
  scenes.push_back(paper_plus(*paper));
  return scenes;
}

}  // namespace

const std::vector<ExampleScene>& example_scenes() {
  static const std::vector<ExampleScene> scenes = make_example_scenes();
  return scenes;
}

std::optional<ExampleScene> find_example_scene(const std::string& name) {
  for (const auto& s : example_scenes()) {
    if (s.name == name) return s;
  }
  return std::nullopt;
}

}  // namespace sonodem::io
