// The solver's cost estimate (solver/plan/cost_estimate.hpp) as the API's
// message, for SubmitJob's response.
#pragma once

#include "plan/cost_estimate.hpp"
#include "plan/expected_error.hpp"
#include "sonodem/v1/job_service.pb.h"

namespace sonodem::io {

v1::CostEstimate to_proto(const CostEstimate& estimate, const std::vector<ExpectedError>& errors = {});
// Adds b to a: the estimate of a sweep is the sum over its children (the
// counts and wall times add; memory is the largest child's, as the
// children run one per worker).
void accumulate(v1::CostEstimate& a, const v1::CostEstimate& b);

}  // namespace sonodem::io
