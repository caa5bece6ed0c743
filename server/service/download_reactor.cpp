#include "service/download_reactor.hpp"

#include <fmt/format.h>

#include <filesystem>

#include "service/status_mapping.hpp"

namespace sonodem::service {

DownloadReactor* DownloadReactor::start(JobBackend& jobs, const Caller& caller,
                                        const v1::DownloadResultsRequest& request) {
  constexpr std::uint32_t kDefaultChunk = 1u << 20, kMaxChunk = 4u << 20;
  auto* reactor = new DownloadReactor();
  const grpc::Status status = guarded([&] {
    require_job_id(request.job_id());
    const std::uint32_t chunk = request.chunk_bytes() == 0 ? kDefaultChunk : request.chunk_bytes();
    if (chunk > kMaxChunk) {
      throw ServiceError(ErrorCode::kInvalidArgument, fmt::format("chunk_bytes = {}: at most {}", chunk, kMaxChunk),
                         {{"chunk_bytes", std::to_string(chunk), fmt::format("[1, {}]", kMaxChunk), ""}});
    }
    const auto path = jobs.result_path(caller, request.job_id());
    reactor->in_.open(path, std::ios::binary);
    if (!reactor->in_) throw ServiceError(ErrorCode::kInternal, fmt::format("cannot open {}", path.string()));
    reactor->total_ = std::filesystem::file_size(path);
    reactor->buffer_.resize(chunk);
  });
  if (!status.ok()) {
    reactor->Finish(status);
    return reactor;
  }
  reactor->write_next();
  return reactor;
}

void DownloadReactor::OnWriteDone(bool ok) {
  if (!ok) {
    Finish(grpc::Status(grpc::StatusCode::CANCELLED, "the client left the download"));  // nobody reads it
    return;
  }
  write_next();
}

void DownloadReactor::write_next() {
  if (offset_ >= total_) {
    Finish(grpc::Status::OK);
    return;
  }
  in_.read(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
  const auto n = static_cast<std::size_t>(in_.gcount());
  if (n == 0) {
    Finish(grpc::Status::OK);
    return;
  }
  chunk_.set_offset(offset_);
  chunk_.set_total_bytes(total_);
  chunk_.set_data(buffer_.data(), n);
  offset_ += n;
  StartWrite(&chunk_);
}

}  // namespace sonodem::service
