// The knob runners of `sonodem-study accuracy` (study_command.hpp): each
// drives the solver library in this process (scenes through
// run_simulation with an in-memory sink, or the acoustic solver and the DEM
// system directly where a reference problem needs an initial state no
// scene can express) and returns one row per setting. Nothing here touches
// gRPC, SQLite or HDF5.
#pragma once

#include <string>
#include <vector>

#include "study_command.hpp"

namespace sonodem::study {

struct KnobSpec {
  const char* name;
  const char* summary;
  KnobResult (*run)(const StudyOptions& options);
};

// Every knob, in the order the study runs them; the last, "calibration",
// measures the cost model's per-unit costs (solver/plan/cost_estimate.hpp)
// and compares its prediction with measured runs.
const std::vector<KnobSpec>& knob_specs();

}  // namespace sonodem::study
