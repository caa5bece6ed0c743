// `sonodem bench dem`: particle-steps and contact-steps per second of the
// DEM stage on a dense, a broken-up and a coupled workload, at each thread
// count, as a table or (-o json) one record per run.
#pragma once

#include <string>
#include <vector>

#include "cli_common.hpp"

namespace sonodem::cli {

struct DemBenchOptions {
  std::vector<std::string> workloads{"dense", "broken", "coupled"};
  std::vector<int> threads{1, 2};
  int repeats = 3;
  int dense_steps = 2000;
  double coupled_window_s = 2e-6;
};

int cmd_bench_dem(const GlobalOptions& g, const DemBenchOptions& options);

}  // namespace sonodem::cli
