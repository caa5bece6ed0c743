#include "coupling/pulse_field.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <utility>

namespace sonodem::dem {

PulseSignal PulseSignal::constant(double velocity_m_s) {
  if (!std::isfinite(velocity_m_s)) {
    throw std::invalid_argument("pulse: constant velocity must be finite");
  }
  PulseSignal s;
  s.velocity_m_s_ = {velocity_m_s};
  return s;
}

PulseSignal PulseSignal::table(std::vector<double> time_s, std::vector<double> velocity_m_s,
                               std::vector<double> acceleration_m_s2) {
  if (time_s.empty()) throw std::invalid_argument("pulse.table: no points");
  if (time_s.size() != velocity_m_s.size()) {
    throw std::invalid_argument("pulse.table: time_s and velocity_m_s differ in length");
  }
  if (!acceleration_m_s2.empty() && acceleration_m_s2.size() != time_s.size()) {
    throw std::invalid_argument("pulse.table: acceleration_m_s2 must be empty or as long as time_s");
  }
  const auto not_finite = [](double v) { return !std::isfinite(v); };
  if (std::any_of(time_s.begin(), time_s.end(), not_finite) ||
      std::any_of(velocity_m_s.begin(), velocity_m_s.end(), not_finite) ||
      std::any_of(acceleration_m_s2.begin(), acceleration_m_s2.end(), not_finite)) {
    throw std::invalid_argument("pulse.table: values must be finite");
  }
  if (std::adjacent_find(time_s.begin(), time_s.end(), [](double a, double b) { return !(a < b); }) !=
      time_s.end()) {
    throw std::invalid_argument("pulse.table: time_s must be strictly increasing");
  }
  PulseSignal s;
  s.time_s_ = std::move(time_s);
  s.velocity_m_s_ = std::move(velocity_m_s);
  s.acceleration_m_s2_ = std::move(acceleration_m_s2);
  return s;
}

PulseSignal::Value PulseSignal::at(double time_s) const {
  if (time_s_.empty()) return {velocity_m_s_.front(), 0.0};
  if (time_s < time_s_.front()) return {velocity_m_s_.front(), 0.0};
  if (time_s >= time_s_.back()) return {velocity_m_s_.back(), 0.0};
  // First point strictly after t: in [1, size - 1] since front <= t < back.
  const auto i = static_cast<std::size_t>(std::upper_bound(time_s_.begin(), time_s_.end(), time_s) -
                                          time_s_.begin());
  const double t0 = time_s_[i - 1];
  const double u0 = velocity_m_s_[i - 1];
  const double slope = (velocity_m_s_[i] - u0) / (time_s_[i] - t0);
  // The velocity is the interpolant either way (what drag sees); only the
  // rate comes from the column when there is one.
  return {u0 + slope * (time_s - t0), acceleration_m_s2_.empty() ? slope : acceleration_m_s2_[i - 1]};
}

PulseField::PulseField(const Eigen::Vector3d& centre_m, double bubble_radius_m, PulseSignal signal,
                       double fluid_density_kg_m3, double fluid_viscosity_pa_s)
    : centre_m_(centre_m),
      core_radius_m_(5.0 * bubble_radius_m),
      signal_(std::move(signal)),
      density_kg_m3_(fluid_density_kg_m3),
      viscosity_pa_s_(fluid_viscosity_pa_s) {
  if (!centre_m.allFinite()) throw std::invalid_argument("pulse: centre must be finite");
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(bubble_radius_m)) throw std::invalid_argument("pulse: bubble radius must be finite and positive");
  if (!positive(fluid_density_kg_m3) || !positive(fluid_viscosity_pa_s)) {
    throw std::invalid_argument("pulse: fluid density and viscosity must be finite and positive");
  }
}

Eigen::Vector3d PulseField::velocity(const Eigen::Vector3d& x_m, double time_s) const {
  const Eigen::Vector3d offset = x_m - centre_m_;
  const double r = offset.norm();
  if (!(r > 0.0)) return Eigen::Vector3d::Zero();
  const double u = signal_.velocity(time_s);
  if (r <= core_radius_m_) return (u / r) * offset;
  const double q = (core_radius_m_ / r) * (core_radius_m_ / r);
  return (u * q / r) * offset;
}

}  // namespace sonodem::dem
