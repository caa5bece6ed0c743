// How a request's failure reaches the client: ServiceError one to one as
// its grpc::Status (with the field violations as ErrorDetails), a result
// file that cannot be read as NOT_FOUND, anything else as INTERNAL. Shared
// by the unary handlers and the stream reactors, so every RPC maps alike;
// every message passes error_hygiene.hpp's public_message (no absolute
// paths of the server, a length cap).
#pragma once

#include <grpcpp/support/status.h>

#include <string>
#include <string_view>

#include "service/service_error.hpp"

namespace sonodem::service {

// The one way the service makes a failed status.
grpc::Status public_status(grpc::StatusCode code, std::string_view message, const std::string& details = "");

grpc::Status to_status(const ServiceError& e);

// The status of the exception being handled; call only inside a catch block.
grpc::Status status_of_current_exception();

// Runs a handler body, turning every failure into a status: the server
// never crashes on a request.
template <class Body>
grpc::Status guarded(Body&& body) {
  try {
    body();
    return grpc::Status::OK;
  } catch (...) {
    return status_of_current_exception();
  }
}

// INVALID_ARGUMENT (naming the field) for an empty job id.
void require_job_id(const std::string& id);

}  // namespace sonodem::service
