// DownloadResults' stream: the job's HDF5 result file in chunks, one write
// in flight at a time, the next chunk read when the previous one is out.
#pragma once

#include <grpcpp/grpcpp.h>

#include <cstdint>
#include <fstream>
#include <string>

#include "service/job_backend.hpp"
#include "sonodem/v1/job_service.pb.h"

namespace sonodem::service {

class DownloadReactor final : public grpc::ServerWriteReactor<v1::FileChunk> {
 public:
  // Opens the result file and writes the first chunk; a failure (no such
  // job, not ended, no file, a chunk size over the limit) finishes the
  // stream with that status. gRPC owns the reactor; it deletes itself in
  // OnDone.
  static DownloadReactor* start(JobBackend& jobs, const Caller& caller, const v1::DownloadResultsRequest& request);

  void OnWriteDone(bool ok) override;
  void OnDone() override { delete this; }

 private:
  DownloadReactor() = default;
  // Reads the next chunk and writes it, or finishes at the end of the file.
  void write_next();

  std::ifstream in_;
  std::uint64_t total_ = 0;
  std::uint64_t offset_ = 0;
  std::string buffer_;
  v1::FileChunk chunk_;  // gRPC reads it until OnWriteDone
};

}  // namespace sonodem::service
