// What the gRPC adapter needs from the server's core, and nothing more:
// SimulationService depends on this interface only, so it is tested
// against a fake (tests/unit/test_service_adapter.cpp) and JobManager is
// tested without gRPC.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "service/caller.hpp"
#include "service/subscription.hpp"
#include "sonodem/v1/job_service.pb.h"

namespace sonodem::service {

// Every method throws ServiceError for a failure the client should see
// with its code (the adapter maps it one to one to a grpc::Status); any
// other exception becomes INTERNAL. Called from gRPC's threads, several at
// once, and expected to return quickly. Every method acts for `caller`: a
// job the caller may not see is NOT_FOUND, exactly like a missing one.
class JobBackend {
 public:
  virtual ~JobBackend() = default;

  virtual v1::SubmitJobResponse submit(const Caller& caller, const v1::SubmitJobRequest& request) = 0;
  virtual v1::Job get(const Caller& caller, const std::string& job_id) = 0;
  virtual v1::ListJobsResponse list(const Caller& caller, const v1::ListJobsRequest& request) = 0;
  virtual v1::Job cancel(const Caller& caller, const std::string& job_id) = 0;

  // Calls `callback` with the job's event now (the samples after
  // since_revision) before returning, then at every revision change with
  // the samples since the previous call: one call at a time, in revision
  // order, with no lock of the backend held. NOT_FOUND for an unknown job.
  // Destroying the handle unsubscribes and touches nothing else.
  virtual std::unique_ptr<Subscription> subscribe(const Caller& caller, const std::string& job_id,
                                                  std::int64_t since_revision, JobEventCallback callback) = 0;

  // The result file of an ended job.
  virtual std::filesystem::path result_path(const Caller& caller, const std::string& job_id) = 0;
};

}  // namespace sonodem::service
