// The gRPC adapter, on gRPC's callback API: each handler converts the
// request, calls the job backend (JobManager in the server, a fake in the
// adapter's test), and maps ServiceError to a grpc::Status. No simulation
// work runs here and no thread waits for a client: unary handlers finish
// before they return, WatchJob follows the backend's subscription
// (watch_reactor.hpp), DownloadResults reads the next chunk when the
// previous one is out (download_reactor.hpp).
//
// Authentication: with a TokenTable, every call must carry
// "authorization: Bearer <token>" of a known user (UNAUTHENTICATED
// otherwise, before the request is looked at), and acts as that user.
// Without one, every call is the "local" user with an admin's view (the
// behaviour of a server before authentication existed).
#pragma once

#include <optional>

#include "service/job_backend.hpp"
#include "service/token_table.hpp"
#include "service/watch_reactor.hpp"
#include "sonodem/v1/job_service.grpc.pb.h"

namespace sonodem::service {

class SimulationService final : public v1::SimulationService::CallbackService {
 public:
  // `tokens` (may be null: no authentication) must outlive the service.
  explicit SimulationService(JobBackend& jobs, const TokenTable* tokens = nullptr) : jobs_(jobs), tokens_(tokens) {}

  grpc::ServerUnaryReactor* SubmitJob(grpc::CallbackServerContext*, const v1::SubmitJobRequest*,
                                      v1::SubmitJobResponse*) override;
  grpc::ServerUnaryReactor* GetJob(grpc::CallbackServerContext*, const v1::GetJobRequest*, v1::Job*) override;
  grpc::ServerUnaryReactor* ListJobs(grpc::CallbackServerContext*, const v1::ListJobsRequest*,
                                     v1::ListJobsResponse*) override;
  grpc::ServerUnaryReactor* CancelJob(grpc::CallbackServerContext*, const v1::CancelJobRequest*, v1::Job*) override;
  grpc::ServerWriteReactor<v1::JobEvent>* WatchJob(grpc::CallbackServerContext*, const v1::WatchJobRequest*) override;
  grpc::ServerUnaryReactor* ListResults(grpc::CallbackServerContext*, const v1::ListResultsRequest*,
                                        v1::ListResultsResponse*) override;
  grpc::ServerUnaryReactor* ReadSeries(grpc::CallbackServerContext*, const v1::ReadSeriesRequest*,
                                       v1::Series*) override;
  grpc::ServerWriteReactor<v1::FileChunk>* DownloadResults(grpc::CallbackServerContext*,
                                                           const v1::DownloadResultsRequest*) override;

  // Ends every open watch stream with UNAVAILABLE (at shutdown, before the
  // server stops).
  void stop_streams() { watches_.stop_all(); }

 private:
  // The caller of a call, or nullopt with `refusal` set.
  std::optional<Caller> authenticate(const grpc::CallbackServerContext& context, grpc::Status& refusal) const;
  // Runs a unary handler's body as the authenticated caller.
  template <class Body>
  grpc::ServerUnaryReactor* unary(grpc::CallbackServerContext* context, Body&& body);

  JobBackend& jobs_;
  const TokenTable* tokens_;
  WatchStreams watches_;
};

}  // namespace sonodem::service
