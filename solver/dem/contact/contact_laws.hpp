// The contact laws, as types with static kernels so the DEM's pair loop is
// composed at compile time (a kernel templated on <Normal, Tangential>):
// no virtual call per pair, and "none" is an empty type the compiler drops.
//
// Normal laws: HertzNormal, JkrNormal (Thornton-Yin displacement-controlled
// branch), DmtNormal. Tangential: ThorntonYinTangential (Mindlin-Deresiewicz
// partial slip with load history; Savkoor-Briggs peeling for JKR),
// NoTangential.
//
// Sign conventions: overlap delta > 0 when the spheres interpenetrate
// (delta = Ri + Rj - |xi - xj|). Normal force P > 0 is repulsive.
#pragma once

#include <Eigen/Core>

#include "dem/contact/pair_properties.hpp"

namespace sonodem::dem {

// What a pair remembers between steps (the contact history), stored in the
// neighbour list entry of the pair. Plain data; every law uses its part.
struct ContactHistory {
  bool bonded = false;            // a contact exists (JKR: holds in tension down to delta_f)
  double normal_force_n = 0;      // P at the previous step (for dP in Thornton-Yin)
  double contact_radius_m = 0;    // a at the previous step
  Eigen::Vector3d tangential_force_n = Eigen::Vector3d::Zero();  // T, in the contact plane
  // Thornton-Yin load-history state:
  double turning_force_unload_n = 0;  // T*  (where unloading began)
  double turning_force_reload_n = 0;  // T** (where reloading began)
  int tangential_mode = 0;            // 0 loading, 1 unloading, 2 reloading, 3 sliding
  bool peeling_done = false;          // JKR: Savkoor-Briggs peeling finished
  // T* and T** are signed along the axis of the current loop, which is
  // +T/|T| or, when this is set, -T/|T| (T crosses zero while unloading).
  bool tangential_frame_reversed = false;
};

struct NormalResult {
  double force_n = 0;        // P (> 0 repulsive)
  double contact_radius_m = 0;
  bool in_contact = false;   // the pair is bonded after this evaluation
};

struct HertzNormal {
  static constexpr const char* keyword = "hertz";
  // Beyond contact (delta < 0) there is no force.
  static double interaction_overlap_m(const PairProperties&) { return 0.0; }
  static double rest_overlap_m(const PairProperties&) { return 0.0; }
  static NormalResult evaluate(const PairProperties& pair, double overlap_m, ContactHistory& history);
  // P' of the sliding limit T = eta P' (P for Hertz).
  static double sliding_normal_load_n(const PairProperties& pair, double normal_force_n);
};

struct JkrNormal {
  static constexpr const char* keyword = "jkr";
  // A bonded pair interacts down to this (negative) overlap: delta_f.
  static double interaction_overlap_m(const PairProperties& pair) { return pair.jkr_break_overlap_m; }
  // At rest a bonded pair sits at delta_0, where P = 0.
  static double rest_overlap_m(const PairProperties& pair) { return pair.jkr_zero_load_overlap_m; }
  // Forms on approach at delta = 0; once bonded, holds in tension until
  // delta < delta_f (where P = -5/9 P_c), then breaks (history reset).
  static NormalResult evaluate(const PairProperties& pair, double overlap_m, ContactHistory& history);
  static double sliding_normal_load_n(const PairProperties& pair, double normal_force_n);  // P + 6 pi gamma R*
};

struct DmtNormal {
  static constexpr const char* keyword = "dmt";
  static double interaction_overlap_m(const PairProperties&) { return 0.0; }
  static double rest_overlap_m(const PairProperties&) { return 0.0; }
  static NormalResult evaluate(const PairProperties& pair, double overlap_m, ContactHistory& history);
  static double sliding_normal_load_n(const PairProperties& pair, double normal_force_n);  // P + 4 pi gamma R*
};

// JKR contact radius for an overlap (the root of delta = a^2/R* - sqrt(4 pi gamma a / E*)
// on the stable branch, a >= a_f); exposed for tests and cluster building.
double jkr_contact_radius(const PairProperties& pair, double overlap_m);
double jkr_force_from_radius(const PairProperties& pair, double contact_radius_m);
double jkr_overlap_from_radius(const PairProperties& pair, double contact_radius_m);

struct NoTangential {
  static constexpr const char* keyword = "none";
  template <class Normal>
  static Eigen::Vector3d update(const PairProperties&, const NormalResult&, const Eigen::Vector3d&,
                                const Eigen::Vector3d&, ContactHistory&) {
    return Eigen::Vector3d::Zero();
  }
};

struct ThorntonYinTangential {
  static constexpr const char* keyword = "thornton_yin";
  // Advances the tangential force by one step.
  //   normal_unit: unit vector from particle i to j at this step;
  //   tangential_displacement_increment_m: relative tangential displacement
  //   of the contact point during the step (already projected on the
  //   contact plane);
  //   normal: this step's normal result (history.normal_force_n still holds
  //   the previous step's P on entry).
  // Rotates the stored T into the current contact plane, applies the
  // Thornton-Yin loading / unloading / reloading stiffness
  // 8 G* a theta (with P' = Normal::sliding_normal_load_n), Savkoor-Briggs
  // peeling first for JKR, and caps |T| at eta P' (sliding). Returns the
  // tangential force on particle i (T); j gets -T.
  template <class Normal>
  static Eigen::Vector3d update(const PairProperties& pair, const NormalResult& normal,
                                const Eigen::Vector3d& normal_unit,
                                const Eigen::Vector3d& tangential_displacement_increment_m,
                                ContactHistory& history);
};

}  // namespace sonodem::dem

#include "dem/contact/normal_laws_inl.hpp"
#include "dem/contact/thornton_yin_inl.hpp"
