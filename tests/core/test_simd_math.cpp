// The lanes' pow (core/simd_math.hpp, libmvec's vector pow where the build
// has it) against std::pow: within 1 ulp on the arguments the bubble field
// gives it (the gas law's (R0/R)^(3 kappa) and the step controller's
// error^(-1/5)), the IEEE special cases the field relies on, and a lane's
// result independent of its lane and neighbours.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "core/simd_math.hpp"

namespace sonodem {
namespace {

using simd::Lanes;
constexpr int kWidth = simd::kWidth;

// Distance in units in the last place between two finite doubles of one sign.
std::int64_t ulps_apart(double a, double b) {
  const auto x = std::bit_cast<std::int64_t>(a);
  const auto y = std::bit_cast<std::int64_t>(b);
  return x > y ? x - y : y - x;
}

std::vector<double> pow_lanes(const std::vector<double>& bases, double exponent) {
  std::vector<double> out(bases.size());
  for (std::size_t i = 0; i < bases.size(); i += kWidth) {
    const Lanes x([&](auto lane) { return bases[i + lane]; });
    LaneOps<Lanes>::pow(x, exponent).copy_to(out.data() + i, simd::stdx::element_aligned);
  }
  return out;
}

TEST(SimdMath, PowIsWithinOneUlpOfStdPowOnTheBubbleFieldsArguments) {
  std::mt19937_64 random(20261218);
  // Base R0/R: radii from a thousandth to a thousand times R0, and radii
  // within 1e-6 of R0 (a bubble near rest); the error norm from 1e-12 to 1e6.
  std::uniform_real_distribution<double> log_wide(std::log(1e-3), std::log(1e3));
  std::uniform_real_distribution<double> near_one(-1e-6, 1e-6);
  std::uniform_real_distribution<double> log_error(std::log(1e-12), std::log(1e6));
  const std::size_t n = 1 << 16;
  std::vector<double> radius_ratio(n), error(n);
  for (std::size_t i = 0; i < n; ++i) {
    radius_ratio[i] = i % 2 == 0 ? std::exp(log_wide(random)) : 1.0 + near_one(random);
    error[i] = std::exp(log_error(random));
  }
  // 3 kappa for kappa = 1 (isothermal), 1.4 (diatomic: the scenes'), 5/3.
  for (double exponent : {3.0, 4.2, 5.0}) {
    const std::vector<double> got = pow_lanes(radius_ratio, exponent);
    std::int64_t worst = 0;
    for (std::size_t i = 0; i < n; ++i) worst = std::max(worst, ulps_apart(got[i], std::pow(radius_ratio[i], exponent)));
    EXPECT_LE(worst, 1) << "exponent " << exponent;
  }
  const std::vector<double> got = pow_lanes(error, -0.2);
  std::int64_t worst = 0;
  for (std::size_t i = 0; i < n; ++i) worst = std::max(worst, ulps_apart(got[i], std::pow(error[i], -0.2)));
  EXPECT_LE(worst, 1) << "error^(-1/5)";
}

TEST(SimdMath, PowKeepsTheSpecialCasesTheStepControllerNeeds) {
  // A zero error grows the step by the most (error^(-1/5) = inf); an
  // infinite one (an unusable trial) gives 0; both select elsewhere, but a
  // NaN here would poison the select.
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> bases(kWidth, 1.0);
  bases[0] = 0.0;
  if (kWidth > 1) bases[1] = inf;
  const std::vector<double> got = pow_lanes(bases, -0.2);
  EXPECT_EQ(got[0], inf);
  if (kWidth > 1) EXPECT_EQ(got[1], 0.0);
  for (int lane = 2; lane < kWidth; ++lane) EXPECT_EQ(got[lane], 1.0);
}

TEST(SimdMath, ALanesPowerDependsOnlyOnItsOwnArgument) {
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> log_wide(std::log(1e-3), std::log(1e3));
  for (int trial = 0; trial < 200; ++trial) {
    const double x = std::exp(log_wide(random));
    const double alone = pow_lanes(std::vector<double>(kWidth, x), 4.2)[0];
    for (int lane = 0; lane < kWidth; ++lane) {
      std::vector<double> bases(kWidth);
      for (double& b : bases) b = std::exp(log_wide(random));
      bases[lane] = x;
      // Neighbours that take libmvec's special-input path too.
      if (lane != 0) bases[0] = 0.0;
      ASSERT_EQ(pow_lanes(bases, 4.2)[lane], alone) << "lane " << lane << ", x = " << x;
    }
  }
}

}  // namespace
}  // namespace sonodem
