// Commands that talk to sonodem-server.
#pragma once

#include <string>
#include <vector>

#include "cli_common.hpp"

namespace sonodem::cli {

struct SubmitOptions {
  std::string file;
  std::string request_id;
  bool wait = false;   // block until the job ends, print the final state
  bool watch = false;  // stream progress until the job ends
  // --sweep FIELD=V1,V2,...: run the scene as a sweep (child jobs), added
  // to the file's own sweep if it has one.
  std::vector<std::string> sweeps;
};

int cmd_submit(const GlobalOptions& g, const SubmitOptions& options);
int cmd_status(const GlobalOptions& g, const std::string& job_id);
int cmd_list(const GlobalOptions& g, const std::vector<std::string>& states, int limit);
int cmd_watch(const GlobalOptions& g, const std::string& job_id);
int cmd_cancel(const GlobalOptions& g, const std::string& job_id);
int cmd_results(const GlobalOptions& g, const std::string& job_id, const std::string& series,
                const std::string& format);
int cmd_download(const GlobalOptions& g, const std::string& job_id, const std::string& out_path);

}  // namespace sonodem::cli
