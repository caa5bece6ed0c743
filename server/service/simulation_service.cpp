#include "service/simulation_service.hpp"

#include <filesystem>

#include "io/hdf5_result_reader.hpp"
#include "service/download_reactor.hpp"
#include "service/error_hygiene.hpp"
#include "service/refused_stream.hpp"
#include "service/status_mapping.hpp"

namespace sonodem::service {
namespace {

grpc::ServerUnaryReactor* finished(grpc::CallbackServerContext* context, const grpc::Status& status) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  reactor->Finish(status);
  return reactor;
}

// The same answer for a missing, malformed and unknown token: which of
// them it was helps only someone guessing.
constexpr std::string_view kUnauthenticated =
    "this server needs a bearer token (metadata \"authorization: Bearer <token>\"; the CLI reads "
    "--token or SONODEM_TOKEN); none was given or it is not one of this server's";

}  // namespace

std::optional<Caller> SimulationService::authenticate(const grpc::CallbackServerContext& context,
                                                      grpc::Status& refusal) const {
  if (!tokens_) return Caller{store::kLocalOwner, /*admin=*/true};
  const auto& metadata = context.client_metadata();
  const auto range = metadata.equal_range("authorization");
  // Exactly one authorization value: two would leave which one counts to
  // the reader.
  if (range.first != range.second && std::next(range.first) == range.second) {
    const std::string_view value(range.first->second.data(), range.first->second.size());
    if (const auto token = bearer_token(value)) {
      if (auto caller = tokens_->find(*token)) return caller;
    }
  }
  refusal = public_status(grpc::StatusCode::UNAUTHENTICATED, kUnauthenticated);
  return std::nullopt;
}

template <class Body>
grpc::ServerUnaryReactor* SimulationService::unary(grpc::CallbackServerContext* context, Body&& body) {
  grpc::Status refusal;
  const auto caller = authenticate(*context, refusal);
  if (!caller) return finished(context, refusal);
  return finished(context, guarded([&] { body(*caller); }));
}

grpc::ServerUnaryReactor* SimulationService::SubmitJob(grpc::CallbackServerContext* context,
                                                       const v1::SubmitJobRequest* request,
                                                       v1::SubmitJobResponse* response) {
  return unary(context, [&](const Caller& caller) {
    *response = jobs_.submit(caller, *request);
    if (response->has_job()) make_public(*response->mutable_job());  // validate_only has none
  });
}

grpc::ServerUnaryReactor* SimulationService::GetJob(grpc::CallbackServerContext* context,
                                                    const v1::GetJobRequest* request, v1::Job* response) {
  return unary(context, [&](const Caller& caller) {
    require_job_id(request->job_id());
    *response = jobs_.get(caller, request->job_id());
    make_public(*response);
  });
}

grpc::ServerUnaryReactor* SimulationService::ListJobs(grpc::CallbackServerContext* context,
                                                      const v1::ListJobsRequest* request,
                                                      v1::ListJobsResponse* response) {
  return unary(context, [&](const Caller& caller) {
    *response = jobs_.list(caller, *request);
    for (auto& job : *response->mutable_jobs()) make_public(job);
  });
}

grpc::ServerUnaryReactor* SimulationService::CancelJob(grpc::CallbackServerContext* context,
                                                       const v1::CancelJobRequest* request, v1::Job* response) {
  return unary(context, [&](const Caller& caller) {
    require_job_id(request->job_id());
    *response = jobs_.cancel(caller, request->job_id());
    make_public(*response);
  });
}

grpc::ServerWriteReactor<v1::JobEvent>* SimulationService::WatchJob(grpc::CallbackServerContext* context,
                                                                    const v1::WatchJobRequest* request) {
  grpc::Status refusal;
  const auto caller = authenticate(*context, refusal);
  if (!caller) return RefusedStream<v1::JobEvent>::start(refusal);
  return WatchReactor::start(jobs_, watches_, *caller, *request);
}

grpc::ServerUnaryReactor* SimulationService::ListResults(grpc::CallbackServerContext* context,
                                                         const v1::ListResultsRequest* request,
                                                         v1::ListResultsResponse* response) {
  return unary(context, [&](const Caller& caller) {
    require_job_id(request->job_id());
    const auto path = jobs_.result_path(caller, request->job_id());
    // Messages name the file, not the data directory.
    io::Hdf5ResultReader reader(path, path.filename().string());
    response->set_job_id(request->job_id());
    for (const auto& d : reader.datasets()) {
      auto* info = response->add_datasets();
      info->set_path(d.path);
      for (auto n : d.shape) info->add_shape(n);
      info->set_dtype(d.dtype);
      info->set_unit(d.unit);
    }
    for (const auto& s : reader.series_names()) response->add_series(s);
    response->set_file_size_bytes(std::filesystem::file_size(path));
  });
}

grpc::ServerUnaryReactor* SimulationService::ReadSeries(grpc::CallbackServerContext* context,
                                                        const v1::ReadSeriesRequest* request, v1::Series* response) {
  return unary(context, [&](const Caller& caller) {
    require_job_id(request->job_id());
    if (request->name().empty()) {
      throw ServiceError(ErrorCode::kInvalidArgument, "series name is empty",
                         {{"name", "", "a series such as bubble/radius (see ListResults)", ""}});
    }
    const auto path = jobs_.result_path(caller, request->job_id());
    io::Hdf5ResultReader reader(path, path.filename().string());
    const auto data = reader.read_series(request->name(), request->offset(), request->limit());
    response->set_name(data.name);
    response->set_unit(data.unit);
    response->mutable_time_s()->Add(data.time_s.begin(), data.time_s.end());
    response->mutable_value()->Add(data.value.begin(), data.value.end());
    response->set_total_samples(data.total_samples);
  });
}

grpc::ServerWriteReactor<v1::FileChunk>* SimulationService::DownloadResults(
    grpc::CallbackServerContext* context, const v1::DownloadResultsRequest* request) {
  grpc::Status refusal;
  const auto caller = authenticate(*context, refusal);
  if (!caller) return RefusedStream<v1::FileChunk>::start(refusal);
  return DownloadReactor::start(jobs_, *caller, *request);
}

}  // namespace sonodem::service
