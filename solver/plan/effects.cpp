#include "plan/effects.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <stdexcept>

namespace sonodem {

const std::vector<EffectSlot>& effect_slots() {
  static const std::vector<EffectSlot> slots = {
      {"bubbles",
       {{"off", "no bubble dynamics"},
        {"rayleigh_plesset", "incompressible liquid; valid while |dR/dt|/c < 0.1"},
        {"keller_miksis", "compressible liquid to first order in dR/dt/c; valid to about 0.3"}}},
      {"acoustic",
       {{"off", "no wave solver: a single bubble sees scene.drive"},
        {"linear", "the wave equations of the crucible, high-order staggered finite differences"},
        {"nonlinear", "the same with the convective terms v.grad(p) and (v.grad)v"}}},
      {"dem", {{"off", "no particles"}, {"on", "DEM of the scene's clusters and particles"}}},
      {"normal_contact",
       {{"auto", "JKR or DMT by the Tabor parameter (paper eq. 9)"},
        {"hertz", "elastic, no adhesion"},
        {"jkr", "adhesive, Thornton-Yin displacement-controlled branch"},
        {"dmt", "adhesive, Derjaguin-Muller-Toporov"}}},
      {"tangential_contact",
       {{"none", "frictionless"}, {"thornton_yin", "Mindlin-Deresiewicz partial slip with load history"}}},
  };
  return slots;
}

const std::vector<std::string_view>& fluid_force_keywords() {
  static const std::vector<std::string_view> keywords = {"drag", "buoyancy", "pressure_gradient", "saffman",
                                                         "magnus", "acoustic_flow"};
  return keywords;
}

const std::string& chosen_model(const Effects& effects, std::string_view slot) {
  if (slot == "bubbles") return effects.bubbles;
  if (slot == "acoustic") return effects.acoustic;
  if (slot == "dem") return effects.dem;
  if (slot == "normal_contact") return effects.normal_contact;
  if (slot == "tangential_contact") return effects.tangential_contact;
  throw std::invalid_argument(fmt::format("unknown effect slot '{}'", slot));
}

std::vector<std::string> active_effects(const Scene& scene) {
  std::vector<std::string> out;
  const Effects& e = scene.effects;
  const bool acoustic = e.acoustic != "off";
  // With the wave solver, bubbles exist only where the scene seeds them.
  const bool bubble_stage = e.bubbles != "off" && (!acoustic || scene.bubbles.number_density_per_m3 > 0);
  if (acoustic) {
    out.push_back("acoustic=" + e.acoustic);
    out.push_back(fmt::format("acoustic_scheme={}_order{}", scene.numerics.acoustic.time_scheme,
                              scene.numerics.acoustic.spatial_order));
    if (scene.sonotrode.tip_radius_m > 0 && scene.sonotrode.amplitude_m > 0) out.emplace_back("sonotrode=vibrating_tip");
  }
  if (bubble_stage) out.push_back((acoustic ? "bubble_field=" : "bubbles=") + e.bubbles);
  if (bubble_stage && e.acoustic == "off") {
    switch (scene.drive.waveform) {
      case PressureDrive::Waveform::kHarmonic: out.emplace_back("drive=harmonic"); break;
      case PressureDrive::Waveform::kTable: out.emplace_back("drive=table"); break;
      case PressureDrive::Waveform::kNone: break;
    }
  }
  if (e.dem == "on") {
    out.emplace_back("dem=on");
    out.push_back("normal_contact=" + resolved_normal_contact(scene));
    out.push_back("tangential_contact=" + e.tangential_contact);
    for (const auto& f : e.fluid_forces) out.push_back("fluid_force=" + f);
    if (!e.fluid_forces.empty()) {
      if (acoustic && scene.clusters.present) out.emplace_back("pulse=acoustic_trace");
      else out.emplace_back(scene.pulse.signal == Pulse::Signal::kTable ? "pulse=table" : "pulse=constant");
    }
  }
  return out;
}

std::string resolved_normal_contact(const Scene& scene) {
  if (scene.effects.normal_contact != "auto") return scene.effects.normal_contact;
  const dem::Material m = dem_material(scene);
  const double r = scene.particles.radius_m;
  const double mass = m.density_kg_m3 * 4.0 / 3.0 * 3.14159265358979323846 * r * r * r;
  const dem::PairProperties pair = dem::make_pair_properties(r, r, mass, mass, m, m);
  return dem::tabor_parameter(pair) > 1.0 ? "jkr" : "dmt";
}

dem::Material dem_material(const Scene& scene) {
  dem::Material m;
  m.youngs_modulus_pa = scene.particles.youngs_modulus_pa;
  m.poisson_ratio = scene.particles.poisson_ratio;
  m.density_kg_m3 = scene.particles.density_kg_m3;
  m.surface_energy_j_m2 = scene.particles.surface_energy_j_m2;
  m.friction_coefficient = scene.particles.friction_coefficient;
  return m;
}

void check_effects(const Scene& scene, FieldViolations& out) {
  for (const auto& slot : effect_slots()) {
    const std::string& model = chosen_model(scene.effects, slot.name);
    bool known = false;
    std::vector<std::string_view> valid;
    for (const auto& m : slot.models) {
      valid.push_back(m.keyword);
      known = known || m.keyword == model;
    }
    if (!known) {
      out.push_back({fmt::format("effects.{}", slot.name), model,
                     fmt::format("one of [{}]", fmt::join(valid, ", ")),
                     "unknown model keyword"});
    }
  }
  // Fluid forces: a list of effects, each named once.
  const auto& valid_forces = fluid_force_keywords();
  for (std::size_t i = 0; i < scene.effects.fluid_forces.size(); ++i) {
    const auto& f = scene.effects.fluid_forces[i];
    if (std::find(valid_forces.begin(), valid_forces.end(), f) == valid_forces.end()) {
      out.push_back({fmt::format("effects.fluid_forces[{}]", i), f,
                     fmt::format("one of [{}]", fmt::join(valid_forces, ", ")), "unknown fluid force"});
    } else if (std::count(scene.effects.fluid_forces.begin(), scene.effects.fluid_forces.end(), f) > 1 &&
               std::find(scene.effects.fluid_forces.begin(), scene.effects.fluid_forces.end(), f) !=
                   scene.effects.fluid_forces.begin() + static_cast<long>(i)) {
      out.push_back({fmt::format("effects.fluid_forces[{}]", i), f, "each force once", "listed twice"});
    }
  }
  // A scene must ask for something to compute.
  if (scene.effects.bubbles == "off" && scene.effects.acoustic == "off" && scene.effects.dem == "off") {
    out.push_back({"effects", "bubbles=off, acoustic=off, dem=off", "at least one stage on",
                   "the scene asks for no stage, so there is nothing to simulate"});
  }
  if (scene.effects.dem == "on") {
    if (!scene.clusters.present && scene.particles.explicit_particles.empty()) {
      out.push_back({"effects.dem", "on", "clusters or particles.explicit_particles",
                     "the DEM needs particles: give clusters or explicit particles"});
    }
    const bool coupled = scene.effects.acoustic != "off" && scene.clusters.present;
    if (coupled && scene.pulse.signal != Pulse::Signal::kNone) {
      // One source of truth for the pulse: with the acoustic stage on, each
      // cluster's pulse is the dR/dt trace at its centre.
      out.push_back({"pulse", scene.pulse.signal == Pulse::Signal::kTable ? "table" : "constant_velocity_m_s",
                     "(none) with effects.acoustic on",
                     "the acoustic stage gives each cluster its pulse; remove pulse, or set effects.acoustic to "
                     "off to prescribe it"});
    }
    // Fluid forces read the pulse: without one they would silently act on
    // a fluid at rest.
    if (!coupled && !scene.effects.fluid_forces.empty() && scene.pulse.signal == Pulse::Signal::kNone) {
      out.push_back({"pulse", "(none)", "pulse.constant_velocity_m_s or pulse.table",
                     "effects.fluid_forces need the fluid velocity of a pulse"});
    }
    const auto& f = scene.effects.fluid_forces;
    if (std::find(f.begin(), f.end(), "acoustic_flow") != f.end()) {
      if (!coupled) {
        out.push_back({"effects.fluid_forces", "acoustic_flow", "with effects.acoustic on and clusters",
                       "the acoustic flow comes from the acoustic stage at each cluster's centre"});
      } else if (std::find(f.begin(), f.end(), "drag") == f.end() &&
                 std::find(f.begin(), f.end(), "pressure_gradient") == f.end()) {
        out.push_back({"effects.fluid_forces", "acoustic_flow", "with drag or pressure_gradient",
                       "acoustic_flow adds the sound's velocity to the fluid the drag and pressure-gradient "
                       "forces see; alone it acts on nothing"});
      }
    }
    if (coupled && (scene.effects.bubbles == "off" || !(scene.bubbles.number_density_per_m3 > 0))) {
      out.push_back({"effects.bubbles", scene.effects.bubbles, "rayleigh_plesset or keller_miksis, with "
                     "bubbles.number_density_per_m3 > 0",
                     "the coupled scene's pulses are the bubbles' dR/dt: without bubbles nothing drives the "
                     "clusters"});
    }
  }
  // The bubble stage needs a pressure: the wave solver or a prescribed
  // drive. With the wave solver off, a missing drive would silently leave
  // the bubble at rest; refuse it with the reason instead.
  if (scene.effects.bubbles != "off" && scene.effects.acoustic == "off" &&
      scene.drive.waveform == PressureDrive::Waveform::kNone) {
    out.push_back({"drive", "(none)", "drive.harmonic or drive.table",
                   "effects.bubbles needs a pressure: with effects.acoustic = off the scene "
                   "must prescribe one in drive (or set effects.bubbles to off)"});
  }
}

}  // namespace sonodem
