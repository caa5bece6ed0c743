// The wave solver's settings for a scene: the grid, the scheme, the medium,
// the sonotrode and the time step (a fraction of the scheme's stability
// limit unless the scene fixes it). Validation and the cost estimate read
// the same settings the acoustic stage is built with.
#pragma once

#include "acoustic/acoustic_settings.hpp"
#include "plan/effect_plan.hpp"
#include "scene/scene.hpp"

namespace sonodem {

acoustic::AcousticSettings acoustic_settings_for(const Scene& scene, const EffectPlan& plan);
// The same, planning the scene's effects first.
acoustic::AcousticSettings acoustic_settings_for(const Scene& scene);

}  // namespace sonodem
