#include "plan/acoustic_settings_for.hpp"

#include <algorithm>
#include <cmath>

#include "acoustic/stability.hpp"

namespace sonodem {
namespace {

int cells_for(double length_m, double spacing_m) {
  return std::max(1, static_cast<int>(std::lround(length_m / spacing_m)));
}

}  // namespace

acoustic::AcousticSettings acoustic_settings_for(const Scene& s, const EffectPlan& plan) {
  acoustic::AcousticSettings a;
  a.geometry = acoustic::Geometry::axisymmetric;
  a.radius_m = s.crucible.radius_m;
  a.height_m = s.crucible.liquid_height_m;
  a.radial_cells = cells_for(s.crucible.radius_m, s.numerics.acoustic.grid_spacing_m);
  a.axial_cells = cells_for(s.crucible.liquid_height_m, s.numerics.acoustic.grid_spacing_m);
  a.order = s.numerics.acoustic.spatial_order;
  a.time_scheme = acoustic::parse_time_scheme(s.numerics.acoustic.time_scheme);
  a.nonlinear = plan.acoustic == AcousticModel::kNonlinear;
  a.medium.density_kg_m3 = s.melt.density_kg_m3;
  a.medium.sound_speed_m_s = s.melt.sound_speed_m_s;
  a.sonotrode.tip_radius_m = s.sonotrode.tip_radius_m;
  a.sonotrode.immersion_depth_m = s.sonotrode.immersion_depth_m;
  a.sonotrode.amplitude_m = s.sonotrode.amplitude_m;
  a.sonotrode.frequency_hz = s.sonotrode.frequency_hz;
  const double limit = acoustic::max_stable_time_step_s(a);
  a.time_step_s = std::isnan(s.numerics.acoustic.time_step_s) ? s.numerics.acoustic.courant_fraction * limit
                                                               : s.numerics.acoustic.time_step_s;
  return a;
}

acoustic::AcousticSettings acoustic_settings_for(const Scene& s) {
  return acoustic_settings_for(s, plan_effects_as_resolved(s));
}

}  // namespace sonodem
