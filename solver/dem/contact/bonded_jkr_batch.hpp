// The common contact of an intact adhesive cluster, many pairs at a time:
// a bonded JKR contact (JkrNormal) still in Savkoor-Briggs peeling under
// ThorntonYinTangential, not sliding. In the paper's clusters this is
// more than 99% of all contact evaluations (measured on the coupled
// `paper` scene at gamma 2.0), and the scalar laws spend it in chains of
// dependent divides and square roots, one pair after another.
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
// DemSystemBatchTest.* checks the positions bit for bit against the scalar
// path over thousands of steps, breakup included.
//
// Eigen's 3-vector dot products and squared norms sum as (x + y) + z (its
// unrolled reduction); the lanes do the same.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
// GCC 12's _mm512_sqrt_pd starts from _mm512_undefined_pd(), which GCC 12
// itself then reports as uninitialised (GCC bug 105593, fixed in 13).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <experimental/simd>
#include <vector>

#include "dem/contact/contact_laws.hpp"
#include "dem/neighbour_list.hpp"
#include "dem/particle_arrays.hpp"

namespace sonodem::dem::bonded_jkr_batch {

// Pairs per block: the block's arrays (about 40 doubles a pair) stay in L1.
inline constexpr int kBlock = 64;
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
  // Outputs.
  double ux[kBlock], uy[kBlock], uz[kBlock];      // unit normal, i to j
  double fx[kBlock], fy[kBlock], fz[kBlock];      // force on i
  double new_a[kBlock], new_p[kBlock];
  double ntx[kBlock], nty[kBlock], ntz[kBlock];   // the new tangential force
  double overlap_ratio[kBlock];
  // Doubles, so they are stored as vectors like the rest.
  double peeled[kBlock];   // 1: |T| reached T_c, peeling is over
  double outcome[kBlock];  // an Outcome
};

// The JKR constants of normal_laws_inl.hpp.
inline constexpr double kTwoThirds = jkr_detail::kTwoThirds;
inline constexpr double kBreakS = jkr_detail::kBreakS;
inline constexpr double kBreakD = jkr_detail::kBreakD;

namespace stdx = std::experimental;
using Lanes = stdx::native_simd<double>;
using Mask = Lanes::mask_type;
static_assert(kBlock % Lanes::size() == 0, "a block is whole vectors");

inline Lanes select(const Mask& m, const Lanes& if_true, const Lanes& if_false) {
  Lanes r = if_false;
  stdx::where(m, r) = if_true;
  return r;
}
inline Lanes load(const double* p) { return Lanes(p, stdx::element_aligned); }
inline void store(const Lanes& v, double* p) { v.copy_to(p, stdx::element_aligned); }

// Every lane of a filled block (lanes at and beyond the block's pair
// count hold stale inputs and are never read back). Explicit vectors
// (std::experimental::simd, libstdc++'s Parallelism TS): the loop is too
// branchy for the compiler's own vectoriser to if-convert.
inline void evaluate_block(Block& b, double dt) {
  const Lanes zero(0.0), one(1.0), two_thirds(kTwoThirds);
  for (int l = 0; l < kBlock; l += static_cast<int>(Lanes::size())) {
    Mask ok(true);  // every lane holds a bonded, peeling pair
    const Lanes dx = load(b.dx + l), dy = load(b.dy + l), dz = load(b.dz + l);
    const Lanes distance = stdx::sqrt((dx * dx + dy * dy) + dz * dz);
    const Lanes ri = load(b.ri + l), rj = load(b.rj + l);
    const Lanes overlap = ri + rj - distance;
    ok = ok && !(overlap < load(b.break_overlap + l));  // pulled beyond delta_f: breaks (scalar)

    // JkrNormal::evaluate on a bonded contact: the warm-started Newton solve.
    const Lanes a0 = load(b.a0 + l);
    const Lanes eff_r = load(b.eff_r + l);
    const Lanes s_guess = stdx::sqrt(load(b.prev_a + l) / a0);
    const Lanes d = overlap * eff_r / (a0 * a0);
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
    const Lanes a = a0 * s * s;
    const Lanes pc = load(b.pc + l);
    const Lanes p = Lanes(4.0) * pc * s3 * (s3 - one);

    // The pair loop's geometry.
    const Lanes ux = dx / distance, uy = dy / distance, uz = dz / distance;
    const Lanes sx = load(b.sx + l), sy = load(b.sy + l), sz = load(b.sz + l);
    const Lanes relx = load(b.rvx + l) + (sy * uz - sz * uy);
    const Lanes rely = load(b.rvy + l) + (sz * ux - sx * uz);
    const Lanes relz = load(b.rvz + l) + (sx * uy - sy * ux);
    const Lanes normal_speed = (relx * ux + rely * uy) + relz * uz;
    const Lanes step_dt(dt);
    const Lanes incx = (relx - normal_speed * ux) * step_dt;
    const Lanes incy = (rely - normal_speed * uy) * step_dt;
    const Lanes incz = (relz - normal_speed * uz) * step_dt;

    // ThorntonYinTangential::update, the Savkoor-Briggs peeling branch.
    const Lanes limit = load(b.friction + l) * (p + Lanes(2.0) * pc);
    ok = ok && limit > zero;
    const Lanes limit_sq = limit * limit;
    Lanes tvx = load(b.tx + l), tvy = load(b.ty + l), tvz = load(b.tz + l);
    const Lanes t_sq = (tvx * tvx + tvy * tvy) + tvz * tvz;
    const Lanes tn = (tvx * ux + tvy * uy) + tvz * uz;
    const Lanes px = tvx - tn * ux, py = tvy - tn * uy, pz = tvz - tn * uz;
    const Lanes r_sq = (px * px + py * py) + pz * pz;
    const Lanes scale = stdx::sqrt(t_sq / r_sq);
    const Mask has_t = t_sq > zero;
    const Mask rotates = has_t && r_sq > zero;
    const Lanes t_mag = select(rotates, stdx::sqrt(t_sq), zero);
    tvx = select(rotates, px * scale, select(has_t, zero, tvx));
    tvy = select(rotates, py * scale, select(has_t, zero, tvy));
    tvz = select(rotates, pz * scale, select(has_t, zero, tvz));
    const Lanes nd = (ux * incx + uy * incy) + uz * incz;
    const Lanes wx = ux * nd - incx, wy = uy * nd - incy, wz = uz * nd - incz;
    const Lanes g = load(b.eff_g + l);
    const Lanes e = load(b.eff_e + l);
    const Lanes c = Lanes(4.0) * e / (Lanes(3.0) * eff_r);
    const Lanes an = a;
    const Lanes sum = p + Lanes(2.0) * pc;
    const Lanes s0 = c * an * an * an - sum;
    const Lanes s0_sq = s0 * s0;
    const Lanes under_root = s0_sq - t_mag * t_mag * e / (Lanes(4.0) * g);
    const Lanes root = stdx::sqrt(select(under_root < zero, zero, under_root));
    const Lanes a3_raw = (sum + select(s0 < zero, -root, root)) / c;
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
    const Lanes ntx = tvx + k * wx, nty = tvy + k * wy, ntz = tvz + k * wz;
    const Lanes new_sq = (ntx * ntx + nty * nty) + ntz * ntz;
    ok = ok && !(new_sq >= limit_sq * Lanes(1.0 - thornton_yin_detail::kSlipSnap));  // sliding: scalar
    store(select(new_sq >= s0_sq * Lanes(4.0) * g / e, one, zero), b.peeled + l);
    store(a, b.new_a + l);
    store(p, b.new_p + l);
    store(ntx, b.ntx + l);
    store(nty, b.nty + l);
    store(ntz, b.ntz + l);
    store(ux, b.ux + l);
    store(uy, b.uy + l);
    store(uz, b.uz + l);
    store(-p * ux + ntx, b.fx + l);
    store(-p * uy + nty, b.fy + l);
    store(-p * uz + ntz, b.fz + l);
    store(overlap / stdx::min(ri, rj), b.overlap_ratio + l);
    store(select(ok, Lanes(kDone), Lanes(kScalar)), b.outcome + l);
  }
}

#pragma GCC diagnostic pop

// All pairs, in order. A bonded, peeling pair takes a lane of the block;
// any other pair that is not apart is queued for the scalar laws in its
// place; apart pairs (not bonded, not touching: the scalar loop's own test)
// are skipped as the scalar loop skips them. When the block is full the
// lanes are evaluated and the queue is applied in pair order, so every
// particle's forces are summed in the scalar loop's order.
// scalar_pair(PairEntry&) is the scalar loop's body (it adds its pair's
// forces itself); the diagnostics are the scalar loop's.
template <class ScalarPair>
void compute_contact_forces(ParticleArrays& p, std::vector<PairEntry>& pairs, double dt,
                            double& max_overlap_ratio, std::int64_t& contact_evaluations,
                            std::int64_t& batched_evaluations, ScalarPair&& scalar_pair) {
  // One block per thread, kept: zeroing 23 kB for every force evaluation
  // cost 3% of a run. Lanes past the last pair read zeros or an earlier
  // block's pairs, and are never read back.
  thread_local Block b{};
  constexpr int kQueue = 4 * kBlock;
  std::size_t queue[kQueue];
  int lane_of[kQueue];  // -1: scalar
  int queued = 0, lanes = 0;

  auto apply_lane = [&](PairEntry& pair, int l) {
    ContactHistory& h = pair.history;
    h.contact_radius_m = b.new_a[l];
    h.normal_force_n = b.new_p[l];
    h.tangential_force_n = Eigen::Vector3d(b.ntx[l], b.nty[l], b.ntz[l]);
    h.tangential_mode = 0;
    h.tangential_frame_reversed = false;
    h.turning_force_unload_n = 0.0;
    h.turning_force_reload_n = 0.0;
    if (b.peeled[l] != 0.0) h.peeling_done = true;
    ++contact_evaluations;
    ++batched_evaluations;
    const int i = pair.i, j = pair.j;
    const Eigen::Vector3d on_i(b.fx[l], b.fy[l], b.fz[l]);
    const Eigen::Vector3d unit(b.ux[l], b.uy[l], b.uz[l]);
    const Eigen::Vector3d& tangential = h.tangential_force_n;
    p.force_n[i] += on_i;
    p.force_n[j] -= on_i;
    p.torque_n_m[i] += (p.radius_m[i] * unit).cross(tangential);
    p.torque_n_m[j] += (p.radius_m[j] * unit).cross(tangential);
    if (b.overlap_ratio[l] > max_overlap_ratio) max_overlap_ratio = b.overlap_ratio[l];
  };
  auto flush = [&] {
    if (lanes > 0) evaluate_block(b, dt);
    for (int q = 0; q < queued; ++q) {
      PairEntry& pair = pairs[queue[q]];
      const int l = lane_of[q];
      if (l < 0 || static_cast<Outcome>(b.outcome[l]) == kScalar) {
        scalar_pair(pair);
      } else {
        apply_lane(pair, l);
      }
    }
    queued = 0;
    lanes = 0;
  };

  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const PairEntry& pair = pairs[k];
    const ContactHistory& h = pair.history;
    const PairProperties& q = pair.properties;
    const int i = pair.i, j = pair.j;
    if (!(h.bonded && !h.peeling_done && q.jkr_pull_off_force_n > 0.0)) {
      if (!h.bonded) {
        const double overlap = p.radius_m[i] + p.radius_m[j] - (p.position_m[j] - p.position_m[i]).norm();
        if (overlap < 0) continue;  // apart: nothing acts
      }
      queue[queued] = k;
      lane_of[queued++] = -1;
    } else {
      const int l = lanes++;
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
      b.eff_r[l] = q.effective_radius_m;
      b.eff_e[l] = q.effective_modulus_pa;
      b.eff_g[l] = q.effective_shear_modulus_pa;
      b.a0[l] = q.jkr_zero_load_radius_m;
      b.pc[l] = q.jkr_pull_off_force_n;
      b.break_overlap[l] = q.jkr_break_overlap_m;
      b.friction[l] = q.friction_coefficient;
      b.prev_a[l] = h.contact_radius_m;
      b.tx[l] = h.tangential_force_n.x();
      b.ty[l] = h.tangential_force_n.y();
      b.tz[l] = h.tangential_force_n.z();
      queue[queued] = k;
      lane_of[queued++] = l;
    }
    if (lanes == kBlock || queued == kQueue) flush();
  }
  flush();
}

}  // namespace sonodem::dem::bonded_jkr_batch
