// A connection to sonodem-server, with gRPC failures turned into CliErrors
// carrying the documented exit codes.
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>

#include "cli_common.hpp"
#include "sonodem/v1/job_service.grpc.pb.h"

namespace sonodem::cli {

class RemoteClient {
 public:
  explicit RemoteClient(const GlobalOptions& options);
  v1::SimulationService::Stub& stub() { return *stub_; }
  // A context with the unary deadline set (and the token, as authorize()).
  std::unique_ptr<grpc::ClientContext> unary_context() const;
  // Adds the bearer token to a call's metadata. Per call rather than as
  // channel credentials: gRPC sends call credentials only over TLS, and a
  // loopback server may check tokens without TLS.
  void authorize(grpc::ClientContext& context) const;
  // Throws CliError unless ok: unreachable -> 3, INVALID_ARGUMENT -> 4
  // (with every field violation listed), NOT_FOUND -> 5, others -> 6.
  void check(const grpc::Status& status, const std::string& what) const;
  const std::string& address() const { return address_; }

 private:
  std::string address_;
  std::string token_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::SimulationService::Stub> stub_;
};

// Streams a job's result file to `path`.
void download_results(RemoteClient& client, const std::string& job_id, const std::string& path);

}  // namespace sonodem::cli
