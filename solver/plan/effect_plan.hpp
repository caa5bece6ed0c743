// A scene resolved against the effect registry: which stages run and with
// which models, as enums, bits and kernel entries. Validation, the cost
// estimate, the expected errors, the stages and the result's
// /parameters/effects all read this one plan; no keyword is compared past
// plan_effects().
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "bubble/bubble_models.hpp"
#include "dem/contact/normal_law_entry.hpp"
#include "dem/fluid/fluid_forces.hpp"
#include "scene/field_violation.hpp"
#include "scene/scene.hpp"

namespace sonodem {

enum class AcousticModel { kOff, kLinear, kNonlinear };

// Where the DEM's fluid comes from.
enum class PulseSource { kNone, kConstant, kTable, kAcousticTrace };

struct EffectPlan {
  // The stages; each is built only when set.
  bool single_bubble = false;   // one bubble under scene.drive (no wave solver)
  bool acoustic_stage = false;  // the wave solver of the crucible
  bool bubble_field = false;    // with it, a bubble in every seeded cell
  bool dem = false;
  // The coupled scene, one way: the wave solver and the DEM of clusters;
  // each cluster's pulse is the dR/dt of the bubble cell under its centre.
  bool coupled = false;

  AcousticModel acoustic = AcousticModel::kOff;
  // The bubble model the scene chose (set even where no bubble runs, e.g.
  // a crucible seeded with none, so its numerics are still checked).
  std::optional<BubbleModel> bubble_model;
  double bubble_valid_wall_mach = 0;
  const dem::NormalLawEntry* normal_law = nullptr;  // "auto" resolved; set when dem
  dem::TangentialLaw tangential = dem::TangentialLaw::kThorntonYin;
  dem::FluidForceSet fluid_forces;
  PulseSource pulse = PulseSource::kNone;

  // What runs, "slot=model" (and the drive, the scheme, the pulse), as
  // stored in /parameters/effects and returned in the run report.
  std::vector<std::string> effects;

  bool runs_bubbles() const { return single_bubble || bubble_field; }
};

// Resolves the scene's effect keywords. Unknown keywords, and models whose
// needs the scene does not meet, go to `violations` (each naming the field,
// the value and what is valid); the plan is then incomplete and must not be
// run. With violations == nullptr, the first one throws
// std::invalid_argument instead.
EffectPlan plan_effects(const Scene& scene, FieldViolations* violations = nullptr);

// The plan as far as the scene resolves, its violations ignored: for what
// reads a scene validated elsewhere (the cost estimate, the expected
// errors, the defaults), and for a stage built alone (a test, the accuracy
// study) from a scene that validation would refuse as a whole (a free
// bubble with no drive); such a stage checks what it needs itself.
EffectPlan plan_effects_as_resolved(const Scene& scene);

// The normal contact law's keyword that runs: the scene's choice, with
// "auto" resolved by the Tabor parameter of its particles (paper eq. 9);
// "auto" itself while the particles' fields are invalid (validation
// reports those fields).
std::string resolved_normal_contact(const Scene& scene);
dem::Material dem_material(const Scene& scene);

}  // namespace sonodem
