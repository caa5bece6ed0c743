// What an error message may show a client: never the server's absolute
// paths (the data directory is cut out, so a result file reads
// "job-000001.h5", relative to it), and at most kMaxErrorMessageBytes
// (longer ones end in "... (truncated)", cut at a UTF-8 character
// boundary). Every status the service returns and every job error it
// sends goes through public_message(), so all read alike.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

#include "sonodem/v1/job_service.pb.h"

namespace sonodem::service {

inline constexpr std::size_t kMaxErrorMessageBytes = 2048;

// The data directory to hide, in every spelling the server may have used
// (as given, absolute, canonical). Call once at startup, before serving;
// without it (or with an empty path), messages are only capped.
void set_private_data_dir(const std::filesystem::path& data_dir);

std::string public_message(std::string_view message);

// The job's error messages (its own, its sweep rows') as public_message.
void make_public(v1::Job& job);

}  // namespace sonodem::service
