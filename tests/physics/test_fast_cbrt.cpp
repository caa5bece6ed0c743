// The contact kernels' cube root agrees with the library's to a few ulp
// over the whole range the laws use, and defers to it at the edges.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "dem/contact/contact_laws.hpp"
#include "dem/contact/fast_cbrt.hpp"

TEST(FastCbrt, MatchesTheLibraryToAFewUlp) {
  std::mt19937_64 rng(1);
  double worst = 0;
  for (int i = 0; i < 1000000; ++i) {
    const double mantissa = static_cast<double>(rng() >> 11) * 0x1.0p-53 + 0.5;
    const double x = std::ldexp(mantissa, static_cast<int>(rng() % 400) - 200);
    worst = std::max(worst, std::abs(sonodem::dem::fast_cbrt(x) / std::cbrt(x) - 1));
  }
  EXPECT_LT(worst, 1e-15);  // 4.5 ulp
  EXPECT_EQ(sonodem::dem::fast_cbrt(0.0), 0.0);
  EXPECT_EQ(sonodem::dem::fast_cbrt(-8.0), -2.0);
  EXPECT_EQ(sonodem::dem::fast_cbrt(27.0), 3.0);
  EXPECT_TRUE(std::isnan(sonodem::dem::fast_cbrt(std::nan(""))));
}

// The peeling radius, seeded by the normal law's radius, is the cube root
// to a few ulp on both sides of its one- and two-step bands (|e| < 1e-5,
// < 1e-2) and beyond them (where it defers to fast_cbrt).
TEST(FastCbrt, PeeledRadiusSeededByTheNormalRadiusIsTheCubeRoot) {
  std::mt19937_64 rng(2);
  double worst = 0;
  for (int i = 0; i < 200000; ++i) {
    const double an = std::ldexp(static_cast<double>(rng() >> 11) * 0x1.0p-53 + 0.5, -20);  // ~1e-6 m
    const double e = std::ldexp(static_cast<double>(rng() >> 11) * 0x1.0p-53, -static_cast<int>(rng() % 24));
    const double a3 = an * an * an * (1 - e);
    const double a = sonodem::dem::thornton_yin_detail::peeled_radius(a3, an);
    worst = std::max(worst, std::abs(a / std::cbrt(a3) - 1));
  }
  EXPECT_LT(worst, 1e-15);
  EXPECT_EQ(sonodem::dem::thornton_yin_detail::peeled_radius(0.0, 1e-6), 0.0);
}
