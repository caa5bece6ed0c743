// What the effect registry holds for a normal contact law: its keyword, the
// properties the rest of the run reads (as LAMMPS GRANULAR's sub-models
// declare theirs), and the one entry point that runs a DEM system with it.
// The entry point instantiates the whole pair loop for the law
// (dem_stage/normal_law_entry_for.hpp), so choosing a law costs one indirect
// call per system, never one per pair.
//
// A new normal law is one file (its kernel struct and its entry, made with
// normal_law_entry_for<Law>) plus one row in plan/effect_registry.cpp;
// tests/physics/test_effect_registry.cpp adds a test-only law at run time.
#pragma once

#include <string_view>

#include "dem/contact/pair_properties.hpp"

namespace sonodem::dem {

struct SystemLoop;  // dem_stage/system_loop.hpp

enum class TangentialLaw { kNone, kThorntonYin };

struct NormalLawEntry {
  std::string_view keyword;
  std::string_view description;
  // Overlap down to which a bonded pair still interacts (< 0 beyond
  // contact: JKR's neck holds in tension to delta_f); the neighbour list
  // reaches that far.
  double (*interaction_overlap_m)(const PairProperties& pair) = nullptr;
  // Overlap of a pair at rest under no load: clusters are packed at it, so
  // an adhesive cluster starts in equilibrium (JKR's delta_0, else 0).
  double (*rest_overlap_m)(const PairProperties& pair) = nullptr;
  // Runs one system to its end with this law and the given tangential law.
  void (*run_system)(SystemLoop& loop, TangentialLaw tangential) = nullptr;
};

}  // namespace sonodem::dem
