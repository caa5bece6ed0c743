// The normal contact laws' kernels (docs/physics.md section 4: Hertz, JKR
// displacement controlled after Thornton & Yin 1991 / Thornton & Ning 1998,
// and DMT), the inline part of contact_laws.hpp (which includes this file
// at its end). They are defined here, not in a .cpp, so the pair loop that
// calls them once per contact per step inlines them: out of line, the call
// and the spilled registers around it cost as much as the law itself.
//
// Who writes what in ContactHistory: evaluate() keeps `bonded` and
// `contact_radius_m` (the JKR warm start) and resets the whole history when
// a contact ends; it never writes `normal_force_n`, which the tangential law
// needs to hold the previous step's P (it updates it itself).
#pragma once

#include <algorithm>
#include <cmath>

#include "dem/contact/contact_laws.hpp"

namespace sonodem::dem {
namespace jkr_detail {

// JKR in the units of the zero-load contact: with x = a / a0 and
// s = sqrt(x), the overlap form of docs/physics.md becomes
//   d = delta R* / a0^2 = s^4 - (2/3) s,   P / P_c = 4 (s^6 - s^3),
// (using pi gamma / E* = a0^3 / (9 R*^2) and 3 pi gamma R* = P_c).
// d(s) is convex with its minimum at s_f^3 = 1/6 (the break point,
// d_f = -s_f / 2, P = -5/9 P_c); the stable branch is s >= s_f.
inline constexpr double kTwoThirds = 2.0 / 3.0;
inline constexpr double kBreakS = 0.550321208149104447312434992068;     // 6^(-1/3)
inline constexpr double kBreakD = -0.275160604074552223656217496034;    // -6^(-1/3) / 2

// An upper bound of the stable root: f(1 + d^(1/4)) > 0 for d >= 0 and
// f(1) > 0 for d < 0; one fixed-point pass s <- (d + 2s/3)^(1/4) keeps it
// an upper bound and brings it closer.
inline double jkr_upper_s(double d) {
  const double s = 1.0 + (d > 0.0 ? std::sqrt(std::sqrt(d)) : 0.0);
  return std::sqrt(std::sqrt(d + kTwoThirds * s));
}

// The root s >= s_f of f(s) = s^4 - (2/3) s - d, for d > d_f. f is convex
// and increasing there, so Newton started above the root decreases
// monotonically onto it (quadratically once close; linearly only right at
// the break point, where the root is double). A guess below the root takes
// one Newton step, which by convexity lands above it.
inline double jkr_solve_s(double d, double s_guess) {
  if (!(d > kBreakD)) return d <= kBreakD ? kBreakS : d;  // at (or, by rounding, below) the break point; NaN stays NaN
  double s;
  if (s_guess > kBreakS) {
    s = s_guess;
    const double s2 = s * s;
    const double f = s2 * s2 - kTwoThirds * s - d;
    if (f < 0.0) {
      const double fp = 4.0 * s2 * s - kTwoThirds;
      if (fp > 0.0) {
        const double step = -f / fp;
        s += step;
        // A large step means a flat f (near the break point): overshoot; cap it.
        if (!(step < 0.125 * s_guess)) s = std::min(s, jkr_upper_s(d));
      } else {
        s = jkr_upper_s(d);
      }
    }
  } else {
    s = jkr_upper_s(d);
  }
  for (int it = 0; it < 100; ++it) {
    const double s2 = s * s;
    const double f = s2 * s2 - kTwoThirds * s - d;
    if (!(f > 0.0)) break;  // on the root to rounding (or NaN)
    const double fp = 4.0 * s2 * s - kTwoThirds;
    const double ds = f / fp;
    s -= ds;
    // Newton's next error is (f''/2f') ds^2 = 6 s^2 ds^2 / f': stop once
    // that is below 1e-14 s.
    if (6.0 * s2 * ds * ds <= 1e-14 * s * fp) break;
  }
  return s;
}

inline double jkr_dimensionless_overlap(const PairProperties& pair, double overlap_m) {
  const double a0 = pair.jkr_zero_load_radius_m;
  return overlap_m * pair.effective_radius_m / (a0 * a0);
}

}  // namespace jkr_detail

// ---------------------------------------------------------------- Hertz

inline NormalResult HertzNormal::evaluate(const PairProperties& pair, double overlap_m, ContactHistory& history) {
  if (overlap_m <= 0.0) {  // (a NaN overlap goes on and gives a NaN force)
    if (history.bonded) history = ContactHistory{};
    return {};
  }
  const double a = std::sqrt(pair.effective_radius_m * overlap_m);
  history.bonded = true;
  history.contact_radius_m = a;
  // (4/3) E* sqrt(R*) delta^(3/2) = (4/3) E* a delta
  return {(4.0 / 3.0) * pair.effective_modulus_pa * a * overlap_m, a, true};
}

inline double HertzNormal::sliding_normal_load_n(const PairProperties&, double normal_force_n) {
  return normal_force_n;
}

// ---------------------------------------------------------------- JKR

inline NormalResult JkrNormal::evaluate(const PairProperties& pair, double overlap_m, ContactHistory& history) {
  if (!(pair.jkr_pull_off_force_n > 0.0)) return HertzNormal::evaluate(pair, overlap_m, history);
  double s_guess = 0.0;
  if (history.bonded) {
    if (overlap_m < pair.jkr_break_overlap_m) {  // pulled beyond delta_f: the contact breaks
      history = ContactHistory{};
      return {};
    }
    s_guess = std::sqrt(history.contact_radius_m / pair.jkr_zero_load_radius_m);
  } else if (overlap_m < 0.0) {
    return {};  // not (yet) in contact: forms only when delta reaches 0
  }
  const double s = jkr_detail::jkr_solve_s(jkr_detail::jkr_dimensionless_overlap(pair, overlap_m), s_guess);
  const double s3 = s * s * s;
  const double a = pair.jkr_zero_load_radius_m * s * s;
  history.bonded = true;
  history.contact_radius_m = a;
  return {4.0 * pair.jkr_pull_off_force_n * s3 * (s3 - 1.0), a, true};
}

inline double JkrNormal::sliding_normal_load_n(const PairProperties& pair, double normal_force_n) {
  return normal_force_n + 2.0 * pair.jkr_pull_off_force_n;  // P + 6 pi gamma R*
}

// ---------------------------------------------------------------- DMT

inline NormalResult DmtNormal::evaluate(const PairProperties& pair, double overlap_m, ContactHistory& history) {
  if (overlap_m < 0.0) {
    if (history.bonded) history = ContactHistory{};
    return {};
  }
  const double a = std::sqrt(pair.effective_radius_m * overlap_m);
  history.bonded = true;
  history.contact_radius_m = a;
  // 4 E* a^3 / (3 R*) - 4 pi gamma R*, with a^3 / R* = a delta
  return {(4.0 / 3.0) * pair.effective_modulus_pa * a * overlap_m - pair.dmt_pull_off_force_n, a, true};
}

inline double DmtNormal::sliding_normal_load_n(const PairProperties& pair, double normal_force_n) {
  return normal_force_n + pair.dmt_pull_off_force_n;  // P + 4 pi gamma R*
}

}  // namespace sonodem::dem
