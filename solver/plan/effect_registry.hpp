// The effect registry: one table of every model a scene can choose, by
// slot, in the manner of LAMMPS GRANULAR's sub-model table and OpenFOAM's
// run-time selection. A row says what the model is called, what it needs
// from the scene, what it reads and adds, and (for the slots whose kernels
// are selected at run time) its factory. plan_effects() (effect_plan.hpp)
// resolves a scene against this table once; nothing past that point
// compares a keyword.
//
// An explicit table rather than self-registering static objects, which the
// linker drops from static libraries. add() extends it at run time (a
// test-only law, a site's own model) before any scene is planned.
#pragma once

#include <deque>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "dem/contact/normal_law_entry.hpp"

namespace sonodem {

enum class EffectSlot { kBubbles, kAcoustic, kDem, kNormalContact, kTangentialContact, kFluidForces };

// The scene field of a slot: effects.<name>.
std::string_view slot_name(EffectSlot slot);

// What a model needs from the scene (validation refuses a scene that
// chooses it without), as bits.
namespace needs {
inline constexpr unsigned kParticles = 1u << 0;         // clusters or explicit particles
inline constexpr unsigned kPressure = 1u << 1;          // the wave solver, or a prescribed drive
inline constexpr unsigned kFlow = 1u << 2;              // a pulse (prescribed, or the acoustic trace)
inline constexpr unsigned kCoupledScene = 1u << 3;      // the acoustic stage and clusters
inline constexpr unsigned kCarrierForce = 1u << 4;      // drag, the pressure-gradient or the added-mass force
}  // namespace needs

// What a model reads from the fields of the run, as bits: a declaration
// for readers of the table and its tests (the stages are built from the
// plan, not from these bits).
namespace reads {
inline constexpr unsigned kPressure = 1u << 0;           // p at the bubble
inline constexpr unsigned kFluidVelocity = 1u << 1;      // the pulse's (and sound's) velocity
inline constexpr unsigned kFluidAcceleration = 1u << 2;  // its material derivative
inline constexpr unsigned kVorticity = 1u << 3;
inline constexpr unsigned kAcousticVelocity = 1u << 4;   // v at the cluster centre
}  // namespace reads

struct EffectModel {
  EffectSlot slot = EffectSlot::kBubbles;
  std::string_view keyword = {};
  std::string_view description = {};
  // The model's value in its slot's enum (BubbleModel, AcousticModel,
  // dem::TangentialLaw, dem::FluidForce); -1 for "off"/"none"/"auto".
  int value = -1;
  unsigned needs = 0;
  unsigned reads = 0;
  // Bubble models: |dR/dt| / c up to which the model is valid.
  double valid_wall_mach = 0;
  // Normal contact laws: the kernels (reach beyond
  // contact, rest overlap, the system loop).
  const dem::NormalLawEntry* normal_law = nullptr;
  // Where to stop a time step: a stage's own limit (e.g. the wave scheme's
  // stability limit) is checked by validation; documented here.
  std::string_view time_step_limit = {};
};

class EffectRegistry {
 public:
  // The built-in table plus what was added.
  static EffectRegistry& instance();

  // The models of one slot in table order ("off"/"none"/"auto" first
  // where the slot has one).
  std::vector<const EffectModel*> slot(EffectSlot slot) const;
  // nullptr when the slot has no model of that name.
  const EffectModel* find(EffectSlot slot, std::string_view keyword) const;
  // The keywords of a slot, for "one of [...]" messages.
  std::vector<std::string_view> keywords(EffectSlot slot) const;

  // Adds a model (its strings must outlive the registry: literals, or
  // statics). Throws std::invalid_argument if the slot has that keyword,
  // or if a normal contact law comes without its kernel entry.
  void add(const EffectModel& model);

 private:
  EffectRegistry();
  mutable std::mutex mutex_;
  std::deque<EffectModel> models_;  // a deque: rows do not move when one is added
};

}  // namespace sonodem
