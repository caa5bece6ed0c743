// What the acoustic stage hands the DEM in the coupled scene: per cluster
// (in cluster order), the bubble wall velocity dR/dt of the cell under its
// centre and the acoustic velocity there, at every acoustic step. The
// source is the acoustic stage that ran or the replay of a stored one.
#pragma once

#include <vector>

namespace sonodem {

struct ClusterTraces {
  std::vector<std::vector<double>> time_s, wall_velocity_m_s, velocity_r_m_s, velocity_z_m_s;
};

class ClusterTraceSource {
 public:
  virtual ~ClusterTraceSource() = default;
  // Complete once the source's stage has run.
  virtual const ClusterTraces& cluster_traces() const = 0;
};

}  // namespace sonodem
