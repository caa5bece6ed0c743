// The lane-parallel Runge-Kutta-Merson (bubble/merson_lanes.hpp) against
// the scalar MersonIntegrator (bubble/rk_merson.hpp) it mirrors: every lane
// a different stiff Van der Pol oscillator, each lane's end state and step
// counts those of the scalar integrator on the same system, to the round-off
// of the controller's power (libmvec's error^(-1/5), within an ulp of
// std::pow's); the step-count limit and the step floor flagged in the lane
// at the point where the scalar integrator throws.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>

#include "bubble/merson_lanes.hpp"
#include "bubble/rk_merson.hpp"
#include "core/solver_error.hpp"

namespace sonodem {
namespace {

using simd::Lanes;
using simd::Mask;
constexpr int kWidth = simd::kWidth;

// y0'' = mu (1 - y0^2) y0' - y0: relaxation oscillations that make the
// controller shrink and grow its step by orders of magnitude once per cycle.
template <class T>
struct VanDerPol {
  T mu;
  std::array<T, 2> derivative(const T& /*tau*/, const std::array<T, 2>& y) const {
    return {y[1], mu * (1.0 - y[0] * y[0]) * y[1] - y[0]};
  }
  auto admissible(const std::array<T, 2>& y) const { return y[0] == y[0]; }  // not NaN
};

struct ScalarRun {
  OdeState<2> y;
  std::int64_t accepted = 0;
  std::int64_t rejected = 0;
  double next_step = 0;
  std::string error;  // SolverError message, if it threw
};

ScalarRun run_scalar(double mu, OdeState<2> y, const MersonSettings& settings, double duration) {
  MersonIntegrator<2> integrator(settings, {2.0, 2.0}, {{{"x", "-"}, {"v", "-"}}});
  ScalarRun r;
  try {
    integrator.advance(VanDerPol<double>{mu}, y, duration, 0.0, [](double, const OdeState<2>&) { return true; });
  } catch (const SolverError& e) {
    r.error = e.what();
  }
  r.y = y;
  r.accepted = integrator.statistics().accepted;
  r.rejected = integrator.statistics().rejected;
  r.next_step = integrator.next_step_s();
  return r;
}

struct LaneEnd {
  std::array<OdeState<2>, kWidth> y;
  std::array<double, kWidth> accepted, rejected, next_step;
  std::array<int, kWidth> outcome;  // 0 running, 1 finished, 2 count exceeded, 3 below floor
};

LaneEnd run_lanes(const std::array<double, kWidth>& mu, const std::array<OdeState<2>, kWidth>& y0,
                  const MersonSettings& settings, double duration) {
  MersonLanes<2> s;
  for (int j = 0; j < kWidth; ++j) {
    s.y[0][j] = y0[j][0];
    s.y[1][j] = y0[j][1];
  }
  s.step = std::clamp(settings.initial_step_s, settings.min_step_s, settings.max_step_s);
  const VanDerPol<Lanes> system{Lanes([&](auto j) { return mu[j]; })};
  const MersonLaneControl control{settings.relative_tolerance, settings.min_step_s, settings.max_step_s,
                                  static_cast<double>(settings.max_step_count), duration};
  LaneEnd end{};
  Mask active(true);
  for (int iteration = 0; simd::stdx::any_of(active) && iteration < 10'000'000; ++iteration) {
    const MersonLaneIteration it = merson_lanes_iterate(system, s, active, control, {2.0, 2.0});
    for (int j = 0; j < kWidth; ++j) {
      if (!active[j]) continue;
      const int outcome = it.finished[j] ? 1 : it.count_exceeded[j] ? 2 : it.below_floor[j] ? 3 : 0;
      if (outcome == 0) continue;
      end.outcome[j] = outcome;
      active[j] = false;
    }
  }
  for (int j = 0; j < kWidth; ++j) {
    end.y[j] = {s.y[0][j], s.y[1][j]};
    end.accepted[j] = s.accepted[j];
    end.rejected[j] = s.rejected[j];
    end.next_step[j] = s.step[j];
  }
  return end;
}

std::array<double, kWidth> spread(double lo, double hi) {
  std::array<double, kWidth> v;
  for (int j = 0; j < kWidth; ++j) v[j] = kWidth == 1 ? lo : lo * std::pow(hi / lo, double(j) / (kWidth - 1));
  return v;
}

TEST(MersonLanes, EachLaneIsTheScalarIntegratorOnItsOwnSystem) {
  MersonSettings settings;
  settings.relative_tolerance = 1e-8;
  settings.initial_step_s = 1e-3;
  settings.min_step_s = 1e-14;
  settings.max_step_s = 0.5;
  const std::array<double, kWidth> mu = spread(0.3, 30.0);
  std::array<OdeState<2>, kWidth> y0;
  for (int j = 0; j < kWidth; ++j) y0[j] = {2.0 - 0.1 * j, 0.05 * j};
  const double duration = 20.0;
  const LaneEnd lanes = run_lanes(mu, y0, settings, duration);
  for (int j = 0; j < kWidth; ++j) {
    const ScalarRun scalar = run_scalar(mu[j], y0[j], settings, duration);
    ASSERT_TRUE(scalar.error.empty()) << scalar.error;
    EXPECT_EQ(lanes.outcome[j], 1) << "lane " << j;
    // Hundreds to thousands of steps; the same accept/reject decisions
    // (an ulp in the step's growth could flip a borderline one).
    EXPECT_GT(scalar.accepted, 100) << "lane " << j;
    EXPECT_NEAR(lanes.accepted[j], double(scalar.accepted), 1.0) << "lane " << j << ", mu " << mu[j];
    EXPECT_NEAR(lanes.rejected[j], double(scalar.rejected), 1.0) << "lane " << j << ", mu " << mu[j];
    // The end states agree far inside the tolerance (a global error of
    // order 1e-6 here): only rounding separates the two.
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(lanes.y[j][i], scalar.y[i], 1e-9) << "lane " << j << ", component " << i;
    }
    // The step proposal follows the error estimate, a difference of nearly
    // equal stage values whose relative rounding it inherits (up to 3e-6
    // seen with AVX2's four lanes): agreement to 1e-4, not to round-off.
    EXPECT_NEAR(lanes.next_step[j], scalar.next_step, 1e-4 * scalar.next_step) << "lane " << j;
  }
}

TEST(MersonLanes, TheCountLimitAndTheStepFloorAreFlaggedWhereTheScalarIntegratorThrows) {
  const std::array<double, kWidth> mu = spread(0.3, 30.0);
  std::array<OdeState<2>, kWidth> y0;
  for (int j = 0; j < kWidth; ++j) y0[j] = {2.0, 0.0};
  {
    MersonSettings settings;
    settings.initial_step_s = 1e-3;
    settings.min_step_s = 1e-14;
    settings.max_step_s = 0.5;
    settings.max_step_count = 60;  // far too few for 20 time units
    const LaneEnd lanes = run_lanes(mu, y0, settings, 20.0);
    for (int j = 0; j < kWidth; ++j) {
      const ScalarRun scalar = run_scalar(mu[j], y0[j], settings, 20.0);
      ASSERT_NE(scalar.error.find("max_step_count"), std::string::npos) << scalar.error;
      EXPECT_EQ(lanes.outcome[j], 2) << "lane " << j;
      EXPECT_EQ(lanes.accepted[j] + lanes.rejected[j], 60.0) << "lane " << j;
      EXPECT_EQ(lanes.accepted[j], double(scalar.accepted)) << "lane " << j;
    }
  }
  {
    // A floor above the steps the stiff lanes need: they fail there, the
    // gentle ones (mu below ~3) finish, lane by lane as the scalar run does.
    MersonSettings settings;
    settings.initial_step_s = 1e-2;
    settings.min_step_s = 2e-2;
    settings.max_step_s = 0.5;
    const LaneEnd lanes = run_lanes(mu, y0, settings, 20.0);
    int floors = 0;
    for (int j = 0; j < kWidth; ++j) {
      const ScalarRun scalar = run_scalar(mu[j], y0[j], settings, 20.0);
      const bool scalar_floor = scalar.error.find("min_step_s") != std::string::npos;
      EXPECT_EQ(lanes.outcome[j], scalar_floor ? 3 : 1) << "lane " << j << ", mu " << mu[j] << ": " << scalar.error;
      floors += scalar_floor;
    }
    EXPECT_GT(floors, 0);
    EXPECT_LT(floors, kWidth);
  }
}

}  // namespace
}  // namespace sonodem
