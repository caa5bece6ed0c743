// The vector type of the solver's batched kernels (the DEM's bonded
// contacts, the particles' fluid forces): std::experimental::simd's native
// double vector (libstdc++'s Parallelism TS v2; 8 lanes with AVX-512, 4
// with AVX2, 2 with SSE2), and the three helpers they use.
//
// The kernels built on it promise the scalar code's results to the last
// bit: each lane does the scalar expression's operations in the same order
// (no FMA contraction in this build; vector sqrt and divide are correctly
// rounded like the scalar ones), and branches become select().
#pragma once

// GCC 12's _mm512_sqrt_pd starts from _mm512_undefined_pd(), which GCC 12
// itself then reports as uninitialised (GCC bug 105593, fixed in 13).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#if !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <experimental/simd>
#pragma GCC diagnostic pop

namespace sonodem::simd {

namespace stdx = std::experimental;
using Lanes = stdx::native_simd<double>;
using Mask = Lanes::mask_type;
inline constexpr int kWidth = static_cast<int>(Lanes::size());

[[gnu::always_inline]] inline Lanes select(const Mask& m, const Lanes& if_true, const Lanes& if_false) {
  Lanes r = if_false;
  stdx::where(m, r) = if_true;
  return r;
}
[[gnu::always_inline]] inline Lanes load(const double* p) { return Lanes(p, stdx::element_aligned); }
[[gnu::always_inline]] inline void store(const Lanes& v, double* p) { v.copy_to(p, stdx::element_aligned); }

}  // namespace sonodem::simd
