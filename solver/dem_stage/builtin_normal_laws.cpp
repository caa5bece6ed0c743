// The registry entries of the normal laws in dem/contact/contact_laws.hpp.
// Each instantiates the DEM system loop for its law here, once.
#include "dem_stage/normal_law_entry_for.hpp"

namespace sonodem::dem {

const NormalLawEntry& hertz_normal_law() {
  static const NormalLawEntry entry = normal_law_entry_for<HertzNormal>("elastic, no adhesion");
  return entry;
}

const NormalLawEntry& jkr_normal_law() {
  static const NormalLawEntry entry =
      normal_law_entry_for<JkrNormal>("adhesive, Thornton-Yin displacement-controlled branch");
  return entry;
}

const NormalLawEntry& dmt_normal_law() {
  static const NormalLawEntry entry = normal_law_entry_for<DmtNormal>("adhesive, Derjaguin-Muller-Toporov");
  return entry;
}

}  // namespace sonodem::dem
