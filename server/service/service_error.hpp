// The job manager's failures, in gRPC's vocabulary but without gRPC: the
// manager is tested without a server, and the service maps these to
// grpc::Status one to one.
#pragma once

#include <stdexcept>
#include <string>

#include "scene/field_violation.hpp"

namespace sonodem::service {

// Values match grpc::StatusCode (and google.rpc.Code).
enum class ErrorCode : int {
  kCancelled = 1,
  kInvalidArgument = 3,
  kNotFound = 5,
  kAlreadyExists = 6,
  kResourceExhausted = 8,
  kFailedPrecondition = 9,
  kAborted = 10,
  kInternal = 13,
  kUnavailable = 14,
  kDataLoss = 15,  // a stored row that cannot be read back (its scene does not decode)
};

class ServiceError : public std::runtime_error {
 public:
  ServiceError(ErrorCode code, const std::string& message, FieldViolations violations = {})
      : std::runtime_error(message), code_(code), violations_(std::move(violations)) {}
  ErrorCode code() const { return code_; }
  const FieldViolations& violations() const { return violations_; }

 private:
  ErrorCode code_;
  FieldViolations violations_;
};

}  // namespace sonodem::service
