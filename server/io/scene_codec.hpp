// The scene between its three forms: JSON text (scene files, the Protobuf
// JSON mapping), the proto message (the API), and the solver's plain
// struct. Lives outside the solver so the physics library never links
// protobuf.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

#include "scene/field_violation.hpp"
#include "scene/scene.hpp"
#include "sonodem/v1/job_service.pb.h"
#include "sonodem/v1/scene.pb.h"

namespace sonodem::io {

// A scene file that is not valid JSON for the Scene message (syntax error,
// unknown field, wrong type). The message is protobuf's, naming the spot.
class SceneFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

v1::Scene parse_scene_json(const std::string& json);
// snake_case field names (as in the .proto), so printed scenes read like
// the files users write.
std::string scene_to_json(const v1::Scene& scene, bool pretty = true);

// Proto -> solver struct: fields the message leaves out keep the solver's
// defaults.
Scene scene_from_proto(const v1::Scene& scene);
// Solver struct -> proto with every field explicit (the validated scene).
v1::Scene scene_to_proto(const Scene& scene);

// The whole path: resolve defaults, validate, canonicalise. On success
// `resolved` holds the runnable scene; the violations are empty. This is
// admission (SubmitJob, `sonodem run`, `sonodem validate`, each sweep
// child): the one place a scene is validated before it is stored or run.
struct PreparedScene {
  Scene resolved;
  v1::Scene validated;          // resolved, as a message with every default explicit
  std::string canonical_json;   // compact JSON of `validated`: equal scenes, equal text
  FieldViolations violations;
};
PreparedScene prepare(const v1::Scene& scene);

// A scene prepare() accepted earlier, read back: a job's stored canonical
// scene (`validated` of a PreparedScene, every default explicit). Only the
// field copy into the solver's struct: no default is resolved and nothing
// is validated again, since the scene is exactly what admission validated
// (prepare() of a canonical scene changes nothing: tests/unit/
// test_canonical_scene.cpp). A message that is not canonical is not caught
// here in full: run_simulation's own check refuses an invalid scene (a
// store row changed outside the server), and this refuses the one thing
// no canonical scene has, an unresolved pulse.job_trace.
PreparedScene restore_prepared(const v1::Scene& validated, std::string canonical_json = {});

// Process-wide counts of parse_scene_json() and prepare() calls since the
// start: a diagnostic for tests that check a path neither parses a stored
// scene nor prepares it again (relaxed atomics, no lock).
struct CodecCounts {
  std::uint64_t json_parses = 0;
  std::uint64_t preparations = 0;
};
CodecCounts codec_counts();

v1::FieldViolation to_proto(const FieldViolation& violation);
// One line per violation: "field = value: valid range (description)".
std::string describe(const FieldViolations& violations);

}  // namespace sonodem::io
