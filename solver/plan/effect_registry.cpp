#include "plan/effect_registry.hpp"

#include <fmt/format.h>

#include <stdexcept>

#include "bubble/bubble_models.hpp"
#include "dem/fluid/fluid_forces.hpp"
#include "plan/effect_plan.hpp"

namespace sonodem {

// The built-in normal laws' kernel entries (dem_stage/builtin_normal_laws.cpp,
// where each law's system loop is instantiated). Declared here, next to the
// rows that use them: a new law adds its declaration and its row.
namespace dem {
const NormalLawEntry& hertz_normal_law();
const NormalLawEntry& jkr_normal_law();
const NormalLawEntry& dmt_normal_law();
}  // namespace dem

namespace {

constexpr int value_of(BubbleModel m) { return static_cast<int>(m); }
constexpr int value_of(AcousticModel m) { return static_cast<int>(m); }
constexpr int value_of(dem::TangentialLaw t) { return static_cast<int>(t); }
constexpr int value_of(dem::FluidForce f) { return static_cast<int>(f); }

using S = EffectSlot;
namespace n = needs;
namespace r = reads;

// Designated initializers: a row names what it sets, the rest keeps the
// defaults of EffectModel.
std::deque<EffectModel> builtin_models() {
  const std::string_view wave_limit = "the scheme's stability limit (numerics.acoustic.courant_fraction of it)";
  return {
      {.slot = S::kBubbles, .keyword = "off", .description = "no bubble dynamics"},
      {.slot = S::kBubbles,
       .keyword = "rayleigh_plesset",
       .description = "incompressible liquid; valid while |dR/dt|/c < 0.1",
       .value = value_of(BubbleModel::kRayleighPlesset),
       .needs = n::kPressure,
       .reads = r::kPressure,
       .valid_wall_mach = validity_mach_limit(BubbleModel::kRayleighPlesset)},
      {.slot = S::kBubbles,
       .keyword = "keller_miksis",
       .description = "compressible liquid to first order in dR/dt/c; valid to about 0.3",
       .value = value_of(BubbleModel::kKellerMiksis),
       .needs = n::kPressure,
       .reads = r::kPressure,
       .valid_wall_mach = validity_mach_limit(BubbleModel::kKellerMiksis)},

      {.slot = S::kAcoustic,
       .keyword = "off",
       .description = "no wave solver: a single bubble sees scene.drive",
       .value = value_of(AcousticModel::kOff)},
      {.slot = S::kAcoustic,
       .keyword = "linear",
       .description = "the wave equations of the crucible, high-order staggered finite differences",
       .value = value_of(AcousticModel::kLinear),
       .time_step_limit = wave_limit},
      {.slot = S::kAcoustic,
       .keyword = "nonlinear",
       .description = "the same with the convective terms v.grad(p) and (v.grad)v",
       .value = value_of(AcousticModel::kNonlinear),
       .time_step_limit = wave_limit},

      {.slot = S::kDem, .keyword = "off", .description = "no particles", .value = 0},
      {.slot = S::kDem,
       .keyword = "on",
       .description = "DEM of the scene's clusters and particles",
       .value = 1,
       .needs = n::kParticles,
       .time_step_limit = "numerics.dem.time_step_fraction of the Rayleigh time"},

      {.slot = S::kNormalContact, .keyword = "auto", .description = "JKR or DMT by the Tabor parameter (paper eq. 9)"},
      {.slot = S::kNormalContact,
       .keyword = "hertz",
       .description = dem::hertz_normal_law().description,
       .normal_law = &dem::hertz_normal_law()},
      {.slot = S::kNormalContact,
       .keyword = "jkr",
       .description = dem::jkr_normal_law().description,
       .normal_law = &dem::jkr_normal_law()},
      {.slot = S::kNormalContact,
       .keyword = "dmt",
       .description = dem::dmt_normal_law().description,
       .normal_law = &dem::dmt_normal_law()},

      {.slot = S::kTangentialContact,
       .keyword = "none",
       .description = "frictionless",
       .value = value_of(dem::TangentialLaw::kNone)},
      {.slot = S::kTangentialContact,
       .keyword = "thornton_yin",
       .description = "Mindlin-Deresiewicz partial slip with load history",
       .value = value_of(dem::TangentialLaw::kThorntonYin)},

      // Every fluid force reads the fluid of a pulse (buoyancy included:
      // a scene that lists forces without a pulse is refused, as before
      // the registry).
      {.slot = S::kFluidForces,
       .keyword = "drag",
       .description = "Di Felice drag",
       .value = value_of(dem::FluidForce::kDrag),
       .needs = n::kFlow,
       .reads = r::kFluidVelocity},
      {.slot = S::kFluidForces,
       .keyword = "buoyancy",
       .description = "gravity and buoyancy",
       .value = value_of(dem::FluidForce::kBuoyancy),
       .needs = n::kFlow},
      {.slot = S::kFluidForces,
       .keyword = "pressure_gradient",
       .description = "the fluid's acceleration (Maxey-Riley)",
       .value = value_of(dem::FluidForce::kPressureGradient),
       .needs = n::kFlow,
       .reads = r::kFluidAcceleration},
      {.slot = S::kFluidForces,
       .keyword = "saffman",
       .description = "Saffman shear lift",
       .value = value_of(dem::FluidForce::kSaffman),
       .needs = n::kFlow,
       .reads = r::kFluidVelocity | r::kVorticity},
      {.slot = S::kFluidForces,
       .keyword = "magnus",
       .description = "Rubinow-Keller rotation lift and rotational drag torque",
       .value = value_of(dem::FluidForce::kMagnus),
       .needs = n::kFlow,
       .reads = r::kFluidVelocity | r::kVorticity},
      {.slot = S::kFluidForces,
       .keyword = "added_mass",
       .description = "added mass of a sphere, C_A = 1/2 (not in the paper): C_A rho_f V Dv/Dt, and m + C_A rho_f V "
                      "as the translational mass",
       .value = value_of(dem::FluidForce::kAddedMass),
       .needs = n::kFlow,
       .reads = r::kFluidAcceleration},
      {.slot = S::kFluidForces,
       .keyword = "acoustic_flow",
       .description = "the sound's velocity at each cluster centre, added to the pulse's flow",
       .value = value_of(dem::FluidForce::kAcousticFlow),
       .needs = n::kFlow | n::kCoupledScene | n::kCarrierForce,
       .reads = r::kAcousticVelocity},
  };
}

}  // namespace

std::string_view slot_name(EffectSlot slot) {
  switch (slot) {
    case S::kBubbles: return "bubbles";
    case S::kAcoustic: return "acoustic";
    case S::kDem: return "dem";
    case S::kNormalContact: return "normal_contact";
    case S::kTangentialContact: return "tangential_contact";
    case S::kFluidForces: return "fluid_forces";
  }
  return "?";
}

EffectRegistry::EffectRegistry() : models_(builtin_models()) {}

EffectRegistry& EffectRegistry::instance() {
  static EffectRegistry registry;
  return registry;
}

std::vector<const EffectModel*> EffectRegistry::slot(EffectSlot slot) const {
  std::lock_guard lock(mutex_);
  std::vector<const EffectModel*> out;
  for (const auto& m : models_)
    if (m.slot == slot) out.push_back(&m);
  return out;
}

const EffectModel* EffectRegistry::find(EffectSlot slot, std::string_view keyword) const {
  std::lock_guard lock(mutex_);
  for (const auto& m : models_)
    if (m.slot == slot && m.keyword == keyword) return &m;
  return nullptr;
}

std::vector<std::string_view> EffectRegistry::keywords(EffectSlot slot) const {
  std::vector<std::string_view> out;
  for (const EffectModel* m : this->slot(slot)) out.push_back(m->keyword);
  return out;
}

void EffectRegistry::add(const EffectModel& model) {
  if (model.slot == EffectSlot::kNormalContact &&
      (model.normal_law == nullptr || model.normal_law->run_system == nullptr ||
       model.normal_law->interaction_overlap_m == nullptr || model.normal_law->rest_overlap_m == nullptr)) {
    throw std::invalid_argument(fmt::format(
        "effect registry: normal contact law '{}' needs its kernel entry (dem_stage/normal_law_entry_for.hpp)",
        model.keyword));
  }
  if (model.slot != EffectSlot::kNormalContact) {
    // The other slots' kernels are chosen by enum in their stages: a row
    // without one would be accepted by validation and then run nothing.
    throw std::invalid_argument(fmt::format(
        "effect registry: effects.{} models are built into their stage; only normal contact laws can be added "
        "at run time",
        slot_name(model.slot)));
  }
  // The check and the insert under one lock: two threads adding the same
  // keyword cannot both get in.
  std::lock_guard lock(mutex_);
  for (const auto& m : models_) {
    if (m.slot == model.slot && m.keyword == model.keyword) {
      throw std::invalid_argument(
          fmt::format("effect registry: effects.{} already has a model '{}'", slot_name(model.slot), model.keyword));
    }
  }
  models_.push_back(model);
}

}  // namespace sonodem
