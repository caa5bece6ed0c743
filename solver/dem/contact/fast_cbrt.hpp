// Cube root for the contact kernels: glibc's cbrt was a quarter of a JKR +
// Thornton-Yin contact step. A bit-level first guess (within ~6%) and three
// Halley steps (cubic convergence: 6e-2 -> 2e-4 -> 1e-11 -> rounding) give
// the same value to a few ulp at a fraction of the cost.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>

namespace sonodem::dem {

// The bit-level first guess (x finite and positive); the batched contact
// kernel (bonded_jkr_batch.hpp) starts its vector Halley steps from it too.
inline double fast_cbrt_guess(double x) {
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(x);
  return std::bit_cast<double>(bits / 3 + 0x2A9F7893782DA1CEull);
}

inline double fast_cbrt(double x) {
  if (!(x > 0.0) || !std::isfinite(x)) return std::cbrt(x);  // 0, negatives, NaN, inf: the library
  double y = fast_cbrt_guess(x);
  for (int k = 0; k < 3; ++k) {
    const double y3 = y * y * y;
    y = y * (y3 + 2.0 * x) / (2.0 * y3 + x);
  }
  return y;
}

}  // namespace sonodem::dem
