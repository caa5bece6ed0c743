// The particles of one DEM system as a structure of arrays: each attribute
// contiguous, so the integrator's loops stream through memory.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace sonodem::dem {

struct ParticleArrays {
  std::vector<Eigen::Vector3d> position_m;
  std::vector<Eigen::Vector3d> velocity_m_s;
  std::vector<Eigen::Vector3d> angular_velocity_rad_s;
  std::vector<Eigen::Vector3d> force_n;
  std::vector<Eigen::Vector3d> torque_n_m;
  std::vector<double> radius_m;
  std::vector<double> mass_kg;
  std::vector<double> inverse_mass;
  std::vector<double> inverse_inertia;  // 1 / (2/5 m R^2), solid spheres
  std::vector<int> cluster;             // index of the cluster (or group) it belongs to

  std::size_t size() const { return radius_m.size(); }

  void add(const Eigen::Vector3d& x, const Eigen::Vector3d& v, const Eigen::Vector3d& w, double radius,
           double density, int cluster_index) {
    const double mass = density * 4.0 / 3.0 * 3.14159265358979323846 * radius * radius * radius;
    position_m.push_back(x);
    velocity_m_s.push_back(v);
    angular_velocity_rad_s.push_back(w);
    force_n.emplace_back(Eigen::Vector3d::Zero());
    torque_n_m.emplace_back(Eigen::Vector3d::Zero());
    radius_m.push_back(radius);
    mass_kg.push_back(mass);
    inverse_mass.push_back(1.0 / mass);
    inverse_inertia.push_back(1.0 / (0.4 * mass * radius * radius));
    cluster.push_back(cluster_index);
  }
};

// torque += (r u) x t: the torque of a tangential force t acting at r u
// from the centre, exactly as Eigen's `torque += (r * u).cross(t)` computes
// it (component by component, (a1 t2 - a2 t1, a2 t0 - a0 t2, a0 t1 - a1 t0)
// with a = r u), written out in scalars. Why: for Eigen's form GCC packed
// the cross product's x and y through two 8-byte stack stores into one
// 16-byte load for the add, a store-forwarding stall that was 45% of the
// dense cluster workload's time (two per contact).
[[gnu::always_inline]] inline void add_lever_torque(Eigen::Vector3d& torque, double r, double ux, double uy,
                                                    double uz, double tx, double ty, double tz) {
  const double ax = r * ux, ay = r * uy, az = r * uz;
  const double cx = ay * tz - az * ty;
  const double cy = az * tx - ax * tz;
  const double cz = ax * ty - ay * tx;
  double* out = torque.data();
  out[0] += cx;
  out[1] += cy;
  out[2] += cz;
}

}  // namespace sonodem::dem
