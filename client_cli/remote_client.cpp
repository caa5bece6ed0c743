#include "remote_client.hpp"

#include <fmt/format.h>

#include <chrono>
#include <fstream>

namespace sonodem::cli {

namespace {

std::shared_ptr<grpc::ChannelCredentials> channel_credentials(const GlobalOptions& options) {
  if (options.tls_ca.empty()) {
    if (!options.tls_cert.empty() || !options.tls_key.empty()) {
      throw CliError(kExitUsage, "--tls-cert and --tls-key need --tls-ca (the CA of the server's certificate)");
    }
    return grpc::InsecureChannelCredentials();
  }
  if (options.tls_cert.empty() != options.tls_key.empty()) {
    throw CliError(kExitUsage, "--tls-cert and --tls-key go together (a client certificate and its key)");
  }
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = read_file(options.tls_ca);
  if (!options.tls_cert.empty()) {
    ssl.pem_cert_chain = read_file(options.tls_cert);
    ssl.pem_private_key = read_file(options.tls_key);
  }
  return grpc::SslCredentials(ssl);
}

}  // namespace

RemoteClient::RemoteClient(const GlobalOptions& options) : address_(options.server), token_(options.token) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  channel_ = grpc::CreateCustomChannel(address_, channel_credentials(options), args);
  stub_ = v1::SimulationService::NewStub(channel_);
}

std::unique_ptr<grpc::ClientContext> RemoteClient::unary_context() const {
  auto ctx = std::make_unique<grpc::ClientContext>();
  ctx->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  authorize(*ctx);
  return ctx;
}

void RemoteClient::authorize(grpc::ClientContext& context) const {
  if (!token_.empty()) context.AddMetadata("authorization", "Bearer " + token_);
}

void RemoteClient::check(const grpc::Status& status, const std::string& what) const {
  if (status.ok()) return;
  switch (status.error_code()) {
    case grpc::StatusCode::UNAVAILABLE:
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      throw CliError(kExitUnreachable, fmt::format("{}: cannot reach sonodem-server at {} ({})", what,
                                                   address_, status.error_message()));
    case grpc::StatusCode::INVALID_ARGUMENT: {
      std::string message = status.error_message();
      v1::ErrorDetails details;
      if (!status.error_details().empty() && details.ParseFromString(status.error_details()) &&
          details.field_violations_size() > 0) {
        message = fmt::format("invalid scene, {} problem(s):", details.field_violations_size());
        for (const auto& v : details.field_violations()) {
          message += fmt::format("\n  {} = {}: valid {}", v.field(), v.value(), v.valid_range());
          if (!v.description().empty()) message += fmt::format(" ({})", v.description());
        }
      }
      throw CliError(kExitInvalidScene, fmt::format("{}: {}", what, message));
    }
    case grpc::StatusCode::UNAUTHENTICATED:
      throw CliError(kExitServerError,
                     fmt::format("{}: {} (give a token with --token or SONODEM_TOKEN)", what, status.error_message()));
    case grpc::StatusCode::NOT_FOUND:
      throw CliError(kExitNotFound, fmt::format("{}: {}", what, status.error_message()));
    default:
      throw CliError(kExitServerError, fmt::format("{}: {} ({})", what, status.error_message(),
                                                   static_cast<int>(status.error_code())));
  }
}

void download_results(RemoteClient& client, const std::string& job_id, const std::string& path) {
  grpc::ClientContext ctx;
  client.authorize(ctx);
  v1::DownloadResultsRequest request;
  request.set_job_id(job_id);
  auto reader = client.stub().DownloadResults(&ctx, request);
  // Written to a temporary name and renamed, so a broken download never
  // leaves a truncated file under the name the user asked for.
  const std::string tmp = path + ".part";
  std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
  if (!out) throw CliError(kExitServerError, fmt::format("cannot write '{}'", tmp));
  v1::FileChunk chunk;
  std::uint64_t received = 0, total = 0;
  while (reader->Read(&chunk)) {
    out.write(chunk.data().data(), static_cast<std::streamsize>(chunk.data().size()));
    received += chunk.data().size();
    total = chunk.total_bytes();
  }
  out.close();
  const grpc::Status status = reader->Finish();
  if (!status.ok()) std::remove(tmp.c_str());
  client.check(status, fmt::format("download {}", job_id));
  if (received != total) {
    std::remove(tmp.c_str());
    throw CliError(kExitServerError, fmt::format("download {}: got {} of {} bytes", job_id, received, total));
  }
  std::rename(tmp.c_str(), path.c_str());
}

}  // namespace sonodem::cli
