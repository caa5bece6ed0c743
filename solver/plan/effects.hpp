// The effect registry: one explicit table of every effect slot, the models
// each slot accepts, and what a model needs from the scene. The scene names
// models by keyword; validation refuses an unknown keyword with the list of
// valid ones (as OpenFOAM does), and the run builds only the stages whose
// slot is not "off". An explicit table rather than self-registering static
// objects, which the linker drops from static libraries.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "dem/contact/pair_properties.hpp"
#include "scene/field_violation.hpp"
#include "scene/scene.hpp"

namespace sonodem {

struct EffectModel {
  std::string_view keyword;
  std::string_view description;
};

struct EffectSlot {
  std::string_view name;        // slot name, also the scene field effects.<name>
  std::vector<EffectModel> models;  // "off" first where the slot can be off
};

const std::vector<EffectSlot>& effect_slots();

// The keyword a scene chose for a slot (the Effects struct field).
const std::string& chosen_model(const Effects& effects, std::string_view slot);

// "slot=model" for every slot that is not off, plus the drive waveform
// ("drive=harmonic"): exactly what the run builds.
std::vector<std::string> active_effects(const Scene& scene);

// Unknown keywords, and models whose inputs the scene lacks.
void check_effects(const Scene& scene, FieldViolations& out);

// The valid entries of effects.fluid_forces.
const std::vector<std::string_view>& fluid_force_keywords();

// The normal contact law that runs: the scene's choice, with "auto"
// resolved by the Tabor parameter of the scene's particles.
std::string resolved_normal_contact(const Scene& scene);
dem::Material dem_material(const Scene& scene);

}  // namespace sonodem
