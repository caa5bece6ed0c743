// LaneOps<simd::Lanes> (see core/lane_ops.hpp): the lanes' select, max,
// min, abs, isfinite and pow, for kernels written once for double and for
// lanes.
//
// pow is glibc's vector math library, libmvec (package libc6-dev: the
// same glibc as the scalar pow), through its documented x86-64 vector ABI:
// _ZGVeN8vv_pow for eight lanes (AVX-512), _ZGVdN4vv_pow for four (AVX2),
// _ZGVbN2vv_pow for two (SSE2). It is ~3 ns per lane here against 10-15 ns
// for a scalar pow call, and within 1 ulp of the scalar pow (measured on
// 2^20 arguments of the bubble's gas law: a quarter differ, by 1 ulp).
// So a kernel that uses it gives the scalar kernel's results to within an
// ulp per power, not to the last bit; where that is not acceptable, do not
// use these lanes. A lane's result depends only on that lane's arguments
// (libmvec treats special inputs lane by lane), so a cell's result does not
// depend on which lane it ran in or on its neighbours. Without libmvec
// (another C library or CPU) each lane calls std::pow.
#pragma once

#include <cmath>

#include "core/lane_ops.hpp"
#include "core/simd_lanes.hpp"

#if defined(SONODEM_HAVE_LIBMVEC) && defined(__x86_64__)
#include <immintrin.h>
extern "C" {
#if defined(__AVX512F__)
__m512d _ZGVeN8vv_pow(__m512d, __m512d);
#endif
#if defined(__AVX2__)
__m256d _ZGVdN4vv_pow(__m256d, __m256d);
#endif
__m128d _ZGVbN2vv_pow(__m128d, __m128d);
}
#endif

namespace sonodem {

namespace simd {

// x^e lane by lane. A template so that only the branch of this build's
// width is compiled.
template <class V>
[[gnu::always_inline]] inline V pow(const V& base, const V& exponent) {
  [[maybe_unused]] constexpr auto width = V::size();
#if defined(SONODEM_HAVE_LIBMVEC) && defined(__x86_64__)
#if defined(__AVX512F__)
  if constexpr (width == 8) {
    return V(_ZGVeN8vv_pow(static_cast<__m512d>(base), static_cast<__m512d>(exponent)));
  }
#endif
#if defined(__AVX2__)
  if constexpr (width == 4) {
    return V(_ZGVdN4vv_pow(static_cast<__m256d>(base), static_cast<__m256d>(exponent)));
  }
#endif
  if constexpr (width == 2) {
    return V(_ZGVbN2vv_pow(static_cast<__m128d>(base), static_cast<__m128d>(exponent)));
  }
#endif
  return V([&](auto lane) { return std::pow(double(base[lane]), double(exponent[lane])); });
}

}  // namespace simd

template <>
struct LaneOps<simd::Lanes> {
  using T = simd::Lanes;
  using Bool = simd::Mask;
  [[gnu::always_inline]] static T select(const Bool& condition, const T& if_true, const T& if_false) {
    return simd::select(condition, if_true, if_false);
  }
  [[gnu::always_inline]] static T max(const T& a, const T& b) { return simd::select(a < b, b, a); }
  [[gnu::always_inline]] static T min(const T& a, const T& b) { return simd::select(b < a, b, a); }
  [[gnu::always_inline]] static T abs(const T& x) { return simd::stdx::abs(x); }
  [[gnu::always_inline]] static Bool isfinite(const T& x) { return simd::stdx::isfinite(x); }
  [[gnu::always_inline]] static T pow(const T& base, double exponent) {
    return simd::pow<T>(base, T(exponent));
  }
};

}  // namespace sonodem
