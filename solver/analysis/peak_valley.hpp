// The paper's Table VI for one cluster: each valley of the dR/dt trace and
// the peak that follows it, with the valley-to-peak swing (what drives
// breakup, docs/physics.md section 6).
#pragma once

#include <span>
#include <vector>

namespace sonodem::analysis {

struct ValleyPeak {
  double valley_time_s = 0, valley_value = 0;
  double peak_time_s = 0, peak_value = 0;
  double swing() const { return peak_value - valley_value; }
};

// Local minima and the next local maxima of a sampled trace, ignoring
// wiggles smaller than min_swing (absolute, in the trace's unit): a valley
// counts once the trace has risen min_swing above it, and its peak once the
// trace has fallen min_swing below that. Pairs in time order; a rise still
// going on at the end of the trace is not a peak.
std::vector<ValleyPeak> valley_peak_table(std::span<const double> time_s, std::span<const double> value,
                                          double min_swing);

}  // namespace sonodem::analysis
