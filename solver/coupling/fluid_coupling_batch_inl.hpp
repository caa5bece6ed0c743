// FluidCoupling::add_all, the batched part of fluid_coupling.hpp (which
// includes this file at its end): the fluid forces and torques of every
// particle of a system, simd::kWidth particles at a time.
//
// Why: at gamma = 0.2 the paper scene's clusters break within microseconds
// and the DEM's time goes to its 2970 particles, not its contacts
// (FluidCoupling::add was 46% of a profile). The scalar add() is a chain of
// dependent square roots and divides per particle; lanes overlap them.
//
// Bit for bit add()'s results: each lane performs add()'s operations (the
// pulse field's sample, then each force's kernel, summed onto a zero force
// in add()'s order) exactly, with selects for the field's centre, core and
// far branches. With a void fraction other than 1 (drag's porosity needs a
// per-particle pow), or no force that reads the fluid, add_all() calls
// add() per particle instead.
// FluidCouplingBatch.* compares the two on random particles.
#pragma once

#include <algorithm>
#include <cstddef>

#include "core/simd_lanes.hpp"

namespace sonodem::dem {

inline void FluidCoupling::add_all(const SignalsAt& now, const std::vector<int>& local_cluster,
                                   ParticleArrays& p) const {
  const std::size_t n = p.size();
  // Nothing to batch without a force that reads the fluid (at most
  // buoyancy, one product), or with eps != 1.
  if (!reads_fluid_ || void_fraction_ != 1.0) {
    RadiusTerms terms;
    for (std::size_t k = 0; k < n; ++k) {
      p.force_n[k].setZero();
      p.torque_n_m[k].setZero();
      radius_terms(p.radius_m[k], terms);
      add(now, terms, local_cluster[p.cluster[k]], p.position_m[k], p.velocity_m_s[k],
          p.angular_velocity_rad_s[k], p.mass_kg[k], p.force_n[k], p.torque_n_m[k]);
    }
    return;
  }
  using simd::Lanes;
  using simd::load;
  using simd::Mask;
  using simd::select;
  using simd::store;
  constexpr int W = simd::kWidth;
  // From here on some force reads the fluid.
  // One particle per lane, the last particle repeated to fill a short
  // group (its lanes are computed and dropped).
  struct Inputs {
    double x[W], y[W], z[W], vx[W], vy[W], vz[W], wx[W], wy[W], wz[W];
    double cx[W], cy[W], cz[W], core[W], u[W], rate[W], fvx[W], fvy[W], fvz[W], frx[W], fry[W], frz[W];
    double radius[W], mass[W];
  };
  // Two, filled one group ahead: a vector load right after the eight scalar
  // stores that filled it cannot take its data from them (no store
  // forwarding into a wider load) and waits for them to reach the cache;
  // one group later they have.
  Inputs staged[2];
  struct Outputs {
    double fx[W], fy[W], fz[W], tx[W], ty[W], tz[W];
  } out;
  const Lanes zero(0.0), rho(fluid_density_kg_m3_), mu(fluid_viscosity_pa_s_);
  const bool flow = !acoustic_flow_.empty();
  // Lane l of three component arrays from a 3-vector.
  auto put = [](const Eigen::Vector3d& v, int l, double* x, double* y, double* z) {
    x[l] = v.x();
    y[l] = v.y();
    z[l] = v.z();
  };
  auto fill = [&](Inputs& in, std::size_t start) {
    const std::size_t count = std::min<std::size_t>(W, n - start);
    for (int l = 0; l < W; ++l) {
      const std::size_t k = start + std::min<std::size_t>(static_cast<std::size_t>(l), count - 1);
      put(p.position_m[k], l, in.x, in.y, in.z);
      put(p.velocity_m_s[k], l, in.vx, in.vy, in.vz);
      put(p.angular_velocity_rad_s[k], l, in.wx, in.wy, in.wz);
      in.radius[l] = p.radius_m[k];
      in.mass[l] = p.mass_kg[k];
      const auto c = static_cast<std::size_t>(local_cluster[p.cluster[k]]);
      const PulseField& field = fields_[c];
      put(field.centre_m(), l, in.cx, in.cy, in.cz);
      in.core[l] = field.core_radius_m();
      in.u[l] = now.pulse[c].velocity_m_s;
      in.rate[l] = now.pulse[c].rate_m_s2;
      if (flow) {
        put(now.flow_velocity[c], l, in.fvx, in.fvy, in.fvz);
        put(now.flow_rate[c], l, in.frx, in.fry, in.frz);
      }
    }
  };
  if (n > 0) fill(staged[0], 0);
  for (std::size_t start = 0, group = 0; start < n; start += W, ++group) {
    const std::size_t count = std::min<std::size_t>(W, n - start);
    if (start + W < n) fill(staged[(group + 1) % 2], start + W);
    const Inputs& in = staged[group % 2];
    const Lanes mass = load(in.mass), radius = load(in.radius);
    // add() sums onto the zeroed force and torque.
    Lanes fx = zero, fy = zero, fz = zero, tx = zero, ty = zero, tz = zero;
    if (buoyancy_) {
      const Lanes b = Lanes(buoyancy_factor_) * mass;
      fx = fx + b * Lanes(gravity_m_s2_.x());
      fy = fy + b * Lanes(gravity_m_s2_.y());
      fz = fz + b * Lanes(gravity_m_s2_.z());
    }
    {
      // PulseField::sample.
      const Lanes ox = load(in.x) - load(in.cx), oy = load(in.y) - load(in.cy), oz = load(in.z) - load(in.cz);
      const Lanes r = simd::stdx::sqrt((ox * ox + oy * oy) + oz * oz);
      const Mask centre = !(r > zero);
      const Lanes hx = ox / r, hy = oy / r, hz = oz / r;
      const Lanes core = load(in.core), u = load(in.u), rate = load(in.rate);
      const Mask inside = r <= core;
      const Lanes q = (core / r) * (core / r);
      const Lanes v_r = u * q;
      const Lanes speed_along = select(inside, u, v_r);
      const Lanes rate_along = select(inside, rate, rate * q - Lanes(2.0) * v_r * v_r / r);
      Lanes svx = select(centre, zero, speed_along * hx);
      Lanes svy = select(centre, zero, speed_along * hy);
      Lanes svz = select(centre, zero, speed_along * hz);
      Lanes smx = select(centre, zero, rate_along * hx);
      Lanes smy = select(centre, zero, rate_along * hy);
      Lanes smz = select(centre, zero, rate_along * hz);
      if (flow) {
        svx = svx + load(in.fvx);
        svy = svy + load(in.fvy);
        svz = svz + load(in.fvz);
        smx = smx + load(in.frx);
        smy = smy + load(in.fry);
        smz = smz + load(in.frz);
      }
      const Lanes vx = load(in.vx), vy = load(in.vy), vz = load(in.vz);
      const Lanes wx = load(in.wx), wy = load(in.wy), wz = load(in.wz);
      if (drag_) {
        // di_felice_radius_terms and di_felice_drag_force at eps = 1.
        const Lanes k = rho * Lanes(void_fraction_) * Lanes(2.0) * radius / mu;
        const Lanes root_offset = Lanes(4.8) / simd::stdx::sqrt(k);
        const Lanes area = Lanes(std::numbers::pi) * radius * radius;
        const Lanes rx = svx - vx, ry = svy - vy, rz = svz - vz;
        const Lanes speed = simd::stdx::sqrt((rx * rx + ry * ry) + rz * rz);
        const Lanes root = Lanes(0.63) * simd::stdx::sqrt(speed) + root_offset;
        const Lanes speed_times_cd = root * root;
        const Lanes coefficient = Lanes(0.5) * rho * speed_times_cd * area * Lanes(1.0);
        fx = fx + coefficient * rx;
        fy = fy + coefficient * ry;
        fz = fz + coefficient * rz;
      }
      if (pressure_gradient_) {
        const Lanes m = Lanes(pressure_gradient_factor_) * mass;
        fx = fx + m * smx;
        fy = fy + m * smy;
        fz = fz + m * smz;
      }
      if (added_mass_) {
        const Lanes m = Lanes(added_mass_factor_) * mass;
        fx = fx + m * smx;
        fy = fy + m * smy;
        fz = fz + m * smz;
      }
      // The pulse field has no vorticity: saffman_lift_force returns zero
      // (|Omega| = 0), and the Magnus forms see Omega = 0.
      if (saffman_) {
        fx = fx + zero;
        fy = fy + zero;
        fz = fz + zero;
      }
      if (magnus_) {
        const Lanes r3 = radius * radius * radius;
        // rubinow_keller_lift_from_coefficient: pi R^3 rho_f (w - Omega/2) x (u - v).
        const Lanes lift = Lanes(std::numbers::pi) * r3 * rho;
        const Lanes half_vorticity = Lanes(0.5) * zero;
        const Lanes sx = wx - half_vorticity, sy = wy - half_vorticity, sz = wz - half_vorticity;
        const Lanes qx = vx - svx, qy = vy - svy, qz = vz - svz;
        fx = fx + lift * (sy * qz - sz * qy);
        fy = fy + lift * (sz * qx - sx * qz);
        fz = fz + lift * (sx * qy - sy * qx);
        // rotational_drag_torque_from_coefficient: 8 pi mu R^3 (Omega/2 - w).
        const Lanes drag = Lanes(8.0 * std::numbers::pi) * mu * r3;
        tx = tx + drag * (half_vorticity - wx);
        ty = ty + drag * (half_vorticity - wy);
        tz = tz + drag * (half_vorticity - wz);
      }
    }
    store(fx, out.fx);
    store(fy, out.fy);
    store(fz, out.fz);
    store(tx, out.tx);
    store(ty, out.ty);
    store(tz, out.tz);
    for (std::size_t l = 0; l < count; ++l) {
      p.force_n[start + l] = Eigen::Vector3d(out.fx[l], out.fy[l], out.fz[l]);
      p.torque_n_m[start + l] = Eigen::Vector3d(out.tx[l], out.ty[l], out.tz[l]);
    }
  }
}

}  // namespace sonodem::dem
