// What the acoustic stage hands the DEM in the coupled scene: per cluster
// (in cluster order), the bubble wall velocity dR/dt of the cell under its
// centre and the acoustic velocity there, at every acoustic step. The
// source is the acoustic stage that ran or the replay of a stored one.
//
// wall_acceleration_m_s2[k] is the bubble integrator's mean d2R/dt2 over the
// acoustic step from time_s[k] to time_s[k + 1] (BubbleField::
// step_mean_wall_acceleration), so wall_velocity[k] + wall_acceleration[k] *
// (time_s[k + 1] - time_s[k]) = wall_velocity[k + 1] to rounding; the last
// sample's is 0 (no step follows it; the pulse is held after the trace).
// It is the pulse's dU/dt (PulseSignal::table), taken from the bubble model
// rather than rebuilt from whatever sampling the trace ends up at.
#pragma once

#include <vector>

namespace sonodem {

struct ClusterTraces {
  std::vector<std::vector<double>> time_s, wall_velocity_m_s, wall_acceleration_m_s2, velocity_r_m_s,
      velocity_z_m_s;
};

class ClusterTraceSource {
 public:
  virtual ~ClusterTraceSource() = default;
  // Complete once the source's stage has run.
  virtual const ClusterTraces& cluster_traces() const = 0;
};

}  // namespace sonodem
