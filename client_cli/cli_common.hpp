// What every `sonodem` command shares: output mode, exit codes, and the
// error type that carries an exit code up to main().
#pragma once

#include <stdexcept>
#include <string>

namespace sonodem::cli {

// Documented in the README ("Exit codes"); scripts rely on them.
enum ExitCode : int {
  kExitOk = 0,
  kExitJobFailed = 1,      // the job ended FAILED or CANCELLED
  kExitUsage = 2,          // bad command line
  kExitUnreachable = 3,    // no server at the address
  kExitInvalidScene = 4,   // the scene file does not parse or validate
  kExitNotFound = 5,       // no such job, series, file or example
  kExitServerError = 6,    // the server refused (queue full, precondition, internal)
  kExitInterrupted = 130,  // Ctrl-C
};

struct GlobalOptions {
  std::string server = "127.0.0.1:50051";
  bool json = false;       // -o json: stable machine output on stdout
  std::string token;       // bearer token (--token, env SONODEM_TOKEN); "" = none
  std::string tls_ca;      // PEM file of the CA that signed the server's certificate; "" = plain
  std::string tls_cert;    // client certificate and key (PEM), for a server asking for mTLS
  std::string tls_key;
};

class CliError : public std::runtime_error {
 public:
  CliError(int exit_code, const std::string& message)
      : std::runtime_error(message), exit_code_(exit_code) {}
  int exit_code() const { return exit_code_; }

 private:
  int exit_code_;
};

std::string read_file(const std::string& path);

}  // namespace sonodem::cli
