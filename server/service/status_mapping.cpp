#include "service/status_mapping.hpp"

#include "io/hdf5_result_reader.hpp"
#include "io/scene_codec.hpp"
#include "service/error_hygiene.hpp"
#include "store/job_store.hpp"

namespace sonodem::service {
namespace {

std::string fmt_store_error(const char* what, const store::StoreError& e) {
  return std::string(what) + ": " + e.what();
}

}  // namespace

grpc::Status public_status(grpc::StatusCode code, std::string_view message, const std::string& details) {
  if (details.empty()) return grpc::Status(code, public_message(message));
  return grpc::Status(code, public_message(message), details);
}

grpc::Status to_status(const ServiceError& e) {
  const auto code = static_cast<grpc::StatusCode>(static_cast<int>(e.code()));
  if (e.violations().empty()) return public_status(code, e.what());
  v1::ErrorDetails details;
  for (const auto& v : e.violations()) {
    auto* out = details.add_field_violations();
    *out = io::to_proto(v);
    out->set_value(public_message(out->value()));
    out->set_description(public_message(out->description()));
  }
  return public_status(code, e.what(), details.SerializeAsString());
}

grpc::Status status_of_current_exception() {
  try {
    throw;
  } catch (const ServiceError& e) {
    return to_status(e);
  } catch (const store::StoreError& e) {
    // The store failing fails this call, with the reason; the server stays up.
    switch (e.kind()) {
      case store::StoreError::Kind::kDiskFull:
        return public_status(grpc::StatusCode::RESOURCE_EXHAUSTED, fmt_store_error("disk full", e));
      case store::StoreError::Kind::kUnwritable:
      case store::StoreError::Kind::kBusy:
        return public_status(grpc::StatusCode::UNAVAILABLE, fmt_store_error("the job store is unavailable", e));
      case store::StoreError::Kind::kDamaged:
        return public_status(grpc::StatusCode::DATA_LOSS, fmt_store_error("the job store is damaged", e));
      case store::StoreError::Kind::kOther:
        break;
    }
    return public_status(grpc::StatusCode::INTERNAL, e.what());
  } catch (const io::ResultFileDamaged& e) {
    return public_status(grpc::StatusCode::DATA_LOSS, e.what());
  } catch (const io::ResultFileError& e) {
    return public_status(grpc::StatusCode::NOT_FOUND, e.what());
  } catch (const std::exception& e) {
    return public_status(grpc::StatusCode::INTERNAL, e.what());
  } catch (...) {
    return public_status(grpc::StatusCode::INTERNAL, "unknown error");
  }
}

void require_job_id(const std::string& id) {
  if (id.empty()) {
    throw ServiceError(ErrorCode::kInvalidArgument, "job_id is empty",
                       {{"job_id", "", "a job id such as job-000001", ""}});
  }
}

}  // namespace sonodem::service
