// Physics tests of the DEM contact laws (docs/physics.md section 4).
//
// Every check compares with something the contact code does not compute
// itself: the pair properties and scales written out by hand here, the
// parametric JKR curve a -> (delta(a), P(a)), the closed-form Hertz and DMT
// laws, the Savkoor-Briggs radius, and the Mindlin-Deresiewicz loading
// curve and hysteresis loss derived in this file. Each tolerance is stated
// next to its check, with the reason for its size.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

#include "dem/contact/contact_laws.hpp"
#include "dem/contact/pair_properties.hpp"

namespace sonodem::dem {
namespace {

constexpr double kPi = std::numbers::pi;

// The paper's particles (docs/physics.md section 1): R = 5 um, E = 450 GPa,
// nu = 0.185, rho = 2600 kg/m3, eta = 0.3, gamma = 0.2 J/m2.
constexpr double kRadius = 5e-6;
constexpr double kE = 450e9;
constexpr double kNu = 0.185;
constexpr double kRho = 2600.0;

Material paper_material(double gamma = 0.2, double eta = 0.3) {
  Material m;
  m.youngs_modulus_pa = kE;
  m.poisson_ratio = kNu;
  m.density_kg_m3 = kRho;
  m.surface_energy_j_m2 = gamma;
  m.friction_coefficient = eta;
  return m;
}

double sphere_mass(double r) { return kRho * 4.0 / 3.0 * kPi * r * r * r; }

PairProperties paper_pair(double gamma = 0.2, double eta = 0.3) {
  const Material m = paper_material(gamma, eta);
  return make_pair_properties(kRadius, kRadius, sphere_mass(kRadius), sphere_mass(kRadius), m, m);
}

// Hand values for two equal paper particles: R* = R/2,
// E* = E / (2 (1 - nu^2)), G* = E / (4 (2 - nu)(1 + nu)).
constexpr double kRStar = kRadius / 2.0;
const double kEStar = kE / (2.0 * (1.0 - kNu * kNu));
const double kGStar = kE / (4.0 * (2.0 - kNu) * (1.0 + kNu));

// ---- Independent JKR curve (docs/physics.md): parametric in the contact radius.
double jkr_delta_of_a(double a, double gamma) {
  return a * a / kRStar - std::sqrt(4.0 * kPi * gamma * a / kEStar);
}
double jkr_force_of_a(double a, double gamma) {
  return 4.0 * kEStar * a * a * a / (3.0 * kRStar) - 4.0 * std::sqrt(kPi * gamma * kEStar * a * a * a);
}

ContactHistory bonded_history() {
  ContactHistory h;
  h.bonded = true;
  return h;
}

// ---------------------------------------------------------------------------
// 4. Gamma convention and pair properties.

TEST(ContactLaws, GammaConventionAndPairProperties) {
  const PairProperties p = paper_pair(0.2);
  const double pc_hand = 3.0 * kPi * 0.2 * 2.5e-6;  // P_c = 3 pi gamma R*, gamma of each surface
  std::printf("paper particles, gamma = 0.2 J/m2: R* = %.6e m, E* = %.6e Pa, G* = %.6e Pa, "
              "m* = %.6e kg\n  P_c = 3 pi gamma R* = %.9e N (JKR), 4 pi gamma R* = %.9e N (DMT)\n"
              "  a0 = %.6e m, delta0 = %.6e m, delta_f = %.6e m\n",
              p.effective_radius_m, p.effective_modulus_pa, p.effective_shear_modulus_pa,
              p.effective_mass_kg, p.jkr_pull_off_force_n, p.dmt_pull_off_force_n,
              p.jkr_zero_load_radius_m, p.jkr_zero_load_overlap_m, p.jkr_break_overlap_m);
  // Hand values are the same algebra written differently: agreement to
  // rounding, 1e-14 relative.
  constexpr double tol = 1e-14;
  EXPECT_NEAR(pc_hand, 4.71238898038469e-6, 1e-19);  // the number itself, 3 pi 0.2 2.5e-6
  EXPECT_NEAR(p.jkr_pull_off_force_n / pc_hand, 1.0, tol);
  EXPECT_NEAR(p.dmt_pull_off_force_n / (4.0 * kPi * 0.2 * 2.5e-6), 1.0, tol);
  EXPECT_NEAR(p.effective_radius_m / 2.5e-6, 1.0, tol);
  EXPECT_NEAR(p.effective_modulus_pa / kEStar, 1.0, tol);
  EXPECT_NEAR(p.effective_shear_modulus_pa / kGStar, 1.0, tol);
  EXPECT_NEAR(p.effective_mass_kg / (0.5 * sphere_mass(kRadius)), 1.0, tol);
  EXPECT_NEAR(p.surface_energy_j_m2, 0.2, 1e-16);
  EXPECT_NEAR(p.friction_coefficient, 0.3, 1e-16);
  // a0^3 = 9 pi gamma R*^2 / E*; delta0 = a0^2/(3R*); delta_f = -a0^2/(2 6^(1/3) R*).
  const double a0 = std::pow(9.0 * kPi * 0.2 * kRStar * kRStar / kEStar, 1.0 / 3.0);
  EXPECT_NEAR(p.jkr_zero_load_radius_m / a0, 1.0, 1e-13);
  EXPECT_NEAR(p.jkr_zero_load_overlap_m / (a0 * a0 / (3.0 * kRStar)), 1.0, 1e-13);
  EXPECT_NEAR(p.jkr_break_overlap_m / (-a0 * a0 / (2.0 * std::pow(6.0, 1.0 / 3.0) * kRStar)), 1.0, 1e-13);
  // delta0 is the overlap of P = 0 on the parametric curve (a = a0).
  EXPECT_NEAR(jkr_force_of_a(a0, 0.2) / pc_hand, 0.0, 1e-13);
  EXPECT_NEAR(jkr_delta_of_a(a0, 0.2) / p.jkr_zero_load_overlap_m, 1.0, 1e-12);

  // A mixed pair: different radii, masses, materials.
  Material mi = paper_material(0.2, 0.3), mj = paper_material(0.8, 0.5);
  mj.youngs_modulus_pa = 70e9;
  mj.poisson_ratio = 0.33;
  const double ri = 5e-6, rj = 2e-6, mass_i = 3e-12, mass_j = 1e-12;
  const PairProperties q = make_pair_properties(ri, rj, mass_i, mass_j, mi, mj);
  EXPECT_NEAR(q.effective_radius_m / (10e-12 / 7e-6), 1.0, tol);
  EXPECT_NEAR(q.effective_mass_kg / (3e-24 / 4e-12), 1.0, tol);
  const double e_hand = 1.0 / ((1 - kNu * kNu) / kE + (1 - 0.33 * 0.33) / 70e9);
  const double g_hand = 1.0 / (2 * (2 - kNu) * (1 + kNu) / kE + 2 * (2 - 0.33) * (1 + 0.33) / 70e9);
  EXPECT_NEAR(q.effective_modulus_pa / e_hand, 1.0, tol);
  EXPECT_NEAR(q.effective_shear_modulus_pa / g_hand, 1.0, tol);
  EXPECT_NEAR(q.surface_energy_j_m2, 0.4, 1e-15);  // sqrt(0.2 * 0.8)
  EXPECT_NEAR(q.friction_coefficient, 0.3, 1e-16);

  // No adhesion: no JKR scales.
  const PairProperties z = paper_pair(0.0);
  EXPECT_EQ(z.jkr_pull_off_force_n, 0.0);
  EXPECT_EQ(z.jkr_break_overlap_m, 0.0);
  EXPECT_EQ(z.dmt_pull_off_force_n, 0.0);
}

// ---------------------------------------------------------------------------
// 1. JKR: slow pull-off under displacement control, the parametric curve,
//    the jump in on approach.
//
// With x = a/a0 the curve is delta R*/a0^2 = x^2 - (2/3) x^(1/2) and
// P/P_c = 4 (x^3 - x^(3/2)). dP/da = 0 at x^(3/2) = 1/2 (a^3 = a0^3/4):
// P = 4 (1/4 - 1/2) P_c = -P_c, at delta_min = (a0^2/R*)(2^(-4/3) - (2/3) 2^(-1/3))
// = -(a0^2/R*) 2^(-1/3)/6. d(delta)/da = 0 at x^(3/2) = 1/6: delta_f =
// -(a0^2/R*) 6^(-1/3)/2, P = 4 (1/36 - 1/6) P_c = -5/9 P_c. At delta = 0,
// x^(3/2) = 2/3 and P = 4 (4/9 - 2/3) P_c = -8/9 P_c.

TEST(ContactLaws, JkrSlowPullOff) {
  const PairProperties p = paper_pair(0.2);
  const double pc = 3.0 * kPi * 0.2 * kRStar;
  const double a0 = std::cbrt(9.0 * kPi * 0.2 * kRStar * kRStar / kEStar);
  const double scale = a0 * a0 / kRStar;
  const double delta0 = scale / 3.0;
  const double delta_f = -scale / (2.0 * std::cbrt(6.0));
  const double delta_min = -scale / (6.0 * std::cbrt(2.0));

  ContactHistory h = bonded_history();
  // At delta0 the force is zero (to rounding of the P_c-sized terms).
  NormalResult r = JkrNormal::evaluate(p, delta0, h);
  EXPECT_TRUE(r.in_contact);
  EXPECT_NEAR(r.force_n / pc, 0.0, 1e-12);
  EXPECT_NEAR(r.contact_radius_m / a0, 1.0, 1e-12);

  // Sweep down from delta0 to delta_f in N equal steps (the last sample is
  // delta_f itself), then one step more.
  const int n = 20000;
  const double step = (delta0 - delta_f) / n;
  double f_min = 1e300, delta_at_min = 0.0, f_last = 0.0;
  bool stayed_bonded = true;
  for (int k = 0; k <= n; ++k) {
    const double delta = k == n ? p.jkr_break_overlap_m : delta0 - k * step;
    r = JkrNormal::evaluate(p, delta, h);
    stayed_bonded = stayed_bonded && r.in_contact && h.bonded;
    if (r.force_n < f_min) {
      f_min = r.force_n;
      delta_at_min = delta;
    }
    f_last = r.force_n;
  }
  std::printf("JKR pull-off sweep: min P/P_c = %.12f at delta/delta_min = %.6f; at delta_f P/P_c = %.12f\n",
              f_min / pc, delta_at_min / delta_min, f_last / pc);
  EXPECT_TRUE(stayed_bonded) << "the contact must hold in tension down to delta_f";
  // Minimum -P_c: the sampled minimum of a smooth curve misses the true one
  // by ~ (1/2) P'' (step/2)^2 ~ 2e-9 P_c here; 1e-6 relative as asked.
  EXPECT_NEAR(f_min / pc, -1.0, 1e-6);
  EXPECT_NEAR(delta_at_min, delta_min, step);
  // At delta_f: -5/9 P_c (1e-6 relative: the root is double there, so the
  // solve is only sqrt(eps)-conditioned; it comes out ~1e-8 or better).
  EXPECT_NEAR(f_last / (5.0 / 9.0 * pc), -1.0, 1e-6);
  // The code's delta_f is the analytic one (1e-13 relative).
  EXPECT_NEAR(p.jkr_break_overlap_m / delta_f, 1.0, 1e-13);

  // One ulp below delta_f it breaks, and the history is reset.
  h.tangential_force_n = Eigen::Vector3d(1e-7, 0, 0);
  h.tangential_mode = 2;
  h.peeling_done = true;
  r = JkrNormal::evaluate(p, std::nextafter(p.jkr_break_overlap_m, -1.0), h);
  EXPECT_FALSE(r.in_contact);
  EXPECT_EQ(r.force_n, 0.0);
  EXPECT_FALSE(h.bonded);
  EXPECT_EQ(h.tangential_force_n.norm(), 0.0);
  EXPECT_EQ(h.tangential_mode, 0);
  EXPECT_FALSE(h.peeling_done);
  // Broken, back inside delta_f (but delta < 0): nothing (hysteresis).
  r = JkrNormal::evaluate(p, 0.5 * delta_f, h);
  EXPECT_FALSE(r.in_contact);
  EXPECT_EQ(r.force_n, 0.0);

  // Also a coarse sweep crosses delta_f: bonded at the last sample >= delta_f,
  // broken at the first one below.
  ContactHistory h2 = bonded_history();
  bool broke_right = true;
  for (int k = 0; k < 1000; ++k) {
    const double delta = delta0 - k * (delta0 - delta_f) / 777.7;
    r = JkrNormal::evaluate(p, delta, h2);
    broke_right = broke_right && (r.in_contact == (delta >= delta_f));
    if (!r.in_contact) break;
  }
  EXPECT_TRUE(broke_right);
}

TEST(ContactLaws, JkrMatchesParametricCurve) {
  for (double gamma : {0.2, 2.0}) {
    const PairProperties p = paper_pair(gamma);
    const double pc = 3.0 * kPi * gamma * kRStar;
    const double a0 = std::cbrt(9.0 * kPi * gamma * kRStar * kRStar / kEStar);
    const double a_f = a0 * std::pow(6.0, -2.0 / 3.0);
    // Radii from just above the break radius (1e-3: away from the double
    // root, where P(delta) has infinite slope and no solver can give 1e-9)
    // to 30 a0 (a compressed contact, P ~ 1e5 P_c), geometrically spaced.
    const int n = 400;
    ContactHistory warm = bonded_history();
    double worst_p = 0, worst_a = 0;
    for (int k = 0; k <= n; ++k) {
      const double a = a_f * (1.0 + 1e-3) * std::pow(30.0 * a0 / (a_f * (1.0 + 1e-3)), double(k) / n);
      const double delta = jkr_delta_of_a(a, gamma);
      const double force = jkr_force_of_a(a, gamma);
      // Cold start (a new bonded history) and warm start (the previous sample).
      ContactHistory cold = bonded_history();
      for (ContactHistory* h : {&cold, &warm}) {
        const NormalResult r = JkrNormal::evaluate(p, delta, *h);
        ASSERT_TRUE(r.in_contact);
        // 1e-9 relative to max(|P|, P_c) (P passes through 0 at a0).
        worst_p = std::max(worst_p, std::abs(r.force_n - force) / std::max(std::abs(force), pc));
        worst_a = std::max(worst_a, std::abs(r.contact_radius_m - a) / a);
      }
      // The exposed helpers agree with the curve too.
      EXPECT_NEAR(jkr_contact_radius(p, delta) / a, 1.0, 1e-9);
      EXPECT_NEAR(jkr_overlap_from_radius(p, a) / delta, 1.0, 1e-9);
      EXPECT_NEAR((jkr_force_from_radius(p, a) - force) / std::max(std::abs(force), pc), 0.0, 1e-9);
    }
    std::printf("JKR gamma %.1f: worst |dP|/max(|P|,P_c) = %.2e, worst |da|/a = %.2e over %d points\n",
                gamma, worst_p, worst_a, 2 * (n + 1));
    EXPECT_LT(worst_p, 1e-9);
    EXPECT_LT(worst_a, 1e-9);
  }
}

// Warm starts from anywhere on the stable branch, to anywhere on it: the
// returned radius solves the test's own overlap equation (residual 1e-12
// of a0^2/R*) on the stable branch (a >= a_f), and P follows from it.
TEST(ContactLaws, JkrSolverFromAnyWarmStart) {
  const PairProperties p = paper_pair(0.2);
  const double pc = 3.0 * kPi * 0.2 * kRStar;
  const double a0 = p.jkr_zero_load_radius_m;
  const double scale = a0 * a0 / kRStar;
  const double a_f = a0 * std::pow(6.0, -2.0 / 3.0);
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto random_overlap = [&] {
    const double u = unit(rng);
    if (u < 0.1) return p.jkr_break_overlap_m * (1.0 - 1e-12 * unit(rng));  // at the break point
    if (u < 0.2) return p.jkr_break_overlap_m * (1.0 - 1e-4 * unit(rng));   // near it
    return p.jkr_break_overlap_m + (20.0 * scale) * std::pow(unit(rng), 2);
  };
  double worst_residual = 0.0, worst_force = 0.0;
  for (int k = 0; k < 20000; ++k) {
    ContactHistory h = bonded_history();
    JkrNormal::evaluate(p, random_overlap(), h);  // the warm start
    const double delta = random_overlap();
    const NormalResult r = JkrNormal::evaluate(p, delta, h);
    ASSERT_TRUE(r.in_contact);
    ASSERT_GE(r.contact_radius_m, a_f * (1.0 - 1e-12));
    worst_residual = std::max(worst_residual, std::abs(jkr_delta_of_a(r.contact_radius_m, 0.2) - delta) / scale);
    worst_force = std::max(worst_force, std::abs(r.force_n - jkr_force_of_a(r.contact_radius_m, 0.2)) / pc);
  }
  EXPECT_LT(worst_residual, 1e-12);
  EXPECT_LT(worst_force, 1e-12);
  // A NaN overlap gives a NaN force (never a plausible number).
  ContactHistory h = bonded_history();
  JkrNormal::evaluate(p, 1e-10, h);
  EXPECT_TRUE(std::isnan(JkrNormal::evaluate(p, std::nan(""), h).force_n));
}

TEST(ContactLaws, JkrJumpInOnApproach) {
  const PairProperties p = paper_pair(0.2);
  const double pc = 3.0 * kPi * 0.2 * kRStar;
  ContactHistory h;  // not bonded
  NormalResult r = JkrNormal::evaluate(p, -1e-12, h);
  EXPECT_FALSE(r.in_contact);
  EXPECT_EQ(r.force_n, 0.0);
  EXPECT_FALSE(h.bonded);
  r = JkrNormal::evaluate(p, p.jkr_break_overlap_m * 0.999, h);  // inside delta_f, unbonded
  EXPECT_FALSE(r.in_contact);
  EXPECT_EQ(r.force_n, 0.0);
  // delta = 0: jump in to x^(3/2) = 2/3, P = -8/9 P_c (rounding only: 1e-12).
  r = JkrNormal::evaluate(p, 0.0, h);
  EXPECT_TRUE(r.in_contact);
  EXPECT_TRUE(h.bonded);
  EXPECT_NEAR(r.force_n / pc, -8.0 / 9.0, 1e-12);
  const double a0 = p.jkr_zero_load_radius_m;
  EXPECT_NEAR(r.contact_radius_m / (a0 * std::pow(2.0 / 3.0, 2.0 / 3.0)), 1.0, 1e-12);
  ContactHistory h2;
  r = JkrNormal::evaluate(p, 1e-20, h2);  // 0+
  EXPECT_TRUE(r.in_contact);
  EXPECT_NEAR(r.force_n / pc, -8.0 / 9.0, 1e-9);
}

// ---------------------------------------------------------------------------
// 2, 3. DMT and Hertz.

TEST(ContactLaws, DmtForceAndPullOff) {
  const PairProperties p = paper_pair(0.2);
  const double fdmt = 4.0 * kPi * 0.2 * kRStar;
  ContactHistory h;
  NormalResult r = DmtNormal::evaluate(p, 0.0, h);
  EXPECT_TRUE(r.in_contact);
  EXPECT_NEAR(r.force_n / fdmt, -1.0, 1e-14);
  r = DmtNormal::evaluate(p, 1e-20, h);
  EXPECT_NEAR(r.force_n / fdmt, -1.0, 1e-12);
  for (double delta : {1e-12, 1e-10, 3.7e-9, 1e-8, 2e-7}) {
    r = DmtNormal::evaluate(p, delta, h);
    const double a = std::sqrt(kRStar * delta);
    const double expected = 4.0 * kEStar * a * a * a / (3.0 * kRStar) - fdmt;
    // 1e-13 relative to max(|P|, 4 pi gamma R*).
    EXPECT_NEAR((r.force_n - expected) / std::max(std::abs(expected), fdmt), 0.0, 1e-13) << delta;
    EXPECT_NEAR(r.contact_radius_m / a, 1.0, 1e-14);
    EXPECT_NEAR(DmtNormal::sliding_normal_load_n(p, r.force_n) / (expected + fdmt), 1.0, 1e-9);
  }
  r = DmtNormal::evaluate(p, -1e-15, h);
  EXPECT_FALSE(r.in_contact);
  EXPECT_EQ(r.force_n, 0.0);
  EXPECT_FALSE(h.bonded);
}

TEST(ContactLaws, HertzForce) {
  const PairProperties p = paper_pair(0.2);
  ContactHistory h;
  for (double delta : {1e-12, 1e-10, 3.7e-9, 1e-8, 2e-7}) {
    const NormalResult r = HertzNormal::evaluate(p, delta, h);
    const double expected = 4.0 / 3.0 * kEStar * std::sqrt(kRStar) * std::pow(delta, 1.5);
    EXPECT_TRUE(r.in_contact);
    EXPECT_NEAR(r.force_n / expected, 1.0, 1e-13) << delta;
    EXPECT_NEAR(r.contact_radius_m / std::sqrt(kRStar * delta), 1.0, 1e-14);
    EXPECT_EQ(HertzNormal::sliding_normal_load_n(p, r.force_n), r.force_n);
  }
  for (double delta : {0.0, -1e-12, -1e-6}) {
    const NormalResult r = HertzNormal::evaluate(p, delta, h);
    EXPECT_FALSE(r.in_contact);
    EXPECT_EQ(r.force_n, 0.0);
    EXPECT_FALSE(h.bonded);
  }
  // JKR with gamma = 0 is Hertz.
  const PairProperties z = paper_pair(0.0);
  ContactHistory hz;
  EXPECT_FALSE(JkrNormal::evaluate(z, -1e-12, hz).in_contact);
  EXPECT_NEAR(JkrNormal::evaluate(z, 1e-9, hz).force_n / HertzNormal::evaluate(z, 1e-9, h).force_n, 1.0,
              1e-15);
}

// ---------------------------------------------------------------------------
// 5. Thornton-Yin tangential law.
//
// Mindlin-Deresiewicz at constant P (Johnson, Contact Mechanics, 1985,
// sec. 7.2-7.3; Mindlin & Deresiewicz 1953), with the compliance
// (2-nu_i)/G_i + (2-nu_j)/G_j = 1/G* and k0 = 8 G* a:
//   monotonic loading  delta(T) = D [1 - (1 - T/(eta P'))^(2/3)],  D = 3 eta P'/(2 k0)
//   (so dT/d delta = k0 at T = 0 and full sliding at delta = D);
//   Masing unloading from (delta*, T*): delta = delta* - 2 delta_load((T* - T)/2),
//   reloading symmetric. The loop between +-T* has the area
//   W = 4 delta* T* - 8 int_0^T* delta_load(T) dT
//     = (36 (eta P')^2 / (5 k0)) {1 - (1-x)^(5/3) - (5x/6) [1 + (1-x)^(2/3)]},  x = T*/(eta P')
//   (= Johnson's eq. 7.59 form (9 mu^2 P^2/(10 a G*)) {...}); for small x,
//   W -> 2 T*^3 / (9 eta P' k0) = T*^3 / (36 a G* eta P').

struct TangentialProbe {
  Eigen::Vector3d n{0, 0, 1};
  ContactHistory h;
  NormalResult normal;
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  double position = 0.0;  // accumulated tangential displacement of i along x
  double work_by_contact = 0.0;

  template <class Normal>
  void settle(const PairProperties& p, double overlap) {
    normal = Normal::evaluate(p, overlap, h);
    force = ThorntonYinTangential::update<Normal>(p, normal, n, Eigen::Vector3d::Zero(), h);
  }
  // Moves i by dx along x (same overlap), trapezoidal work of the contact force.
  template <class Normal>
  void move(const PairProperties& p, double overlap, double dx) {
    normal = Normal::evaluate(p, overlap, h);
    const Eigen::Vector3d before = force;
    force = ThorntonYinTangential::update<Normal>(p, normal, n, Eigen::Vector3d(dx, 0, 0), h);
    work_by_contact += 0.5 * (before.x() + force.x()) * dx;
    position += dx;
  }
  template <class Normal>
  void move_to(const PairProperties& p, double overlap, double target, int steps) {
    const double start = position;
    for (int k = 1; k <= steps; ++k) {
      const double next = start + (target - start) * k / steps;
      move<Normal>(p, overlap, next - position);
    }
  }
};

double md_loop_energy(double t_amp, double limit, double k0) {
  const double x = t_amp / limit;
  return 36.0 * limit * limit / (5.0 * k0) *
         (1.0 - std::pow(1.0 - x, 5.0 / 3.0) - 5.0 * x / 6.0 * (1.0 + std::pow(1.0 - x, 2.0 / 3.0)));
}

TEST(ContactLaws, MindlinInitialStiffness) {
  const PairProperties p = paper_pair(0.2);
  const double delta = 2e-9;  // compressive for all three laws
  const double dx = 1e-16;    // ~1e-6 of the sliding displacement
  // Hertz and DMT: a = sqrt(R* delta).
  {
    TangentialProbe t;
    t.settle<HertzNormal>(p, delta);
    t.move<HertzNormal>(p, delta, dx);
    const double k = 8.0 * kGStar * std::sqrt(kRStar * delta);
    EXPECT_NEAR(-t.force.x() / dx / k, 1.0, 1e-6);  // asked: 1e-6 (exact to rounding)
    EXPECT_NEAR(t.force.y(), 0.0, 1e-30);
  }
  {
    TangentialProbe t;
    t.settle<DmtNormal>(p, delta);
    t.move<DmtNormal>(p, delta, dx);
    const double k = 8.0 * kGStar * std::sqrt(kRStar * delta);
    EXPECT_NEAR(-t.force.x() / dx / k, 1.0, 1e-6);
  }
  // JKR before peeling: a is the JKR radius of the overlap (parametric curve).
  for (double overlap : {p.jkr_zero_load_overlap_m, 2e-9, -1e-10}) {
    TangentialProbe t;
    t.h.bonded = true;
    t.settle<JkrNormal>(p, overlap);
    const double a = jkr_contact_radius(p, overlap);
    EXPECT_NEAR(jkr_overlap_from_radius(p, a) / overlap, 1.0, 1e-9);
    t.move<JkrNormal>(p, overlap, dx);
    EXPECT_NEAR(-t.force.x() / dx / (8.0 * kGStar * a), 1.0, 1e-6) << overlap;
    EXPECT_FALSE(t.h.peeling_done);
  }
}

TEST(ContactLaws, JkrPeelingStiffnessFollowsSavkoorBriggs) {
  // eta = 1: eta (P + 2 P_c) > T_c, so the peeling completes before sliding.
  const PairProperties p = paper_pair(0.2, 1.0);
  const double pc = 3.0 * kPi * 0.2 * kRStar;
  const double overlap = p.jkr_zero_load_overlap_m;  // P = 0
  TangentialProbe t;
  t.h.bonded = true;
  t.settle<JkrNormal>(p, overlap);
  const double force_p = t.normal.force_n;
  // T_c = 4 sqrt((3 P pi gamma R* + 9 pi^2 gamma^2 R*^2) G*/E*).
  const double g = 0.2;
  const double tc = 4.0 * std::sqrt((3 * force_p * kPi * g * kRStar + 9 * kPi * kPi * g * g * kRStar * kRStar) *
                                    kGStar / kEStar);
  EXPECT_LT(tc, 1.0 * (force_p + 2 * pc));
  const double dx = tc / (8.0 * kGStar * p.jkr_zero_load_radius_m) / 4000.0;
  // Push to T = T_c / 2 and probe the stiffness there.
  while (-t.force.x() < 0.5 * tc) t.move<JkrNormal>(p, overlap, dx);
  EXPECT_FALSE(t.h.peeling_done);
  const double t_now = -t.force.x();
  const double a_sb = std::cbrt(3 * kRStar / (4 * kEStar) *
                                (force_p + 6 * kPi * g * kRStar +
                                 std::sqrt(12 * force_p * kPi * g * kRStar + 36 * kPi * kPi * g * g * kRStar * kRStar -
                                           t_now * t_now * kEStar / (4 * kGStar))));
  EXPECT_LT(a_sb, p.jkr_zero_load_radius_m);  // the contact shrinks as T grows
  const double before = t.force.x();
  t.move<JkrNormal>(p, overlap, dx);
  // The step uses the stiffness of the radius at its start, so this is exact
  // up to the rounding of T (T / dT ~ 2000 ulps): 1e-9 relative.
  EXPECT_NEAR(-(t.force.x() - before) / dx / (8 * kGStar * a_sb), 1.0, 1e-9);
  // Go on: the peeling completes at T_c; after it, Mindlin-Deresiewicz with
  // P' = P + 2 P_c slides at eta P'.
  while (!t.h.peeling_done) t.move<JkrNormal>(p, overlap, dx);
  EXPECT_NEAR(-t.force.x() / tc, 1.0, 2e-3);  // overshoot of one step: 1/4000 of T_c
  // A reversal right after the peeling starts the Masing unloading with the
  // full stiffness 8 G* a of the peeled contact, a^3 = 3 R* (P + 2 P_c)/(4 E*)
  // (the Savkoor-Briggs radius at T_c): 1e-9, rounding as above.
  {
    const double a_peeled = std::cbrt(3 * kRStar * (force_p + 2 * pc) / (4 * kEStar));
    const double at_tc = t.force.x();
    t.move<JkrNormal>(p, overlap, -dx);
    EXPECT_EQ(t.h.tangential_mode, 1);
    EXPECT_NEAR((t.force.x() - at_tc) / dx / (8 * kGStar * a_peeled), 1.0, 1e-9);
    t.move<JkrNormal>(p, overlap, dx);
  }
  for (int k = 0; k < 200000 && t.h.tangential_mode != 3; ++k) t.move<JkrNormal>(p, overlap, dx);
  EXPECT_EQ(t.h.tangential_mode, 3);
  EXPECT_NEAR(-t.force.x() / (1.0 * (force_p + 2 * pc)), 1.0, 1e-12);
}

template <class Normal>
void expect_sliding_at_limit(const PairProperties& p, double overlap, double expected_p_slide,
                             const char* name) {
  TangentialProbe t;
  t.h.bonded = true;
  t.settle<Normal>(p, overlap);
  const double limit = p.friction_coefficient * expected_p_slide;
  const double k0 = 8.0 * kGStar * t.normal.contact_radius_m;
  const double dx = 1.5 * limit / k0 / 2000.0;
  int k = 0;
  for (; k < 100000 && t.h.tangential_mode != 3; ++k) t.move<Normal>(p, overlap, dx);
  EXPECT_EQ(t.h.tangential_mode, 3) << name;
  // Saturated at eta P' (1e-12: the cap is exact up to rounding of the norm)
  // and stays there while pushing on.
  for (int j = 0; j < 500; ++j) {
    t.move<Normal>(p, overlap, dx);
    ASSERT_NEAR(t.force.norm() / limit, 1.0, 1e-12) << name << " step " << j;
    ASSERT_LT(t.force.x(), 0.0) << name;  // opposes i's displacement
  }
  EXPECT_EQ(t.h.tangential_mode, 3);
  // Reversal: it leaves the limit (unloading), with the initial stiffness.
  const double before = t.force.x();
  t.move<Normal>(p, overlap, -dx * 1e-3);
  EXPECT_EQ(t.h.tangential_mode, 1) << name;
  EXPECT_GT(t.force.x(), before);
  EXPECT_LT(t.force.norm(), limit);
}

TEST(ContactLaws, SlidingAtEtaPPrime) {
  const PairProperties p = paper_pair(0.2);
  const double pc = 3.0 * kPi * 0.2 * kRStar;
  const double delta = 2e-9;
  const double p_hertz = 4.0 / 3.0 * kEStar * std::sqrt(kRStar) * std::pow(delta, 1.5);
  expect_sliding_at_limit<HertzNormal>(p, delta, p_hertz, "hertz");
  // DMT: P' = P + 4 pi gamma R* (= the Hertz part).
  expect_sliding_at_limit<DmtNormal>(p, delta, p_hertz, "dmt");
  // JKR: P' = P + 6 pi gamma R*, at the parametric P of the overlap. With
  // eta = 0.3 sliding comes before the peeling ends (eta P' < T_c).
  for (double overlap : {p.jkr_zero_load_overlap_m, delta, 0.5 * p.jkr_break_overlap_m}) {
    const double a = jkr_contact_radius(p, overlap);
    expect_sliding_at_limit<JkrNormal>(p, overlap, jkr_force_of_a(a, 0.2) + 2 * pc, "jkr");
  }
}

TEST(ContactLaws, MindlinLoadingCurveAndHysteresisLoop) {
  const PairProperties p = paper_pair(0.2);
  const double delta = 2e-9;
  TangentialProbe t;
  t.settle<HertzNormal>(p, delta);
  const double force_p = t.normal.force_n;
  const double limit = 0.3 * force_p;
  const double k0 = 8.0 * kGStar * std::sqrt(kRStar * delta);
  const double d_slide = 1.5 * limit / k0;  // D: full sliding displacement

  // Monotonic loading to delta* = D/2 follows T = eta P [1 - (1 - delta/D)^(3/2)].
  const double amp = 0.5 * d_slide;
  const int quarter = 4000;
  double worst = 0;
  for (int k = 1; k <= quarter; ++k) {
    t.move<HertzNormal>(p, delta, amp / quarter);
    const double analytic = limit * (1.0 - std::pow(1.0 - t.position / d_slide, 1.5));
    worst = std::max(worst, std::abs(-t.force.x() - analytic) / limit);
  }
  std::printf("Mindlin-Deresiewicz loading curve: worst |T - T_analytic| / eta P = %.2e (4000 steps)\n", worst);
  // Explicit stepping of theta: first-order error, ~2e-5 of eta P at 4000 steps.
  EXPECT_LT(worst, 1e-3);
  const double t_amp = -t.force.x();
  EXPECT_NEAR(t_amp / (limit * (1.0 - std::pow(0.5, 1.5))), 1.0, 1e-3);

  // Two full cycles +-delta*; the second loop's area against the analytic W.
  t.move_to<HertzNormal>(p, delta, -amp, 2 * quarter);
  t.move_to<HertzNormal>(p, delta, amp, 2 * quarter);
  const double after_first = t.force.x();
  t.work_by_contact = 0.0;
  t.move_to<HertzNormal>(p, delta, -amp, 2 * quarter);
  // Symmetric loop: the unloading branch (2N steps of the Masing curve) and
  // the first loading (N steps) are different discretisations of mirror
  // images, so they agree to the first-order stepping error, 1e-3.
  EXPECT_NEAR(-t.force.x() / t_amp, -1.0, 1e-3);
  t.move_to<HertzNormal>(p, delta, amp, 2 * quarter);
  // The loop closes (1e-9 of eta P; the discrete branches are mirror images).
  EXPECT_NEAR((t.force.x() - after_first) / limit, 0.0, 1e-9);
  EXPECT_NEAR((t.force.x() + t_amp) / limit, 0.0, 1e-9);
  const double dissipated = -t.work_by_contact;
  const double w_md = md_loop_energy(t_amp, limit, k0);
  std::printf("Mindlin-Deresiewicz loop (Hertz, T*/eta P = %.4f): W = %.6e J, analytic %.6e J (%.2e)\n",
              t_amp / limit, dissipated, w_md, dissipated / w_md - 1.0);
  EXPECT_GT(dissipated, 0.0);
  EXPECT_NEAR(dissipated / w_md, 1.0, 0.02);  // asked 2%; it comes out ~1e-4
}

// One loop of amplitude amp after the first loading; returns (W, T*).
template <class Normal>
std::pair<double, double> loop_energy(const PairProperties& p, double overlap, double amp, int quarter) {
  TangentialProbe t;
  t.h.bonded = true;
  t.settle<Normal>(p, overlap);
  t.move_to<Normal>(p, overlap, amp, quarter);
  const double t_amp = -t.force.x();
  t.work_by_contact = 0.0;
  t.move_to<Normal>(p, overlap, -amp, 2 * quarter);
  t.move_to<Normal>(p, overlap, amp, 2 * quarter);
  return {-t.work_by_contact, t_amp};
}

TEST(ContactLaws, MindlinSmallAmplitudeLossScalesAsCube) {
  const PairProperties p = paper_pair(0.2);
  const double delta = 2e-9;
  const double force_p = 4.0 / 3.0 * kEStar * std::sqrt(kRStar) * std::pow(delta, 1.5);
  const double limit = 0.3 * force_p;
  const double k0 = 8.0 * kGStar * std::sqrt(kRStar * delta);
  const double d_slide = 1.5 * limit / k0;
  const auto [w1, t1] = loop_energy<HertzNormal>(p, delta, 0.01 * d_slide, 2000);
  const auto [w2, t2] = loop_energy<HertzNormal>(p, delta, 0.02 * d_slide, 2000);
  const double small1 = t1 * t1 * t1 / (36.0 * std::sqrt(kRStar * delta) * kGStar * limit);
  std::printf("small amplitude: W(2A)/W(A) = %.4f (T* ratio^3 = %.4f), W/[T*^3/(36 a G* eta P)] = %.4f, "
              "full formula %.6f\n",
              w2 / w1, std::pow(t2 / t1, 3), w1 / small1, w1 / md_loop_energy(t1, limit, k0));
  EXPECT_GT(w1, 0.0);
  // ~ amplitude^3: at x = T*/eta P ~ 0.015 the next order is ~x, so 3%.
  EXPECT_NEAR(w2 / w1 / 8.0, 1.0, 0.03);
  EXPECT_NEAR(w1 / small1, 1.0, 0.03);
  EXPECT_NEAR(w1 / md_loop_energy(t1, limit, k0), 1.0, 0.02);

  // DMT: the same loop with P' = P + 4 pi gamma R* (here the Hertz part).
  const auto [wd, td] = loop_energy<DmtNormal>(p, delta, 0.5 * d_slide, 4000);
  EXPECT_NEAR(wd / md_loop_energy(td, limit, k0), 1.0, 0.02);
  // JKR after peeling (eta = 1 so that it peels first): P' = P + 2 P_c and
  // a^3 = 3 R* P' / (4 E*).
  const PairProperties pj = paper_pair(0.2, 1.0);
  TangentialProbe peel;
  peel.h.bonded = true;
  peel.settle<JkrNormal>(pj, delta);
  const double pj_slide = peel.normal.force_n + 2.0 * pj.jkr_pull_off_force_n;
  const double kj = 8.0 * kGStar * std::cbrt(3.0 * kRStar * pj_slide / (4.0 * kEStar));
  const double dxj = 1.5 * pj_slide / kj / 4000.0;
  while (!peel.h.peeling_done) peel.move<JkrNormal>(pj, delta, dxj);
  // From the peeled state at T ~ T_c: a symmetric loop around the current point
  // is not the virgin M-D loop, so just check that a loop dissipates and closes.
  const double start = peel.force.x();
  const double at = peel.position;
  peel.work_by_contact = 0.0;
  peel.move_to<JkrNormal>(pj, delta, at - 50 * dxj, 500);
  peel.move_to<JkrNormal>(pj, delta, at, 500);
  EXPECT_GT(-peel.work_by_contact, 0.0);
  EXPECT_NEAR((peel.force.x() - start) / pj_slide, 0.0, 1e-9);
}

// Simultaneous normal and tangential loading from zero (Mindlin &
// Deresiewicz; Johnson sec. 7.3): with dT/dP below eta throughout there is
// no slip, T = int 8 G* a dx; with dT/dP above eta the contact slides from
// the start, T = eta P. For Hertz, dP = 2 E* a d(delta), so the rate
// 8 G* a dx / (eta dP) = 4 G* dx / (eta E* d(delta)): 0.3 and 9 here.
TEST(ContactLaws, ThorntonYinVaryingNormalLoad) {
  const PairProperties p = paper_pair(0.2);
  for (double ratio : {0.1, 3.0}) {  // dx / d(delta)
    TangentialProbe t;
    const double h_n = 1e-12;
    double sum = 0.0, worst_stick = 0.0, worst_slide = 0.0;
    for (int k = 1; k <= 2000; ++k) {
      t.move<HertzNormal>(p, k * h_n, ratio * h_n);
      const double a = std::sqrt(kRStar * k * h_n);
      sum += 8.0 * kGStar * a * ratio * h_n;  // the law's no-slip sum (a at the step's end)
      const double force_p = 4.0 / 3.0 * kEStar * std::sqrt(kRStar) * std::pow(k * h_n, 1.5);
      worst_stick = std::max(worst_stick, std::abs(-t.force.x() / sum - 1.0));
      worst_slide = std::max(worst_slide, std::abs(-t.force.x() / (0.3 * force_p) - 1.0));
    }
    if (ratio < 1.0) {
      EXPECT_LT(worst_stick, 1e-12);  // exactly the no-slip stiffness at every step
      // ... which is the integral 8 G* sqrt(R* d/dx) (2/3) x^(3/2) to the
      // Riemann-sum error, 1/N relative.
      const double x = 2000 * ratio * h_n;
      const double integral = 8.0 * kGStar * std::sqrt(kRStar / ratio) * 2.0 / 3.0 * std::pow(x, 1.5);
      EXPECT_NEAR(-t.force.x() / integral, 1.0, 2e-3);
      EXPECT_EQ(t.h.tangential_mode, 0);
    } else {
      EXPECT_LT(worst_slide, 1e-12);  // sliding at eta P at every step
      EXPECT_EQ(t.h.tangential_mode, 3);
    }
  }
  // Normal load raised at fixed tangential displacement: T does not change.
  TangentialProbe t;
  t.settle<HertzNormal>(p, 2e-9);
  for (int k = 0; k < 50; ++k) t.move<HertzNormal>(p, 2e-9, 1e-13);
  const double held = t.force.x();
  for (int k = 1; k <= 50; ++k) t.move<HertzNormal>(p, 2e-9 + k * 1e-11, 0.0);
  EXPECT_EQ(t.force.x(), held);
}

// ---------------------------------------------------------------------------
// 6. Rigid rotation of a loaded pair.

template <class Normal>
void check_rigid_rotation(const PairProperties& p, double overlap, const char* name) {
  TangentialProbe t;
  t.h.bonded = true;
  t.settle<Normal>(p, overlap);
  const double k0 = 8.0 * kGStar * t.normal.contact_radius_m;
  const double dx = 0.5 * p.friction_coefficient * Normal::sliding_normal_load_n(p, t.normal.force_n) / k0 / 100;
  for (int k = 0; k < 100; ++k) t.move<Normal>(p, overlap, dx);
  const double t0 = t.force.norm();
  ASSERT_GT(t0, 0.0);
  // Rotate the pair rigidly by 90 degrees in 2000 steps: the normal turns,
  // the contact point does not move relative to the partner (zero
  // tangential increment). First about (1,1,1)/sqrt(3), then a pure tilt
  // about y (perpendicular to the normal z and tilting T = -|T| x with it).
  const Eigen::Vector3d t_start = t.force;
  const ContactHistory h_start = t.h;
  for (const Eigen::Vector3d& axis : {Eigen::Vector3d(1, 1, 1).normalized(), Eigen::Vector3d(0, 1, 0)}) {
    t.h = h_start;
    const Eigen::Matrix3d rot = Eigen::AngleAxisd(0.5 * kPi / 2000, axis).toRotationMatrix();
    Eigen::Vector3d n = t.n;
    Eigen::Vector3d f = t_start;
    double worst_mag = 0, worst_normal = 0;
    for (int k = 0; k < 2000; ++k) {
      n = (rot * n).normalized();
      const NormalResult r = Normal::evaluate(p, overlap, t.h);
      f = ThorntonYinTangential::update<Normal>(p, r, n, Eigen::Vector3d::Zero(), t.h);
      worst_mag = std::max(worst_mag, std::abs(f.norm() / t0 - 1.0));
      worst_normal = std::max(worst_normal, std::abs(f.dot(n)) / t0);
    }
    // No force is created or lost, and T stays in the plane: rounding only, 1e-12.
    EXPECT_LT(worst_mag, 1e-12) << name;
    EXPECT_LT(worst_normal, 1e-12) << name;
    if (axis.z() == 0.0) {
      // A tilt turns T with the pair. (A spin about the normal cannot be
      // followed from n alone: the interface has no relative spin, so the
      // twist part of the (1,1,1) rotation is not checked for direction.)
      const Eigen::Matrix3d full = Eigen::AngleAxisd(0.5 * kPi, axis).toRotationMatrix();
      EXPECT_LT((f - full * t_start).norm() / t0, 1e-12) << name;
    }
  }
}

TEST(ContactLaws, RigidRotationKeepsTangentialForce) {
  const PairProperties p = paper_pair(0.2);
  check_rigid_rotation<HertzNormal>(p, 2e-9, "hertz");
  check_rigid_rotation<DmtNormal>(p, 2e-9, "dmt");
  check_rigid_rotation<JkrNormal>(p, p.jkr_zero_load_overlap_m, "jkr");
}

// ---------------------------------------------------------------------------
// 7. Tabor parameter mu = (32/3pi) [2 R* gamma^2 / (pi E*^2 z0^3)]^(1/3), z0 = 0.3 nm.

TEST(ContactLaws, TaborParameter) {
  for (double gamma : {0.2, 2.0}) {
    const double expected = 32.0 / (3.0 * kPi) *
                            std::pow(2.0 * kRStar * gamma * gamma / (kPi * kEStar * kEStar * std::pow(0.3e-9, 3)),
                                     1.0 / 3.0);
    const double mu = tabor_parameter(paper_pair(gamma));
    std::printf("Tabor parameter, gamma = %.1f J/m2: %.5f\n", gamma, mu);
    EXPECT_NEAR(mu / expected, 1.0, 1e-13);
  }
  // The numbers: 1.1936 (gamma 0.2) and 5.5400 (gamma 2.0). Both exceed 1,
  // so normal_contact = "auto" picks JKR for both scenes of the paper
  // (gamma = 0.2 is close to the JKR-DMT transition, in Maugis' range).
  EXPECT_NEAR(tabor_parameter(paper_pair(0.2)), 1.1936, 1e-4);
  EXPECT_NEAR(tabor_parameter(paper_pair(2.0)), 5.5400, 1e-4);
  EXPECT_NEAR(tabor_parameter(paper_pair(2.0)) / tabor_parameter(paper_pair(0.2)), std::cbrt(100.0), 1e-12);
}

}  // namespace
}  // namespace sonodem::dem
