// Hard cases of the JKR contact (docs/physics.md section 4), issue 6: a
// bonded triangle vibrating for a million steps, contacts that toggle every
// step, and repeated make-and-break. Each test asserts something that can
// fail: the energy of the stable branch kept with no drift, the hysteresis
// rules and the laws' force bounds, the JKR loop energy lost at each break.
//
// References are written out here (the JKR stable branch and its potential
// in closed form), not taken from the solver. Every tolerance is stated next
// to its check with its reason.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "dem/contact/contact_laws.hpp"
#include "dem/contact/pair_properties.hpp"
#include "dem/dem_system.hpp"
#include "support/dem_paper_material.hpp"
#include "support/dem_system_checks.hpp"
#include "support/wall_clock.hpp"

namespace sonodem {
namespace {

namespace d = dem;
using test_support::all_finite;
using test_support::Clock;
using test_support::kR;
using test_support::material;
using test_support::momentum;
using test_support::momentum_scale;
using test_support::no_body_force;
using test_support::rayleigh_time;
using test_support::seconds_since;
using test_support::sphere_mass;
constexpr double kPi = std::numbers::pi;

// The JKR stable branch as a function of the contact radius a (docs/physics.md
// section 4), and its potential U with P = dU/d(delta), U = 0 where the
// contact forms (delta = 0): integrating P delta'(a) in closed form,
//   U(a) = 8 E* a^5 / (15 R*^2) - (8 / (3 R*)) sqrt(pi gamma E*) a^(7/2) + 2 pi gamma a^2 - U(a(0)).
struct JkrBranch {
  double e, r, gamma;
  double overlap(double a) const { return a * a / r - std::sqrt(4 * kPi * gamma * a / e); }
  double force(double a) const { return 4 * e * a * a * a / (3 * r) - 4 * std::sqrt(kPi * gamma * e * a * a * a); }
  double raw_potential(double a) const {
    return 8 * e * std::pow(a, 5) / (15 * r * r) - 8 / (3 * r) * std::sqrt(kPi * gamma * e) * std::pow(a, 3.5) +
           2 * kPi * gamma * a * a;
  }
  double a0() const { return std::cbrt(9 * kPi * gamma * r * r / e); }
  double a_break() const { return a0() / std::pow(6.0, 2.0 / 3.0); }
  double a_form() const { return std::cbrt(4 * kPi * gamma * r * r / e); }  // delta = 0
  // a on the stable branch (a >= a_break, where delta(a) increases) by bisection.
  double radius(double delta) const {
    double lo = a_break(), hi = a0();
    while (overlap(hi) < delta) hi *= 2;
    for (int i = 0; i < 100; ++i) {
      const double mid = 0.5 * (lo + hi);
      (overlap(mid) < delta ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }
  double potential(double delta) const { return raw_potential(radius(delta)) - raw_potential(a_form()); }
};

// Kinetic energy plus the JKR potential of every bonded pair.
double jkr_energy(const d::DemSystem& sys, const JkrBranch& branch) {
  double e = sys.kinetic_energy_j();
  const auto& q = sys.particles();
  for (const auto& pair : sys.neighbours().pairs()) {
    if (!pair.history.bonded) continue;
    const double delta = q.radius_m[pair.i] + q.radius_m[pair.j] - (q.position_m[pair.i] - q.position_m[pair.j]).norm();
    e += branch.potential(delta);
  }
  return e;
}

TEST(HardCasesDem, MillionStepsOfAVibratingJkrBondKeepTheEnergy) {
  // Three particles in a triangle of JKR bonds (gamma = 0.2) at the
  // zero-load spacing, set vibrating with random velocities of zero total
  // momentum (vibration energy ~ 1/4 of what breaks a bond), 1e6 steps at
  // 0.1 T_R (about 6e3 vibration periods). The JKR force on the stable
  // branch is conservative, so velocity Verlet keeps K + U up to a bounded
  // O((w dt)^2) oscillation with no drift; the bonds must all hold.
  const double gamma = 0.2;
  const d::Material m = material(gamma);
  const double mass = sphere_mass();
  const d::PairProperties pair = d::make_pair_properties(kR, kR, mass, mass, m, m);
  const JkrBranch branch{pair.effective_modulus_pa, pair.effective_radius_m, gamma};
  // The closed forms agree with the solver's pair scales (1e-9 relative).
  ASSERT_NEAR(branch.overlap(branch.a0()) / pair.jkr_zero_load_overlap_m, 1.0, 1e-9);
  ASSERT_NEAR(branch.overlap(branch.a_break()) / pair.jkr_break_overlap_m, 1.0, 1e-9);
  const double spacing = 2 * kR - pair.jkr_zero_load_overlap_m;
  d::ParticleArrays p;
  const double h = spacing * std::sqrt(3.0) / 2;
  const std::vector<Eigen::Vector3d> corners = {{-spacing / 2, -h / 3, 0}, {spacing / 2, -h / 3, 0}, {0, 2 * h / 3, 0}};
  // The energy of a bond from the bottom of its well to its break point.
  const double well = branch.potential(pair.jkr_zero_load_overlap_m);
  const double depth = branch.potential(pair.jkr_break_overlap_m) - well;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> v(3);
  for (auto& x : v) x = Eigen::Vector3d(u(rng), u(rng), u(rng));
  const Eigen::Vector3d mean = (v[0] + v[1] + v[2]) / 3;
  double k_raw = 0;
  for (auto& x : v) {
    x -= mean;
    k_raw += 0.5 * mass * x.squaredNorm();
  }
  const double scale = std::sqrt(0.25 * depth / k_raw);
  for (int k = 0; k < 3; ++k) p.add(corners[k], scale * v[k], Eigen::Vector3d::Zero(), kR, m.density_kg_m3, 0);
  d::DemSettings settings;
  settings.time_step_s = 0.1 * rayleigh_time();
  settings.skin_m = 0.2 * kR;
  d::DemSystem sys(p, m, settings, -2 * pair.jkr_break_overlap_m);
  sys.initialise<d::JkrNormal, d::NoTangential>(no_body_force);
  ASSERT_EQ(sys.bonded_pairs().size(), 3u);
  const double e0 = jkr_energy(sys, branch);
  const double vibration = e0 - 3 * well;  // energy above the bottom of the wells
  const Eigen::Vector3d p0 = momentum(sys);
  const double p_scale = momentum_scale(sys);
  double worst = 0, first_mean = 0, last_mean = 0;
  int first_n = 0, last_n = 0;
  const int steps = 1000000, every = 1000;
  const auto start = Clock::now();
  for (int k = 1; k <= steps; ++k) {
    sys.step<d::JkrNormal, d::NoTangential>(no_body_force);
    if (k % every != 0) continue;
    const double de = (jkr_energy(sys, branch) - e0) / vibration;
    worst = std::max(worst, std::abs(de));
    if (k <= steps / 10) first_mean += de, ++first_n;
    if (k > steps - steps / 10) last_mean += de, ++last_n;
  }
  const double wall = seconds_since(start);
  first_mean /= first_n;
  last_mean /= last_n;
  ASSERT_TRUE(all_finite(sys));
  std::printf("  1e6 steps: vibration energy %.3g J (bond depth %.3g J), max |dE| %.3g, mean first/last tenth "
              "%.3g / %.3g of it, %.2f s\n",
              vibration, depth, worst, first_mean, last_mean, wall);
  EXPECT_EQ(sys.bonded_pairs().size(), 3u);  // nothing broke
  // Verlet's bounded error: (w dt)^2 / 8 ~ 2e-4 of the vibration energy at
  // ~160 steps per period (measured 1.2e-4): bound 1e-3. Drift: the means
  // over the first and last tenth agree to 1e-5 of it (measured 7e-7; a
  // drift of 1e-11 per step would show 1e-5).
  EXPECT_LT(worst, 1e-3);
  EXPECT_NEAR(last_mean, first_mean, 1e-5);
  EXPECT_LT((momentum(sys) - p0).norm(), 1e-12 * p_scale);  // pairwise forces: rounding only
  EXPECT_LT(wall, 20.0);
}

TEST(HardCasesDem, ContactTogglingEveryStepKeepsTheLawsFiniteAndConsistent) {
  // The contact laws driven directly with an overlap that crosses the
  // contact point every step, and JKR's break point every step, with a
  // tangential displacement that reverses every step: the history
  // bookkeeping (form at delta >= 0, hold to delta_f, reset on break,
  // tangential history reset with it) must keep every force finite and
  // bounded by the law's own limits.
  const d::Material m = material(0.2);
  const double mass = sphere_mass();
  const d::PairProperties pair = d::make_pair_properties(kR, kR, mass, mass, m, m);
  const double eps = 1e-3 * pair.jkr_zero_load_overlap_m;
  const Eigen::Vector3d n(1, 0, 0);
  // JKR force bounds on the stable branch between delta_f and 2 delta_0:
  // P >= -P_c (the minimum of the curve) and P <= P(2 delta_0).
  d::ContactHistory probe;
  const double p_top = d::JkrNormal::evaluate(pair, 2 * pair.jkr_zero_load_overlap_m, probe).force_n;
  struct Pattern {
    const char* label;
    std::function<double(int)> overlap;
  };
  const std::vector<Pattern> patterns = {
      {"around contact", [&](int k) { return k % 2 ? eps : -eps; }},
      {"exactly 0 and -0", [&](int k) { return k % 2 ? 0.0 : -0.0; }},
      {"around the break point",
       [&](int k) { return k % 4 == 0 ? eps : (k % 2 ? pair.jkr_break_overlap_m - eps : pair.jkr_break_overlap_m + eps); }},
      {"deep and apart", [&](int k) { return k % 2 ? 2 * pair.jkr_zero_load_overlap_m : -1e-6; }},
  };
  for (const auto& pattern : patterns) {
    d::ContactHistory jkr, hertz;
    int formed = 0, broken = 0;
    bool was_bonded = false;
    double t_max = 0;
    for (int k = 0; k < 100000; ++k) {
      const double delta = pattern.overlap(k);
      const bool bonded_before = jkr.bonded;
      const d::NormalResult normal = d::JkrNormal::evaluate(pair, delta, jkr);
      ASSERT_TRUE(std::isfinite(normal.force_n) && std::isfinite(normal.contact_radius_m)) << pattern.label << " " << k;
      // Hysteresis rule: forms only at delta >= 0; once formed, holds down to delta_f.
      const bool expect_bonded = bonded_before ? delta >= pair.jkr_break_overlap_m : delta >= 0.0;
      ASSERT_EQ(normal.in_contact, expect_bonded) << pattern.label << " " << k << " delta " << delta;
      if (normal.in_contact) {
        ASSERT_GE(normal.force_n, -pair.jkr_pull_off_force_n * (1 + 1e-9)) << pattern.label << " " << k;
        ASSERT_LE(normal.force_n, p_top * (1 + 1e-9)) << pattern.label << " " << k;
        // Tangential: a displacement reversing every step, 10% of a0.
        const Eigen::Vector3d dd(0, (k % 2 ? 1 : -1) * 0.1 * pair.jkr_zero_load_radius_m, 0);
        const Eigen::Vector3d t = d::ThorntonYinTangential::update<d::JkrNormal>(pair, normal, n, dd, jkr);
        jkr.normal_force_n = normal.force_n;
        jkr.contact_radius_m = normal.contact_radius_m;
        ASSERT_TRUE(t.allFinite()) << pattern.label << " " << k;
        // Never beyond the sliding limit eta (P + 2 P_c) (rounding 1e-9).
        const double limit = pair.friction_coefficient * d::JkrNormal::sliding_normal_load_n(pair, normal.force_n);
        ASSERT_LE(t.norm(), limit * (1 + 1e-9) + 1e-30) << pattern.label << " " << k;
        t_max = std::max(t_max, t.norm());
      } else {
        // A broken contact forgets everything (the next one starts fresh).
        ASSERT_EQ(jkr.tangential_force_n.norm(), 0.0) << pattern.label << " " << k;
      }
      if (normal.in_contact && !was_bonded) ++formed;
      if (!normal.in_contact && was_bonded) ++broken;
      was_bonded = normal.in_contact;
      // Hertz on the same sequence: repulsive only, zero apart.
      const d::NormalResult h = d::HertzNormal::evaluate(pair, delta, hertz);
      ASSERT_TRUE(std::isfinite(h.force_n)) << pattern.label << " " << k;
      ASSERT_GE(h.force_n, 0.0) << pattern.label << " " << k;
      if (delta <= 0) {
        ASSERT_EQ(h.force_n, 0.0) << pattern.label << " " << k;
      }
    }
    std::printf("  %s: JKR contact formed %d and broke %d times, max |T| %.3g N\n", pattern.label, formed, broken,
                t_max);
    if (std::string(pattern.label) == "around the break point" || std::string(pattern.label) == "deep and apart") {
      EXPECT_GE(broken, 20000) << pattern.label;  // the break really toggles
    }
  }
}

TEST(HardCasesDem, RepeatedMakeAndBreakLosesExactlyTheJkrLoopEnergy) {
  // Two particles, each held by a soft harmonic trap centred where the pair
  // just touches, start apart at rest with about 30 loop energies between
  // them (gamma = 0.2): they meet, bond, rebound past delta_f and break, the
  // traps bring them back, and so on, until the pair has too little energy
  // left and stays bonded. Each break loses the bond's energy at delta_f,
  // U(delta_f) = W (the JKR loop; forming at delta = 0 loses nothing), so
  //   K + U_trap + U_bonds = E0 - breaks x W,
  // never more: the hysteresis bookkeeping (form, hold, break, reset) is
  // checked against the energy it must dissipate.
  const double gamma = 0.2;
  const d::Material m = material(gamma);
  const double mass = sphere_mass();
  const d::PairProperties pair = d::make_pair_properties(kR, kR, mass, mass, m, m);
  const JkrBranch branch{pair.effective_modulus_pa, pair.effective_radius_m, gamma};
  const double loop = branch.potential(pair.jkr_break_overlap_m);  // W
  // The same W as the loop integral of docs/physics.md's curve (Simpson, 1e-6).
  {
    const int n = 20000;
    const double a_lo = branch.a_break(), a_hi = branch.a_form(), h = (a_hi - a_lo) / n;
    auto f = [&](double a) {
      return -branch.force(a) * (2 * a / branch.r - 0.5 * std::sqrt(4 * kPi * gamma / (branch.e * a)));
    };
    double sum = f(a_lo) + f(a_hi);
    for (int k = 1; k < n; ++k) sum += (k % 2 ? 4 : 2) * f(a_lo + k * h);
    ASSERT_NEAR(sum * h / 3 / loop, 1.0, 1e-6);
  }
  // Traps: period 2000 steps at 0.1 T_R, ~12x slower than the bond's own
  // vibration, so a collision is over long before the trap turns it round.
  const double dt = 0.1 * rayleigh_time();
  const double w_trap = 2 * kPi / (2000 * dt), k_trap = mass * w_trap * w_trap;
  const std::vector<Eigen::Vector3d> centres = {{-kR, 0, 0}, {kR, 0, 0}};
  auto trap = [&](std::size_t k, const Eigen::Vector3d& x, const Eigen::Vector3d&, const Eigen::Vector3d&, double,
                  Eigen::Vector3d& force, Eigen::Vector3d&) { force += -k_trap * (x - centres[k]); };
  // Each particle x0 outwards: E0 = k x0^2 = 30 W.
  const double x0 = std::sqrt(30 * loop / k_trap);
  d::ParticleArrays p;
  p.add(centres[0] - Eigen::Vector3d(x0, 0, 0), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), kR, 2600, 0);
  p.add(centres[1] + Eigen::Vector3d(x0, 0, 0), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), kR, 2600, 0);
  d::DemSettings settings;
  settings.time_step_s = dt;
  settings.skin_m = 0.2 * kR;
  d::DemSystem sys(p, m, settings, -2 * pair.jkr_break_overlap_m);
  auto energy = [&] {
    double e = jkr_energy(sys, branch);
    const auto& x = sys.particles().position_m;
    for (std::size_t k = 0; k < 2; ++k) e += 0.5 * k_trap * (x[k] - centres[k]).squaredNorm();
    return e;
  };
  sys.initialise<d::JkrNormal, d::NoTangential>(trap);
  const double e0 = energy();
  // A force jump dF at an event (-8/9 P_c when the contact forms at
  // delta = 0, +5/9 P_c when it breaks at delta_f) lands on a step
  // boundary, not at the crossing: Verlet's energy error from it is at
  // most |dF| |v_rel| dt. Summed over the events, that is the budget the
  // bookkeeping must meet (plus 1e-3 E0 for the smooth O((w dt)^2) part).
  double budget = 1e-3 * e0;
  int breaks = 0, forms = 0;
  bool bonded = false;
  double worst_gain = 0, worst_error = 0;
  const auto start = Clock::now();
  for (int k = 0; k < 200000; ++k) {
    sys.step<d::JkrNormal, d::NoTangential>(trap);
    const bool now = !sys.bonded_pairs().empty();
    const double v_rel = (sys.particles().velocity_m_s[1] - sys.particles().velocity_m_s[0]).norm();
    if (now && !bonded) ++forms, budget += 8.0 / 9.0 * pair.jkr_pull_off_force_n * v_rel * dt;
    if (!now && bonded) ++breaks, budget += 5.0 / 9.0 * pair.jkr_pull_off_force_n * v_rel * dt;
    const bool event = now != bonded;
    bonded = now;
    if (k % 5 == 0 || event) {
      const double e = energy();
      worst_gain = std::max(worst_gain, (e - e0) / e0);
      worst_error = std::max(worst_error, std::abs(e - (e0 - breaks * loop)) / budget);
    }
  }
  ASSERT_TRUE(all_finite(sys));
  std::printf("  trap: formed %d, broke %d times; W = %.4g J, E0 = %.4g J = %.1f W; E_end = %.6g J, E0 - n W = "
              "%.6g J; budget %.3g E0; worst gain %.3g E0, worst bookkeeping error %.3g of the budget, %.2f s\n",
              forms, breaks, loop, e0, e0 / loop, energy(), e0 - breaks * loop, budget / e0, worst_gain, worst_error,
              seconds_since(start));
  // It toggled many times and ended captured (less than W left).
  EXPECT_GE(breaks, 10);
  EXPECT_TRUE(bonded);
  EXPECT_EQ(forms, breaks + 1);
  // The loss is n W within the event budget (measured 0.47 of it), and the
  // energy never rose by more than 1e-2 E0 over its start (measured 3.8e-3:
  // the formation jump's share of the budget, 0.24 E0 in all).
  EXPECT_LT(worst_error, 1.0);
  EXPECT_LT(worst_gain, 1e-2);
}

}  // namespace
}  // namespace sonodem
