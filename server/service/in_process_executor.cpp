#include "service/in_process_executor.hpp"

#include "io/scene_codec.hpp"

namespace sonodem::service {

io::JobOutcome InProcessExecutor::run(const JobLaunch& job, RunControl& control) {
  try {
    const io::PreparedScene prepared = io::restore_prepared(*job.scene);
    if (!prepared.violations.empty()) {
      return io::JobOutcome::failed("the job's scene is not a runnable scene: " + io::describe(prepared.violations));
    }
    return io::execute_job(prepared, job.result_file, control, acoustic_cache_, job.output_limit);
  } catch (const std::exception& e) {
    return io::JobOutcome::failed(e.what());
  }
}

}  // namespace sonodem::service
