#include "plan/effect_plan.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <numbers>
#include <stdexcept>

#include "dem/contact/pair_properties.hpp"
#include "plan/effect_registry.hpp"

namespace sonodem {
namespace {

const std::string& chosen_keyword(const Effects& e, EffectSlot slot) {
  switch (slot) {
    case EffectSlot::kBubbles: return e.bubbles;
    case EffectSlot::kAcoustic: return e.acoustic;
    case EffectSlot::kDem: return e.dem;
    case EffectSlot::kNormalContact: return e.normal_contact;
    case EffectSlot::kTangentialContact: return e.tangential_contact;
    case EffectSlot::kFluidForces: break;
  }
  throw std::logic_error("effects.fluid_forces is a list");
}

// The registry row a slot's keyword names; an unknown keyword is recorded.
const EffectModel* resolve(const Scene& scene, EffectSlot slot, FieldViolations& out) {
  const auto& registry = EffectRegistry::instance();
  const std::string& keyword = chosen_keyword(scene.effects, slot);
  const EffectModel* model = registry.find(slot, keyword);
  if (model == nullptr) {
    out.push_back({fmt::format("effects.{}", slot_name(slot)), keyword,
                   fmt::format("one of [{}]", fmt::join(registry.keywords(slot), ", ")), "unknown model keyword"});
  }
  return model;
}

bool is(const EffectModel* m, std::string_view keyword) { return m != nullptr && m->keyword == keyword; }

}  // namespace

std::string resolved_normal_contact(const Scene& scene) {
  if (scene.effects.normal_contact != "auto") return scene.effects.normal_contact;
  const dem::Material m = dem_material(scene);
  const double r = scene.particles.radius_m;
  const double mass = m.density_kg_m3 * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  // The plan is made before the particle fields are range-checked (check_dem
  // in validation.cpp names them), so a radius, density or modulus that
  // make_pair_properties refuses leaves "auto" unresolved here instead of
  // throwing out of validation (found by tests/fuzz/fuzz_scene.cpp: the
  // server answered such a scene INTERNAL, naming no field).
  dem::PairProperties pair;
  try {
    pair = dem::make_pair_properties(r, r, mass, mass, m, m);
  } catch (const std::invalid_argument&) {
    return "auto";
  }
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

EffectPlan plan_effects(const Scene& scene, FieldViolations* violations) {
  FieldViolations local;
  FieldViolations& out = violations != nullptr ? *violations : local;
  const std::size_t first_new = out.size();
  const auto& registry = EffectRegistry::instance();
  EffectPlan plan;

  const EffectModel* bubbles = resolve(scene, EffectSlot::kBubbles, out);
  const EffectModel* acoustic = resolve(scene, EffectSlot::kAcoustic, out);
  const EffectModel* dem_model = resolve(scene, EffectSlot::kDem, out);
  const EffectModel* normal = resolve(scene, EffectSlot::kNormalContact, out);
  const EffectModel* tangential = resolve(scene, EffectSlot::kTangentialContact, out);

  // Fluid forces: a list of effects, each named once.
  std::vector<const EffectModel*> forces;
  unsigned force_needs = 0;
  const auto& listed = scene.effects.fluid_forces;
  for (std::size_t i = 0; i < listed.size(); ++i) {
    const EffectModel* f = registry.find(EffectSlot::kFluidForces, listed[i]);
    if (f == nullptr) {
      out.push_back({fmt::format("effects.fluid_forces[{}]", i), listed[i],
                     fmt::format("one of [{}]", fmt::join(registry.keywords(EffectSlot::kFluidForces), ", ")),
                     "unknown fluid force"});
    } else if (std::find(listed.begin(), listed.begin() + static_cast<long>(i), listed[i]) !=
               listed.begin() + static_cast<long>(i)) {
      out.push_back({fmt::format("effects.fluid_forces[{}]", i), listed[i], "each force once", "listed twice"});
    } else {
      forces.push_back(f);
      force_needs |= f->needs;
      plan.fluid_forces.add(static_cast<dem::FluidForce>(f->value));
    }
  }

  const bool bubbles_on = bubbles != nullptr && !is(bubbles, "off");
  const bool acoustic_on = acoustic != nullptr && !is(acoustic, "off");
  const bool dem_on = is(dem_model, "on");
  if (bubbles_on) {
    plan.bubble_model = static_cast<BubbleModel>(bubbles->value);
    plan.bubble_valid_wall_mach = bubbles->valid_wall_mach;
  }
  if (acoustic != nullptr) plan.acoustic = static_cast<AcousticModel>(acoustic->value);
  plan.acoustic_stage = acoustic_on;
  plan.single_bubble = bubbles_on && !acoustic_on && acoustic != nullptr;
  // With the wave solver, bubbles exist only where the scene seeds them.
  plan.bubble_field = bubbles_on && acoustic_on && scene.bubbles.number_density_per_m3 > 0;
  plan.dem = dem_on;
  plan.coupled = acoustic_on && dem_on && scene.clusters.present;
  if (tangential != nullptr) plan.tangential = static_cast<dem::TangentialLaw>(tangential->value);
  if (dem_on && normal != nullptr) {
    const EffectModel* law =
        is(normal, "auto") ? registry.find(EffectSlot::kNormalContact, resolved_normal_contact(scene)) : normal;
    plan.normal_law = law != nullptr ? law->normal_law : nullptr;
  }
  if (dem_on && !forces.empty()) {
    plan.pulse = plan.coupled                                       ? PulseSource::kAcousticTrace
                 : scene.pulse.signal == Pulse::Signal::kTable    ? PulseSource::kTable
                 : scene.pulse.signal == Pulse::Signal::kConstant ? PulseSource::kConstant
                                                                   : PulseSource::kNone;
  }

  // A scene must ask for something to compute.
  if (is(bubbles, "off") && is(acoustic, "off") && is(dem_model, "off")) {
    out.push_back({"effects", "bubbles=off, acoustic=off, dem=off", "at least one stage on",
                   "the scene asks for no stage, so there is nothing to simulate"});
  }
  // What the chosen models need (the rows' `needs` bits).
  if (dem_on) {
    if ((dem_model->needs & needs::kParticles) && !scene.clusters.present &&
        scene.particles.explicit_particles.empty()) {
      out.push_back({"effects.dem", "on", "clusters or particles.explicit_particles",
                     "the DEM needs particles: give clusters or explicit particles"});
    }
    if (plan.coupled && scene.pulse.signal != Pulse::Signal::kNone) {
      // One source of truth for the pulse: with the acoustic stage on, each
      // cluster's pulse is the dR/dt trace at its centre.
      out.push_back({"pulse", scene.pulse.signal == Pulse::Signal::kTable ? "table" : "constant_velocity_m_s",
                     "(none) with effects.acoustic on",
                     "the acoustic stage gives each cluster its pulse; remove pulse, or set effects.acoustic to "
                     "off to prescribe it"});
    }
    // Fluid forces read the pulse: without one they would silently act on
    // a fluid at rest.
    if ((force_needs & needs::kFlow) && !plan.coupled && scene.pulse.signal == Pulse::Signal::kNone) {
      out.push_back({"pulse", "(none)", "pulse.constant_velocity_m_s or pulse.table",
                     "effects.fluid_forces need the fluid velocity of a pulse"});
    }
    for (const EffectModel* f : forces) {
      if ((f->needs & needs::kCoupledScene) && !plan.coupled) {
        out.push_back({"effects.fluid_forces", std::string(f->keyword), "with effects.acoustic on and clusters",
                       "the acoustic flow comes from the acoustic stage at each cluster's centre"});
      } else if ((f->needs & needs::kCarrierForce) && !plan.fluid_forces.has(dem::FluidForce::kDrag) &&
                 !plan.fluid_forces.has(dem::FluidForce::kPressureGradient) &&
                 !plan.fluid_forces.has(dem::FluidForce::kAddedMass)) {
        // added_mass reads the fluid's acceleration too, so it carries the
        // sound's as the pressure-gradient force does.
        out.push_back({"effects.fluid_forces", std::string(f->keyword), "with drag, pressure_gradient or added_mass",
                       "acoustic_flow adds the sound's velocity to the fluid the drag, pressure-gradient and "
                       "added-mass forces see; alone it acts on nothing"});
      }
    }
    if (plan.coupled && (!bubbles_on || !(scene.bubbles.number_density_per_m3 > 0))) {
      out.push_back({"effects.bubbles", scene.effects.bubbles, "rayleigh_plesset or keller_miksis, with "
                     "bubbles.number_density_per_m3 > 0",
                     "the coupled scene's pulses are the bubbles' dR/dt: without bubbles nothing drives the "
                     "clusters"});
    }
  }
  // The bubble stage needs a pressure: the wave solver or a prescribed
  // drive. With the wave solver off, a missing drive would silently leave
  // the bubble at rest; refuse it with the reason instead.
  if (bubbles_on && (bubbles->needs & needs::kPressure) && is(acoustic, "off") &&
      scene.drive.waveform == PressureDrive::Waveform::kNone) {
    out.push_back({"drive", "(none)", "drive.harmonic or drive.table",
                   "effects.bubbles needs a pressure: with effects.acoustic = off the scene "
                   "must prescribe one in drive (or set effects.bubbles to off)"});
  }

  // What runs, in the order the stages run.
  auto& e = plan.effects;
  if (plan.acoustic_stage) {
    e.push_back("acoustic=" + scene.effects.acoustic);
    e.push_back(fmt::format("acoustic_scheme={}_order{}", scene.numerics.acoustic.time_scheme,
                            scene.numerics.acoustic.spatial_order));
    if (scene.sonotrode.tip_radius_m > 0 && scene.sonotrode.amplitude_m > 0) e.emplace_back("sonotrode=vibrating_tip");
  }
  if (plan.runs_bubbles()) e.push_back((plan.acoustic_stage ? "bubble_field=" : "bubbles=") + scene.effects.bubbles);
  if (plan.single_bubble) {
    switch (scene.drive.waveform) {
      case PressureDrive::Waveform::kHarmonic: e.emplace_back("drive=harmonic"); break;
      case PressureDrive::Waveform::kTable: e.emplace_back("drive=table"); break;
      case PressureDrive::Waveform::kNone: break;
    }
  }
  if (plan.dem) {
    e.emplace_back("dem=on");
    e.push_back("normal_contact=" + (plan.normal_law != nullptr ? std::string(plan.normal_law->keyword)
                                                                : resolved_normal_contact(scene)));
    e.push_back("tangential_contact=" + scene.effects.tangential_contact);
    for (const auto& f : scene.effects.fluid_forces) e.push_back("fluid_force=" + f);
    if (!scene.effects.fluid_forces.empty()) {
      e.emplace_back(plan.coupled                                  ? "pulse=acoustic_trace"
                     : scene.pulse.signal == Pulse::Signal::kTable ? "pulse=table"
                                                                   : "pulse=constant");
    }
  }

  if (violations == nullptr && out.size() > first_new) {
    const FieldViolation& v = out[first_new];
    throw std::invalid_argument(
        fmt::format("invalid effects: {} = {} (valid: {}): {}", v.field, v.value, v.valid_range, v.description));
  }
  return plan;
}

EffectPlan plan_effects_as_resolved(const Scene& scene) {
  FieldViolations ignored;
  return plan_effects(scene, &ignored);
}

}  // namespace sonodem
