// The properties both scene fuzzers check (the bounded mutation fuzzer in
// the unit suite, tests/unit/test_scene_fuzz.cpp, and the libFuzzer target,
// tests/fuzz/fuzz_scene.cpp): one copy, so the two cannot drift apart.
//
// An input goes the way a SubmitJob scene goes (JobManager::submit) and
// `sonodem run`/`validate` go: the Protobuf JSON mapping, then admission
// (defaults resolved, validation, the plan, the cost estimate, the per-job
// limits, the estimate as the API's message). Nothing on the way may crash
// or throw anything but the parser's SceneFormatError; a scene admission
// accepts must be within every cap, have a non-negative estimate, and its
// canonical JSON must parse back to the same canonical JSON and admit
// again unchanged.
#pragma once

#include <string>

#include "sonodem/v1/scene.pb.h"

namespace sonodem::fuzz {

struct AdmissionOutcome {
  bool parsed = false;    // the JSON parser took it (admit_json only)
  bool accepted = false;  // admission found no violation
  std::string problem;    // empty unless a property failed: what failed, with the scene
};

// The whole path from the bytes of a scene file or request body.
AdmissionOutcome admit_json(const std::string& json);
// From the message on: for inputs mutated as messages.
AdmissionOutcome admit_message(const v1::Scene& scene);

}  // namespace sonodem::fuzz
