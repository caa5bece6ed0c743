// How jobs, events and series look on stdout: text for people, JSON (the
// Protobuf JSON mapping, every field printed) for programs (-o json).
#pragma once

#include <string>

#include "sonodem/v1/job_service.pb.h"

namespace sonodem::cli {

std::string to_json(const google::protobuf::Message& message, bool pretty = true);
std::string job_text(const v1::Job& job);
// One line of `list`; `child_indent` indents a sweep child listed under
// its parent.
std::string job_row(const v1::Job& job, bool child_indent = false);
std::string job_row_header();
std::string progress_label(const v1::Progress& progress);
bool is_terminal(v1::JobState state);

}  // namespace sonodem::cli
