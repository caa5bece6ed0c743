// `sonodem bench acoustic`: the speed of the acoustic stage on the paper's
// crucible, against the memory-bandwidth bound of this machine measured in
// the same run; and the paper scene's own acoustic stage (its bubble field
// with the collapses under the tip) as a job runs it.
#pragma once

#include "cli_common.hpp"

namespace sonodem::cli {

struct BenchOptions {
  double grid_spacing_m = 0.5e-3;
  int steps = 200;
  double paper_window_s = 6e-5;  // of the paper scene's acoustic stage; 0 skips it
};

int cmd_bench_acoustic(const GlobalOptions& g, const BenchOptions& options);

}  // namespace sonodem::cli
