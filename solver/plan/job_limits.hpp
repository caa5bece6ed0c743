// Per-job limits on what a scene's cost estimate (plan/cost_estimate.hpp)
// predicts: memory, wall time, bytes of the result file. The server refuses
// a scene over any of them at admission (RESOURCE_EXHAUSTED) and holds the
// run to them (the output cap while writing); `sonodem run` applies none
// unless asked. Each limit carries the name of the option that sets it, so
// a refusal tells the user what to change.
#pragma once

#include <limits>
#include <string>

#include "plan/cost_estimate.hpp"
#include "scene/field_violation.hpp"

namespace sonodem {

struct JobLimit {
  double value = std::numeric_limits<double>::infinity();  // bytes or seconds; inf: none
  std::string option;                                       // e.g. "--max-job-memory-gib"
};

struct JobLimits {
  JobLimit memory_bytes;
  JobLimit wall_s;  // the estimate's total_wall_s on the job's threads
  JobLimit output_bytes;
};

// One violation per limit the estimate exceeds: field "cost_estimate.<what>",
// the estimate, "<= limit (option)", and what dominates the estimate.
FieldViolations check_job_limits(const CostEstimate& estimate, const JobLimits& limits);

}  // namespace sonodem
