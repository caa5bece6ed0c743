// Makes the registry entry of a normal contact law type (see
// dem/contact/normal_law_entry.hpp): the law's own properties, and a run
// function that instantiates the system loop for it with each tangential
// law. Include this where a law's entry is defined.
#pragma once

#include <string_view>

#include "dem/contact/contact_laws.hpp"
#include "dem/contact/normal_law_entry.hpp"
#include "dem_stage/system_loop.hpp"

namespace sonodem::dem {

template <class Normal>
void run_system_with(SystemLoop& loop, TangentialLaw tangential) {
  switch (tangential) {
    case TangentialLaw::kThorntonYin: run_system_loop<Normal, ThorntonYinTangential>(loop); return;
    case TangentialLaw::kNone: run_system_loop<Normal, NoTangential>(loop); return;
  }
}

// Normal must provide: keyword, interaction_overlap_m(pair),
// rest_overlap_m(pair), evaluate(pair, overlap, history) and
// sliding_normal_load_n(pair, P) (for Thornton-Yin).
template <class Normal>
NormalLawEntry normal_law_entry_for(std::string_view description) {
  NormalLawEntry e;
  e.keyword = Normal::keyword;
  e.description = description;
  e.interaction_overlap_m = &Normal::interaction_overlap_m;
  e.rest_overlap_m = &Normal::rest_overlap_m;
  e.run_system = &run_system_with<Normal>;
  return e;
}

}  // namespace sonodem::dem
