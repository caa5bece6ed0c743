// A pulse taken from another job's results (Pulse.job_trace): before a
// scene is validated, the reference is replaced by the velocity table it
// names, read from that job's HDF5 result file, so the stored scene is
// self-contained (a restart, a re-run or a download never needs the other
// job again) and says where its table came from (VelocityTable.source).
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "scene/field_violation.hpp"
#include "sonodem/v1/scene.pb.h"

namespace sonodem::io {

// Where a job's result file is; nullopt (with `why` set) when the job is
// unknown or has no finished results.
using JobResultLocator =
    std::function<std::optional<std::filesystem::path>(const std::string& job_id, std::string& why)>;

// Resolves scene.pulse.job_trace in place. `locate` serves job_id (null:
// job ids are refused); result_file is honoured only when
// allow_result_file (the embedded CLI: the server must not read paths a
// client names). A problem is returned as a violation naming the field.
std::optional<FieldViolation> resolve_job_trace(v1::Scene& scene, const JobResultLocator& locate,
                                                bool allow_result_file);

}  // namespace sonodem::io
