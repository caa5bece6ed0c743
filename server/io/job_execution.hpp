// One run of a prepared scene, as the server's workers and `sonodem run`
// both do it: open the HDF5 result file, look the acoustic stage up in the
// cache, run the solver, and say how the run ended. Written once so the two
// cannot drift apart; each caller keeps only what is its own (the worker
// the store and its watchers, the CLI the terminal). Knows nothing of the
// job store or of gRPC.
#pragma once

#include <filesystem>
#include <string>
#include <utility>

#include "io/scene_codec.hpp"
#include "acoustic_stage/acoustic_stage_record.hpp"
#include "core/result_sink.hpp"
#include "core/run_control.hpp"
#include "plan/job_limits.hpp"

namespace sonodem::io {

struct JobOutcome {
  enum class Ending {
    kSucceeded,     // ran to the scene's end time
    kCancelled,     // a stop request ended it early (report.sim_time_reached_s says where)
    kSolverFailed,  // the solver gave up (SolverError): error, error_sim_time_s
    kError,         // anything else, e.g. the result file could not be written: error
  };

  Ending ending = Ending::kSucceeded;
  // The run's report; after kSolverFailed what ran until the failure
  // (effects, warnings, the finished stages' summaries); empty after kError.
  RunReport report;
  std::string error;            // kSolverFailed and kError
  double error_sim_time_s = 0;  // kSolverFailed: the simulated time where the solver stopped
  // kError because the job went past one of its limits (memory, wall time,
  // CPU time), not because something is broken: RESOURCE_EXHAUSTED.
  bool over_limit = false;

  static JobOutcome failed(std::string error, bool over_limit = false) {
    JobOutcome o;
    o.ending = Ending::kError;
    o.error = std::move(error);
    o.over_limit = over_limit;
    return o;
  }
};

// Runs `prepared` (which must have no violations: from io::prepare at
// admission, or io::restore_prepared of a stored canonical scene) as it is,
// without preparing or validating it again, into a new result file
// at `result_file`, with the stop flag, progress callback and threads of
// `control`. With a cache, a stored acoustic stage for the same acoustic
// inputs is replayed and a computed one stored. Never throws: every failure
// is an outcome, and the result file (when it could be opened) records it.
// With a finite output_limit the run is stopped (kSolverFailed, naming the
// limit and its option) before the result file's data passes it
// (io/output_budget_sink.hpp).
JobOutcome execute_job(const PreparedScene& prepared, const std::filesystem::path& result_file,
                       RunControl& control, AcousticStageCache* acoustic_cache, const JobLimit& output_limit = {});

}  // namespace sonodem::io
