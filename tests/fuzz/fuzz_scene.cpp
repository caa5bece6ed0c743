// libFuzzer target: bytes -> the scene JSON parser -> admission, with the
// properties of tests/fuzz/scene_admission_check.hpp (shared with the
// suite's bounded mutation fuzzer). Built with -DSONODEM_FUZZ=ON (clang);
// deploy/run-fuzz.sh builds and runs it on a copy of tests/fuzz/corpus.
// A failed property aborts, so libFuzzer keeps the input as a crash.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "fuzz/scene_admission_check.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string json(reinterpret_cast<const char*>(data), size);
  const sonodem::fuzz::AdmissionOutcome outcome = sonodem::fuzz::admit_json(json);
  if (!outcome.problem.empty()) {
    std::fprintf(stderr, "scene fuzz property failed: %s\n", outcome.problem.c_str());
    std::abort();
  }
  return 0;
}
