#include "dem/dem_system.hpp"

namespace sonodem::dem {

DemSystem::DemSystem(ParticleArrays particles, Material material, DemSettings settings, double range_extra_m)
    : particles_(std::move(particles)),
      material_(material),
      settings_(settings),
      neighbours_(range_extra_m, settings.skin_m),
      time_s_(settings.start_time_s) {}

PairProperties DemSystem::pair_properties(int i, int j) const {
  return make_pair_properties(particles_.radius_m[i], particles_.radius_m[j], particles_.mass_kg[i],
                              particles_.mass_kg[j], material_, material_);
}

std::vector<std::pair<int, int>> DemSystem::bonded_pairs() const {
  std::vector<std::pair<int, int>> out;
  for (const auto& pair : neighbours_.pairs()) {
    if (pair.history.bonded) out.emplace_back(pair.i, pair.j);
  }
  return out;
}

double DemSystem::kinetic_energy_j() const {
  double e = 0;
  for (std::size_t k = 0; k < particles_.size(); ++k) {
    e += 0.5 * particles_.mass_kg[k] * particles_.velocity_m_s[k].squaredNorm();
    e += 0.5 / particles_.inverse_inertia[k] * particles_.angular_velocity_rad_s[k].squaredNorm();
  }
  return e;
}

}  // namespace sonodem::dem
