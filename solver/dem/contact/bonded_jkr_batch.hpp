// The common contacts of an adhesive cluster, many pairs at a time: a
// bonded JKR contact (JkrNormal) under ThorntonYinTangential, still in
// Savkoor-Briggs peeling (one block) or peeled, Mindlin-Deresiewicz with
// load history (the other), ending below the sliding limit. In the paper's
// scene these are 92% (gamma 0.2) and 97.6% (gamma 2.0) of all contact
// evaluations, and the scalar laws spend them in chains of dependent
// divides and square roots, one pair after another.
//
// How it stays the same physics, bit for bit: each lane performs exactly
// the floating-point operations of JkrNormal::evaluate,
// ThorntonYinTangential::update and the pair loop, in the same order (the
// project builds without FMA contraction, and vector sqrt and divide are
// correctly rounded like the scalar ones). Only the control flow differs:
// the branches become selects, and every branch the common path does not
// take (a contact forming or breaking, the Newton solve needing more than
// kNewtonSteps steps or its guarded start, a peeling radius far from the
// normal law's, sliding, a zero friction limit, a non-finite value) marks
// the lane; a marked pair is then evaluated by the scalar laws from its
// untouched history. Forces are summed onto the particles in pair order
// afterwards, as the scalar loop does, so the sums are the same too.
// DemBatchedContacts.* checks the whole state bit for bit against the scalar
// path over thousands of steps, breakup included.
//
// Eigen's 3-vector dot products and squared norms sum as (x + y) + z (its
// unrolled reduction); the lanes do the same.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <limits>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/simd_lanes.hpp"
#include "dem/contact/contact_laws.hpp"
#include "dem/contact/fast_cbrt.hpp"
#include "dem/neighbour_list.hpp"
#include "dem/particle_arrays.hpp"

namespace sonodem::dem::bonded_jkr_batch {

// Pairs per block: the block's arrays (about 40 doubles a pair) stay in L1.
inline constexpr int kBlock = 32;
// Newton steps a lane may take (a warm start from the last step's radius
// needs one or two); a lane that needs more is evaluated by the scalar law.
inline constexpr int kNewtonSteps = 4;

enum Outcome : std::uint8_t {
  kDone = 1,    // evaluated here
  kScalar = 2,  // needs the scalar laws
};

struct Block {
  // Inputs.
  double dx[kBlock], dy[kBlock], dz[kBlock];      // x_j - x_i
  double rvx[kBlock], rvy[kBlock], rvz[kBlock];   // v_i - v_j
  double sx[kBlock], sy[kBlock], sz[kBlock];      // r_i w_i + r_j w_j (the lever-arm spin)
  double ri[kBlock], rj[kBlock];
  double eff_r[kBlock], eff_e[kBlock], eff_g[kBlock], a0[kBlock], pc[kBlock], break_overlap[kBlock],
      friction[kBlock];
  double prev_a[kBlock], tx[kBlock], ty[kBlock], tz[kBlock];
  // The Mindlin-Deresiewicz block's load history (ContactHistory's fields).
  double prev_p[kBlock], mode[kBlock], t_star[kBlock], t_2star[kBlock], reversed[kBlock];
  // Outputs.
  double ux[kBlock], uy[kBlock], uz[kBlock];      // unit normal, i to j
  double fx[kBlock], fy[kBlock], fz[kBlock];      // force on i
  double new_a[kBlock], new_p[kBlock];
  double ntx[kBlock], nty[kBlock], ntz[kBlock];   // the new tangential force
  double overlap_ratio[kBlock];
  // Doubles, so they are stored as vectors like the rest.
  double peeled[kBlock];   // 1: |T| reached T_c, peeling is over
  double outcome[kBlock];  // an Outcome
  double new_mode[kBlock], new_t_star[kBlock], new_t_2star[kBlock], new_reversed[kBlock];
  double cbrt_guess[kBlock];  // scratch of cbrt_lanes
};

// The JKR constants of normal_laws_inl.hpp.
inline constexpr double kTwoThirds = jkr_detail::kTwoThirds;
inline constexpr double kBreakS = jkr_detail::kBreakS;
inline constexpr double kBreakD = jkr_detail::kBreakD;

using simd::Lanes;
using simd::load;
using simd::Mask;
using simd::select;
using simd::store;
namespace stdx = simd::stdx;
static_assert(kBlock % Lanes::size() == 0, "a block is whole vectors");

// fast_cbrt (fast_cbrt.hpp) on lanes whose x is finite and positive (the
// others get a finite stand-in and must not be used): its bit-level guess
// per lane, then its three Halley steps on the vector.
inline Lanes cbrt_lanes(const Lanes& x, double* scratch) {
  const Mask usable = x > Lanes(0.0) && x < Lanes(std::numeric_limits<double>::infinity());
  const Lanes safe = select(usable, x, Lanes(1.0));
  safe.copy_to(scratch, stdx::element_aligned);
  for (std::size_t l = 0; l < Lanes::size(); ++l) scratch[l] = fast_cbrt_guess(scratch[l]);
  Lanes y = load(scratch);
  for (int k = 0; k < 3; ++k) {
    const Lanes y3 = y * y * y;
    y = y * (y3 + Lanes(2.0) * safe) / (Lanes(2.0) * y3 + safe);
  }
  return y;
}

// What both kernels compute first for their lanes: the geometry, the JKR
// normal law of a bonded contact, the tangential increment and the stored
// T turned into this step's contact plane.
struct CommonLanes {
  Mask ok;  // false: the lane needs the scalar laws
  Lanes overlap, ri, rj;
  Lanes a, p, pc, eff_r;             // the normal law's contact radius and force
  Lanes ux, uy, uz;                  // unit normal, i to j
  Lanes wx, wy, wz;                  // u = n (n . dd) - dd: the elastic increment's direction
  Lanes tvx, tvy, tvz, t_mag;        // T in the current contact plane, |T|
  Lanes limit, limit_sq;             // eta P' and its square
};

[[gnu::always_inline]] inline CommonLanes common_lanes(const Block& b, int l, double dt) {
  const Lanes zero(0.0), one(1.0), two_thirds(kTwoThirds);
  CommonLanes c;
  Mask ok(true);
  const Lanes dx = load(b.dx + l), dy = load(b.dy + l), dz = load(b.dz + l);
  const Lanes distance = stdx::sqrt((dx * dx + dy * dy) + dz * dz);
  c.ri = load(b.ri + l);
  c.rj = load(b.rj + l);
  c.overlap = c.ri + c.rj - distance;
  ok = ok && !(c.overlap < load(b.break_overlap + l));  // pulled beyond delta_f: breaks (scalar)

  // JkrNormal::evaluate on a bonded contact: the warm-started Newton solve.
  const Lanes a0 = load(b.a0 + l);
  c.eff_r = load(b.eff_r + l);
  const Lanes s_guess = stdx::sqrt(load(b.prev_a + l) / a0);
  const Lanes d = c.overlap * c.eff_r / (a0 * a0);
  ok = ok && d > Lanes(kBreakD) && s_guess > Lanes(kBreakS);
  Lanes s = s_guess;
  {
    const Lanes s2 = s * s;
    const Lanes f = s2 * s2 - two_thirds * s - d;
    const Lanes fp = Lanes(4.0) * s2 * s - two_thirds;
    const Lanes step = -f / fp;
    const Mask below = f < zero;
    // Below the root: one step (the scalar law caps a large one: scalar).
    ok = ok && (!below || (fp > zero && step < Lanes(0.125) * s_guess));
    s = select(below, s + step, s);
  }
  Mask active(true);
  for (int it = 0; it < kNewtonSteps; ++it) {
    const Lanes s2 = s * s;
    const Lanes f = s2 * s2 - two_thirds * s - d;
    const Mask go = active && f > zero;
    if (stdx::none_of(go)) {
      active = go;
      break;
    }
    const Lanes fp = Lanes(4.0) * s2 * s - two_thirds;
    const Lanes ds = f / fp;
    const Lanes next = s - ds;
    const Mask converged = Lanes(6.0) * s2 * ds * ds <= Lanes(1e-14) * next * fp;
    s = select(go, next, s);
    active = go && !converged;
  }
  ok = ok && !active;  // still iterating after kNewtonSteps: scalar
  const Lanes s3 = s * s * s;
  c.a = a0 * s * s;
  c.pc = load(b.pc + l);
  c.p = Lanes(4.0) * c.pc * s3 * (s3 - one);

  // The pair loop's geometry.
  c.ux = dx / distance;
  c.uy = dy / distance;
  c.uz = dz / distance;
  const Lanes sx = load(b.sx + l), sy = load(b.sy + l), sz = load(b.sz + l);
  const Lanes relx = load(b.rvx + l) + (sy * c.uz - sz * c.uy);
  const Lanes rely = load(b.rvy + l) + (sz * c.ux - sx * c.uz);
  const Lanes relz = load(b.rvz + l) + (sx * c.uy - sy * c.ux);
  const Lanes normal_speed = (relx * c.ux + rely * c.uy) + relz * c.uz;
  const Lanes step_dt(dt);
  const Lanes incx = (relx - normal_speed * c.ux) * step_dt;
  const Lanes incy = (rely - normal_speed * c.uy) * step_dt;
  const Lanes incz = (relz - normal_speed * c.uz) * step_dt;

  // ThorntonYinTangential::update up to its branches.
  c.limit = load(b.friction + l) * (c.p + Lanes(2.0) * c.pc);
  ok = ok && c.limit > zero;
  c.limit_sq = c.limit * c.limit;
  Lanes tvx = load(b.tx + l), tvy = load(b.ty + l), tvz = load(b.tz + l);
  const Lanes t_sq = (tvx * tvx + tvy * tvy) + tvz * tvz;
  const Lanes tn = (tvx * c.ux + tvy * c.uy) + tvz * c.uz;
  const Lanes px = tvx - tn * c.ux, py = tvy - tn * c.uy, pz = tvz - tn * c.uz;
  const Lanes r_sq = (px * px + py * py) + pz * pz;
  const Lanes scale = stdx::sqrt(t_sq / r_sq);
  const Mask has_t = t_sq > zero;
  const Mask rotates = has_t && r_sq > zero;
  c.t_mag = select(rotates, stdx::sqrt(t_sq), zero);
  c.tvx = select(rotates, px * scale, select(has_t, zero, tvx));
  c.tvy = select(rotates, py * scale, select(has_t, zero, tvy));
  c.tvz = select(rotates, pz * scale, select(has_t, zero, tvz));
  const Lanes nd = (c.ux * incx + c.uy * incy) + c.uz * incz;
  c.wx = c.ux * nd - incx;
  c.wy = c.uy * nd - incy;
  c.wz = c.uz * nd - incz;
  c.ok = ok;
  return c;
}

// The outputs both kernels share.
inline void store_common(Block& b, int l, const CommonLanes& c, const Lanes& ntx, const Lanes& nty,
                         const Lanes& ntz, const Mask& ok) {
  store(c.a, b.new_a + l);
  store(c.p, b.new_p + l);
  store(ntx, b.ntx + l);
  store(nty, b.nty + l);
  store(ntz, b.ntz + l);
  store(c.ux, b.ux + l);
  store(c.uy, b.uy + l);
  store(c.uz, b.uz + l);
  store(-c.p * c.ux + ntx, b.fx + l);
  store(-c.p * c.uy + nty, b.fy + l);
  store(-c.p * c.uz + ntz, b.fz + l);
  store(c.overlap / stdx::min(c.ri, c.rj), b.overlap_ratio + l);
  store(select(ok, Lanes(kDone), Lanes(kScalar)), b.outcome + l);
}

// Bonded contacts still peeling (ThorntonYinTangential's Savkoor-Briggs
// branch). Every lane of the block is evaluated (lanes at and beyond the
// block's pair count hold stale inputs and are never read back). Explicit
// vectors (std::experimental::simd, libstdc++'s Parallelism TS): the loop
// is too branchy for the compiler's own vectoriser to if-convert.
inline void evaluate_peeling_block(Block& b, double dt) {
  const Lanes zero(0.0), one(1.0);
  for (int l = 0; l < kBlock; l += static_cast<int>(Lanes::size())) {
    const CommonLanes c = common_lanes(b, l, dt);
    Mask ok = c.ok;
    const Lanes g = load(b.eff_g + l);
    const Lanes e = load(b.eff_e + l);
    const Lanes k_c = Lanes(4.0) * e / (Lanes(3.0) * c.eff_r);
    const Lanes an = c.a;
    const Lanes sum = c.p + Lanes(2.0) * c.pc;
    const Lanes s0 = k_c * an * an * an - sum;
    const Lanes s0_sq = s0 * s0;
    const Lanes under_root = s0_sq - c.t_mag * c.t_mag * e / (Lanes(4.0) * g);
    const Lanes root = stdx::sqrt(select(under_root < zero, zero, under_root));
    const Lanes a3_raw = (sum + select(s0 < zero, -root, root)) / k_c;
    const Lanes a3 = select(a3_raw < zero, zero, a3_raw);
    // thornton_yin_detail::peeled_radius, its Halley branch.
    const Lanes an3 = an * an * an;
    const Lanes deviation = stdx::abs(a3 - an3);
    ok = ok && an > zero && deviation < Lanes(1e-2) * an3;
    Lanes y = an * (an3 + Lanes(2.0) * a3) / (Lanes(2.0) * an3 + a3);
    {
      const Lanes y3 = y * y * y;
      const Lanes y2 = y * (y3 + Lanes(2.0) * a3) / (Lanes(2.0) * y3 + a3);
      y = select(deviation >= Lanes(1e-5) * an3, y2, y);
    }
    const Lanes k = Lanes(8.0) * g * y;
    const Lanes ntx = c.tvx + k * c.wx, nty = c.tvy + k * c.wy, ntz = c.tvz + k * c.wz;
    const Lanes new_sq = (ntx * ntx + nty * nty) + ntz * ntz;
    ok = ok && !(new_sq >= c.limit_sq * Lanes(1.0 - thornton_yin_detail::kSlipSnap));  // sliding: scalar
    store(select(new_sq >= s0_sq * Lanes(4.0) * g / e, one, zero), b.peeled + l);
    store_common(b, l, c, ntx, nty, ntz, ok);
  }
}

// Bonded contacts whose peeling is over: Mindlin-Deresiewicz with load
// history (ThorntonYinTangential's loading / unloading / reloading
// branches, mode 0 to 3 on entry), ending below the sliding limit.
inline void evaluate_peeled_block(Block& b, double dt) {
  const Lanes zero(0.0), one(1.0), two(2.0);
  for (int l = 0; l < kBlock; l += static_cast<int>(Lanes::size())) {
    const CommonLanes c = common_lanes(b, l, dt);
    Mask ok = c.ok;
    const Lanes g = load(b.eff_g + l);
    const Lanes e = load(b.eff_e + l);
    const Lanes dp = c.p - load(b.prev_p + l);
    const Lanes eta = load(b.friction + l);
    const Lanes p_slide = c.p + two * c.pc;
    // The peeled contact: Hertzian under P' = P + 2 P_c.
    const Lanes cbrt_arg = Lanes(3.0) * c.eff_r * p_slide / (Lanes(4.0) * e);
    ok = ok && cbrt_arg > zero && cbrt_arg < Lanes(std::numeric_limits<double>::infinity());
    const Lanes a_md = cbrt_lanes(cbrt_arg, b.cbrt_guess + l);
    const Lanes k0 = Lanes(8.0) * g * a_md;

    const Lanes mode_in = load(b.mode + l);
    Lanes t_star = load(b.t_star + l);
    Lanes t_2star = load(b.t_2star + l);
    const Mask has = c.t_mag > zero;
    const Mask in1 = mode_in == one, in2 = mode_in == two;
    const Mask flip = has && (in1 || in2) && load(b.reversed + l) != zero;
    const Lanes u_sq = (c.wx * c.wx + c.wy * c.wy) + c.wz * c.wz;
    ok = ok && (has || u_sq > zero);  // no force and no increment: the scalar reset
    const Lanes u_norm = stdx::sqrt(u_sq);
    Lanes ax = select(has, c.tvx / c.t_mag, c.wx / u_norm);
    Lanes ay = select(has, c.tvy / c.t_mag, c.wy / u_norm);
    Lanes az = select(has, c.tvz / c.t_mag, c.wz / u_norm);
    ax = select(flip, -ax, ax);
    ay = select(flip, -ay, ay);
    az = select(flip, -az, az);
    const Lanes t_f = select(has, select(flip, -c.t_mag, c.t_mag), zero);
    const Lanes mode_start = select(has, mode_in, zero);
    const Lanes u_f = (c.wx * ax + c.wy * ay) + c.wz * az;
    const Mask was_sliding = mode_start == Lanes(3.0);

    // Reversals of the displacement switch the branch.
    const Mask m1 = mode_start == one, m2 = mode_start == two;
    const Mask other = !m1 && !m2;
    const Mask forward = u_f > zero, backward = u_f < zero;
    Lanes mode = select(m1, select(forward, two, one), select(m2, select(backward, one, two), select(backward, one, zero)));
    t_2star = select(m1 && forward, t_f, t_2star);
    t_star = select((m2 || other) && backward, t_f, t_star);

    const Lanes eta_dp = eta * dp;
    const Mask now0 = mode == zero, now1 = mode == one, now2 = mode == two;
    const Lanes theta3 =
        select(now0, one - (t_f + eta_dp) / c.limit,
               select(now1, one - (t_star - t_f + two * eta_dp) / (two * c.limit),
                      one - (t_f - t_2star + two * eta_dp) / (two * c.limit)));
    const Mask theta_one = theta3 >= one || (dp > zero && k0 * k0 * u_sq < eta_dp * eta_dp);
    const Lanes theta =
        select(theta_one, one, select(theta3 > zero, cbrt_lanes(theta3, b.cbrt_guess + l), zero));
    const Lanes kt = k0 * theta;
    const Lanes dt_f = kt * u_f + select(now1, -eta_dp, eta_dp) * (one - theta);
    const Lanes side = select(was_sliding, k0, kt);
    const Lanes ntx = (c.tvx + dt_f * ax) + side * (c.wx - u_f * ax);
    const Lanes nty = (c.tvy + dt_f * ay) + side * (c.wy - u_f * ay);
    const Lanes ntz = (c.tvz + dt_f * az) + side * (c.wz - u_f * az);

    // The turning points follow the slip limit.
    t_star = select(!now0, t_star + eta_dp, t_star);
    t_2star = select(!now0, t_2star - eta_dp, t_2star);
    const Lanes tf_new = (ntx * ax + nty * ay) + ntz * az;
    const Mask back = t_star > zero && ((now1 && tf_new <= -t_star) || (now2 && tf_new >= t_star));
    mode = select(back, zero, mode);  // back on the virgin loading curve

    const Lanes new_sq = (ntx * ntx + nty * nty) + ntz * ntz;
    ok = ok && !(new_sq >= c.limit_sq * Lanes(1.0 - thornton_yin_detail::kSlipSnap));  // sliding: scalar
    const Mask loading = mode == zero;
    store(mode, b.new_mode + l);
    store(select(loading, zero, t_star), b.new_t_star + l);
    store(select(loading, zero, t_2star), b.new_t_2star + l);
    store(select(!loading && tf_new < zero, one, zero), b.new_reversed + l);
    store_common(b, l, c, ntx, nty, ntz, ok);
  }
}

// A pair's inputs into lane l of a block (the load history only for the
// peeled block: the gather is bound by its stores).
template <bool Peeled>
inline void fill_lane(Block& b, int l, const ParticleArrays& p, const PairEntry& pair) {
  const int i = pair.i, j = pair.j;
  const Eigen::Vector3d d = p.position_m[j] - p.position_m[i];
  b.dx[l] = d.x();
  b.dy[l] = d.y();
  b.dz[l] = d.z();
  const Eigen::Vector3d rv = p.velocity_m_s[i] - p.velocity_m_s[j];
  b.rvx[l] = rv.x();
  b.rvy[l] = rv.y();
  b.rvz[l] = rv.z();
  const double ri = p.radius_m[i], rj = p.radius_m[j];
  const Eigen::Vector3d spin = ri * p.angular_velocity_rad_s[i] + rj * p.angular_velocity_rad_s[j];
  b.sx[l] = spin.x();
  b.sy[l] = spin.y();
  b.sz[l] = spin.z();
  b.ri[l] = ri;
  b.rj[l] = rj;
  const PairProperties& q = pair.properties;
  b.eff_r[l] = q.effective_radius_m;
  b.eff_e[l] = q.effective_modulus_pa;
  b.eff_g[l] = q.effective_shear_modulus_pa;
  b.a0[l] = q.jkr_zero_load_radius_m;
  b.pc[l] = q.jkr_pull_off_force_n;
  b.break_overlap[l] = q.jkr_break_overlap_m;
  b.friction[l] = q.friction_coefficient;
  const ContactHistory& h = pair.history;
  b.prev_a[l] = h.contact_radius_m;
  b.tx[l] = h.tangential_force_n.x();
  b.ty[l] = h.tangential_force_n.y();
  b.tz[l] = h.tangential_force_n.z();
  if constexpr (Peeled) {
    b.prev_p[l] = h.normal_force_n;
    b.mode[l] = h.tangential_mode;
    b.t_star[l] = h.turning_force_unload_n;
    b.t_2star[l] = h.turning_force_reload_n;
    b.reversed[l] = h.tangential_frame_reversed ? 1.0 : 0.0;
  }
}

// All pairs, in order. A bonded JKR pair takes a lane of the peeling block
// or of the peeled block; any other pair that is not apart is queued for
// the scalar laws in its place; apart pairs (not bonded, not touching: the
// scalar loop's own test) are skipped as the scalar loop skips them. When a
// block is full the lanes are evaluated and the queue is applied in pair
// order, so every particle's forces are summed in the scalar loop's order.
// scalar_pair(PairEntry&) is the scalar loop's body (it adds its pair's
// forces itself); the diagnostics are the scalar loop's.
template <class ScalarPair>
void compute_contact_forces(ParticleArrays& p, std::vector<PairEntry>& pairs, double dt,
                            double& max_overlap_ratio, std::int64_t& contact_evaluations,
                            std::int64_t& batched_evaluations, ScalarPair&& scalar_pair) {
  // The blocks, one pair per thread, kept: zeroing them for every force
  // evaluation cost 3% of a run. Lanes past the last pair read zeros or an
  // earlier block's pairs, and are never read back.
  thread_local Block peeling{}, peeled{};
  constexpr int kQueue = 4 * kBlock;
  std::size_t queue[kQueue];
  // Where each queued pair is: >= 0 a lane of `peeling`, -1 the scalar
  // laws, <= -2 lane -(slot + 2) of `peeled`.
  int slot_of[kQueue];
  int queued = 0, peeling_lanes = 0, peeled_lanes = 0;

  auto apply_lane = [&](PairEntry& pair, const Block& b, int l) {
    ContactHistory& h = pair.history;
    h.contact_radius_m = b.new_a[l];
    h.normal_force_n = b.new_p[l];
    h.tangential_force_n = Eigen::Vector3d(b.ntx[l], b.nty[l], b.ntz[l]);
    if (&b == &peeling) {
      h.tangential_mode = 0;
      h.tangential_frame_reversed = false;
      h.turning_force_unload_n = 0.0;
      h.turning_force_reload_n = 0.0;
      if (b.peeled[l] != 0.0) h.peeling_done = true;
    } else {
      h.tangential_mode = static_cast<int>(b.new_mode[l]);
      h.tangential_frame_reversed = b.new_reversed[l] != 0.0;
      h.turning_force_unload_n = b.new_t_star[l];
      h.turning_force_reload_n = b.new_t_2star[l];
    }
    ++contact_evaluations;
    ++batched_evaluations;
    const int i = pair.i, j = pair.j;
    const Eigen::Vector3d on_i(b.fx[l], b.fy[l], b.fz[l]);
    p.force_n[i] += on_i;
    p.force_n[j] -= on_i;
    add_lever_torque(p.torque_n_m[i], p.radius_m[i], b.ux[l], b.uy[l], b.uz[l], b.ntx[l], b.nty[l], b.ntz[l]);
    add_lever_torque(p.torque_n_m[j], p.radius_m[j], b.ux[l], b.uy[l], b.uz[l], b.ntx[l], b.nty[l], b.ntz[l]);
    if (b.overlap_ratio[l] > max_overlap_ratio) max_overlap_ratio = b.overlap_ratio[l];
  };
  auto flush = [&] {
    if (peeling_lanes > 0) evaluate_peeling_block(peeling, dt);
    if (peeled_lanes > 0) evaluate_peeled_block(peeled, dt);
    for (int q = 0; q < queued; ++q) {
      PairEntry& pair = pairs[queue[q]];
      const int slot = slot_of[q];
      const Block& b = slot >= 0 ? peeling : peeled;
      const int l = slot >= 0 ? slot : -(slot + 2);
      if (slot == -1 || static_cast<Outcome>(b.outcome[l]) == kScalar) {
        scalar_pair(pair);
      } else {
        apply_lane(pair, b, l);
      }
    }
    queued = 0;
    peeling_lanes = 0;
    peeled_lanes = 0;
  };

  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const PairEntry& pair = pairs[k];
    const ContactHistory& h = pair.history;
    const int i = pair.i, j = pair.j;
    int slot = -1;
    if (h.bonded && pair.properties.jkr_pull_off_force_n > 0.0) {
      if (!h.peeling_done) {
        fill_lane<false>(peeling, peeling_lanes, p, pair);
        slot = peeling_lanes++;
      } else {
        fill_lane<true>(peeled, peeled_lanes, p, pair);
        slot = -(peeled_lanes++ + 2);
      }
    } else if (!h.bonded) {
      const double overlap = p.radius_m[i] + p.radius_m[j] - (p.position_m[j] - p.position_m[i]).norm();
      if (overlap < 0) continue;  // apart: nothing acts
    }
    queue[queued] = k;
    slot_of[queued++] = slot;
    if (peeling_lanes == kBlock || peeled_lanes == kBlock || queued == kQueue) flush();
  }
  flush();
}

}  // namespace sonodem::dem::bonded_jkr_batch
