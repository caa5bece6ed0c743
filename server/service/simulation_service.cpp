#include "service/simulation_service.hpp"

#include <filesystem>

#include "io/hdf5_result_reader.hpp"
#include "service/download_reactor.hpp"
#include "service/status_mapping.hpp"

namespace sonodem::service {
namespace {

grpc::ServerUnaryReactor* finished(grpc::CallbackServerContext* context, const grpc::Status& status) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  reactor->Finish(status);
  return reactor;
}

}  // namespace

grpc::ServerUnaryReactor* SimulationService::SubmitJob(grpc::CallbackServerContext* context,
                                                       const v1::SubmitJobRequest* request,
                                                       v1::SubmitJobResponse* response) {
  return finished(context, guarded([&] { *response = jobs_.submit(*request); }));
}

grpc::ServerUnaryReactor* SimulationService::GetJob(grpc::CallbackServerContext* context,
                                                    const v1::GetJobRequest* request, v1::Job* response) {
  return finished(context, guarded([&] {
                    require_job_id(request->job_id());
                    *response = jobs_.get(request->job_id());
                  }));
}

grpc::ServerUnaryReactor* SimulationService::ListJobs(grpc::CallbackServerContext* context,
                                                      const v1::ListJobsRequest* request,
                                                      v1::ListJobsResponse* response) {
  return finished(context, guarded([&] { *response = jobs_.list(*request); }));
}

grpc::ServerUnaryReactor* SimulationService::CancelJob(grpc::CallbackServerContext* context,
                                                       const v1::CancelJobRequest* request, v1::Job* response) {
  return finished(context, guarded([&] {
                    require_job_id(request->job_id());
                    *response = jobs_.cancel(request->job_id());
                  }));
}

grpc::ServerWriteReactor<v1::JobEvent>* SimulationService::WatchJob(grpc::CallbackServerContext*,
                                                                    const v1::WatchJobRequest* request) {
  return WatchReactor::start(jobs_, watches_, *request);
}

grpc::ServerUnaryReactor* SimulationService::ListResults(grpc::CallbackServerContext* context,
                                                         const v1::ListResultsRequest* request,
                                                         v1::ListResultsResponse* response) {
  return finished(context, guarded([&] {
                    require_job_id(request->job_id());
                    const auto path = jobs_.result_path(request->job_id());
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
                  }));
}

grpc::ServerUnaryReactor* SimulationService::ReadSeries(grpc::CallbackServerContext* context,
                                                        const v1::ReadSeriesRequest* request, v1::Series* response) {
  return finished(context, guarded([&] {
                    require_job_id(request->job_id());
                    if (request->name().empty()) {
                      throw ServiceError(ErrorCode::kInvalidArgument, "series name is empty",
                                         {{"name", "", "a series such as bubble/radius (see ListResults)", ""}});
                    }
                    const auto path = jobs_.result_path(request->job_id());
                    io::Hdf5ResultReader reader(path, path.filename().string());
                    const auto data = reader.read_series(request->name(), request->offset(), request->limit());
                    response->set_name(data.name);
                    response->set_unit(data.unit);
                    response->mutable_time_s()->Add(data.time_s.begin(), data.time_s.end());
                    response->mutable_value()->Add(data.value.begin(), data.value.end());
                    response->set_total_samples(data.total_samples);
                  }));
}

grpc::ServerWriteReactor<v1::FileChunk>* SimulationService::DownloadResults(
    grpc::CallbackServerContext*, const v1::DownloadResultsRequest* request) {
  return DownloadReactor::start(jobs_, *request);
}

}  // namespace sonodem::service
