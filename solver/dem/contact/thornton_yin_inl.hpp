// ThorntonYinTangential::update, the templated part of contact_laws.hpp
// (which includes this file at its end).
//
// References: Mindlin & Deresiewicz, J. Appl. Mech. 20 (1953) 327;
// Thornton & Yin, Powder Technol. 65 (1991) 153; Thornton, J. Appl. Mech. 58
// (1991) 'Interparticle sliding in the presence of adhesion' (Savkoor-Briggs
// peeling of a JKR contact). The incremental scheme, on the scalar axis of
// the current loading loop, is
//   dT = 8 G* a theta dd + (-1)^k eta dP (1 - theta),   k = 0 loading and
//        reloading, 1 unloading, dd the displacement along the axis,
//   theta^3 = 1 - (T + eta dP) / (eta P')                loading
//   theta^3 = 1 - (T* - T + 2 eta dP) / (2 eta P')       unloading
//   theta^3 = 1 - (T - T** + 2 eta dP) / (2 eta P')      reloading
// theta clamped to [0, 1]; theta = 1 when the normal load grows faster
// than the tangential one (dP > 0 and 8 G* a |dd| < eta dP: no new slip);
// T* and T** (where unloading / reloading began) move with the slip limit,
// T* += eta dP, T** -= eta dP; |T| <= eta P' (sliding). Unloading that
// reaches -T*, or reloading that reaches T*, is back on the virgin loading
// curve (Masing) and continues as loading (when T* > 0, i.e. T* is a point
// of that curve; a reversal inside a loop has no such memory and the branch
// runs on to the sliding limit). For constant P this integrates
// the Mindlin-Deresiewicz curves exactly in the limit of small steps.
//
// 3-D: the scalar scheme acts along the axis of T (the loop axis, see
// ContactHistory::tangential_frame_reversed); the part of the increment
// normal to T gets the same stiffness 8 G* a theta (the elastic 8 G* a while
// sliding, so that a sliding force can turn with the slip direction).
//
// JKR: until the Savkoor-Briggs peeling is over the contact does not slip:
// dT = 8 G* a(T) dd with the shrinking radius
//   a^3 = (3R*/4E*) [P + 2 P_c + S],  S = +-sqrt(4 P P_c + 4 P_c^2 - T^2 E*/(4 G*))
// (P_c = 3 pi gamma R*; S takes the sign that gives the normal law's own a
// at T = 0), until |T| reaches T_c = 4 sqrt((P P_c + P_c^2) G*/E*), after
// which it is Mindlin-Deresiewicz with P' = P + 2 P_c and the radius
// a^3 = 3R* P' / (4E*) of the peeled contact. If |T| reaches eta P' first,
// the contact slides (and counts as peeled).
#pragma once

#include "dem/contact/fast_cbrt.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <type_traits>

#include "dem/contact/contact_laws.hpp"

namespace sonodem::dem {
namespace thornton_yin_detail {

// |T| within this relative distance of the limit counts as sliding (and is
// set onto it): keeps a sliding contact in the sliding state across the
// rounding of |T|.
inline constexpr double kSlipSnap = 1e-12;

inline void reset_tangential(ContactHistory& history) {
  history.tangential_force_n.setZero();
  history.turning_force_unload_n = 0.0;
  history.turning_force_reload_n = 0.0;
  history.tangential_mode = 0;
  history.tangential_frame_reversed = false;
}

// Stores a force that reached the Coulomb limit (|T| = limit > 0).
inline Eigen::Vector3d store_sliding(Eigen::Vector3d force, double norm_sq, double limit,
                                     ContactHistory& history) {
  force *= limit / std::sqrt(norm_sq);
  history.tangential_force_n = force;
  history.turning_force_unload_n = 0.0;
  history.turning_force_reload_n = 0.0;
  history.tangential_mode = 3;
  history.tangential_frame_reversed = false;
  return force;
}

// The peeling radius a = cbrt(a3) next to the normal law's radius a_n
// (a = a_n at T = 0, and a3 differs from a_n^3 by O(T^2)). Halley's step for
// the cube root from a_n has the relative error 2 e^3 / 81 for
// a3 = a_n^3 (1 - e): one step is exact to rounding for |e| < 1e-5, two for
// |e| < 1e-2, which is where an intact cluster's contacts live. Seeding
// with a_n replaces fast_cbrt's bit-level guess and three steps (this was
// the hottest line of the DEM).
inline double peeled_radius(double a3, double normal_radius_m) {
  const double an = normal_radius_m;
  const double an3 = an * an * an;
  const double deviation = std::abs(a3 - an3);
  if (!(an > 0.0) || !(deviation < 1e-2 * an3)) return fast_cbrt(a3);
  double y = an * (an3 + 2.0 * a3) / (2.0 * an3 + a3);
  if (deviation >= 1e-5 * an3) {
    const double y3 = y * y * y;
    y = y * (y3 + 2.0 * a3) / (2.0 * y3 + a3);
  }
  return y;
}

}  // namespace thornton_yin_detail

template <class Normal>
Eigen::Vector3d ThorntonYinTangential::update(const PairProperties& pair, const NormalResult& normal,
                                              const Eigen::Vector3d& normal_unit,
                                              const Eigen::Vector3d& tangential_displacement_increment_m,
                                              ContactHistory& history) {
  namespace detail = thornton_yin_detail;
  const Eigen::Vector3d& n = normal_unit;

  if (!normal.in_contact) {
    detail::reset_tangential(history);
    history.normal_force_n = 0.0;
    return Eigen::Vector3d::Zero();
  }

  const double p = normal.force_n;
  const double dp = p - history.normal_force_n;
  history.normal_force_n = p;
  const double eta = pair.friction_coefficient;
  const double p_slide = Normal::sliding_normal_load_n(pair, p);  // P'
  const double limit = eta * p_slide;                            // eta P'
  if (!(limit > 0.0)) {
    detail::reset_tangential(history);
    return Eigen::Vector3d::Zero();
  }
  const double limit_sq = limit * limit;

  // The stored T, turned into this step's contact plane, magnitude kept.
  Eigen::Vector3d t_vec = history.tangential_force_n;
  double t_mag = 0.0;
  if (const double t_sq = t_vec.squaredNorm(); t_sq > 0.0) {
    t_vec -= t_vec.dot(n) * n;
    const double r_sq = t_vec.squaredNorm();
    if (r_sq > 0.0) {
      t_mag = std::sqrt(t_sq);
      t_vec *= std::sqrt(t_sq / r_sq);
    } else {
      t_vec.setZero();
    }
  }
  // The elastic force increment goes against i's displacement: u = -dd.
  const Eigen::Vector3d u =
      n * n.dot(tangential_displacement_increment_m) - tangential_displacement_increment_m;
  const double g = pair.effective_shear_modulus_pa;

  if constexpr (std::is_same_v<Normal, JkrNormal>) {
    if (!history.peeling_done && pair.jkr_pull_off_force_n > 0.0) {
      // Savkoor-Briggs peeling: no slip, stiffness 8 G* a(T).
      const double e = pair.effective_modulus_pa;
      const double c = 4.0 * e / (3.0 * pair.effective_radius_m);
      const double an = normal.contact_radius_m;
      const double sum = p + 2.0 * pair.jkr_pull_off_force_n;  // P + 6 pi gamma R*
      const double s0 = c * an * an * an - sum;                 // S at T = 0
      const double s0_sq = s0 * s0;
      const double root = std::sqrt(std::max(s0_sq - t_mag * t_mag * e / (4.0 * g), 0.0));
      const double a = detail::peeled_radius(std::max((sum + (s0 < 0.0 ? -root : root)) / c, 0.0), an);
      Eigen::Vector3d t_new = t_vec + (8.0 * g * a) * u;
      const double new_sq = t_new.squaredNorm();
      if (new_sq >= limit_sq * (1.0 - detail::kSlipSnap)) {
        history.peeling_done = true;
        return detail::store_sliding(t_new, new_sq, limit, history);
      }
      if (new_sq >= s0_sq * 4.0 * g / e) history.peeling_done = true;  // |T| >= T_c
      history.tangential_force_n = t_new;
      history.tangential_mode = 0;
      history.tangential_frame_reversed = false;
      history.turning_force_unload_n = 0.0;
      history.turning_force_reload_n = 0.0;
      return t_new;
    }
  }

  // Mindlin-Deresiewicz with load history.
  double a_md = normal.contact_radius_m;
  if constexpr (std::is_same_v<Normal, JkrNormal>) {
    if (pair.jkr_pull_off_force_n > 0.0)  // the peeled contact: Hertzian under P' = P + 2 P_c
      a_md = fast_cbrt(3.0 * pair.effective_radius_m * p_slide / (4.0 * pair.effective_modulus_pa));
  }
  const double k0 = 8.0 * g * a_md;

  int mode = history.tangential_mode;
  double t_star = history.turning_force_unload_n;
  double t_2star = history.turning_force_reload_n;
  Eigen::Vector3d axis;
  double t_f;  // T along the loop axis
  if (t_mag > 0.0) {
    axis = t_vec / t_mag;
    t_f = t_mag;
    if ((mode == 1 || mode == 2) && history.tangential_frame_reversed) {
      axis = -axis;
      t_f = -t_mag;
    }
  } else {
    mode = 0;  // no force: a fresh start along the increment (any loop memory is moot)
    const double u_sq = u.squaredNorm();
    if (!(u_sq > 0.0)) {
      detail::reset_tangential(history);
      return Eigen::Vector3d::Zero();
    }
    axis = u / std::sqrt(u_sq);
    t_f = 0.0;
  }
  const double u_f = u.dot(axis);
  const bool was_sliding = mode == 3;

  // Reversals of the displacement switch the branch.
  switch (mode) {
    case 1:
      if (u_f > 0.0) {
        mode = 2;
        t_2star = t_f;
      }
      break;
    case 2:
      if (u_f < 0.0) {
        mode = 1;
        t_star = t_f;
      }
      break;
    default:  // loading or sliding
      if (u_f < 0.0) {
        mode = 1;
        t_star = t_f;
      } else {
        mode = 0;
      }
      break;
  }

  const double eta_dp = eta * dp;
  double theta3;
  if (mode == 0) {
    theta3 = 1.0 - (t_f + eta_dp) / limit;
  } else if (mode == 1) {
    theta3 = 1.0 - (t_star - t_f + 2.0 * eta_dp) / (2.0 * limit);
  } else {
    theta3 = 1.0 - (t_f - t_2star + 2.0 * eta_dp) / (2.0 * limit);
  }
  double theta;
  if (theta3 >= 1.0 || (dp > 0.0 && k0 * k0 * u.squaredNorm() < eta_dp * eta_dp)) {
    theta = 1.0;
  } else if (theta3 > 0.0) {
    theta = fast_cbrt(theta3);
  } else {
    theta = 0.0;
  }
  const double kt = k0 * theta;
  const double dt_f = kt * u_f + (mode == 1 ? -eta_dp : eta_dp) * (1.0 - theta);
  Eigen::Vector3d t_new = t_vec + dt_f * axis + (was_sliding ? k0 : kt) * (u - u_f * axis);

  if (mode != 0) {  // the turning points follow the slip limit
    t_star += eta_dp;
    t_2star -= eta_dp;
  }
  const double tf_new = t_new.dot(axis);
  if (t_star > 0.0 && ((mode == 1 && tf_new <= -t_star) || (mode == 2 && tf_new >= t_star))) {
    mode = 0;  // back on the virgin loading curve
  }

  const double new_sq = t_new.squaredNorm();
  if (new_sq >= limit_sq * (1.0 - detail::kSlipSnap)) {
    return detail::store_sliding(t_new, new_sq, limit, history);
  }
  history.tangential_force_n = t_new;
  history.tangential_mode = mode;
  if (mode == 0) {
    history.turning_force_unload_n = 0.0;
    history.turning_force_reload_n = 0.0;
    history.tangential_frame_reversed = false;
  } else {
    history.turning_force_unload_n = t_star;
    history.turning_force_reload_n = t_2star;
    history.tangential_frame_reversed = tf_new < 0.0;
  }
  return t_new;
}

}  // namespace sonodem::dem
