#include "io/job_execution.hpp"

#include <cmath>

#include "io/acoustic_cache.hpp"
#include "io/hdf5_result_writer.hpp"
#include "io/output_budget_sink.hpp"
#include "run/simulation.hpp"
#include "core/solver_error.hpp"

namespace sonodem::io {

JobOutcome execute_job(const PreparedScene& prepared, const std::filesystem::path& result_file,
                       RunControl& control, AcousticStageCache* acoustic_cache, const JobLimit& output_limit) {
  JobOutcome outcome;
  try {
    // The file carries the validated scene (every default explicit), so a
    // result can be read and rerun without the job that made it.
    Hdf5ResultWriter writer(result_file, scene_to_json(prepared.validated, true));
    AcousticReuse reuse;
    if (acoustic_cache) reuse = {acoustic_cache, acoustic_stage_key(prepared.validated)};
    OutputBudgetSink budget(writer, output_limit);
    ResultSink& sink = std::isfinite(output_limit.value) ? static_cast<ResultSink&>(budget) : writer;
    outcome.report = run_simulation(prepared.resolved, sink, control, reuse);
    outcome.ending = outcome.report.cancelled ? JobOutcome::Ending::kCancelled : JobOutcome::Ending::kSucceeded;
  } catch (const SolverError& e) {
    outcome.ending = JobOutcome::Ending::kSolverFailed;
    outcome.error = e.what();
    outcome.error_sim_time_s = e.sim_time_s();
    outcome.report = e.partial_report();
  } catch (const std::exception& e) {
    outcome = JobOutcome::failed(e.what());
  }
  return outcome;
}

}  // namespace sonodem::io
