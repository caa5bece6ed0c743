#include "fuzz/scene_admission_check.hpp"

#include <exception>
#include <string>

#include "io/cost_estimate_codec.hpp"
#include "io/scene_codec.hpp"
#include "plan/cost_estimate.hpp"
#include "plan/expected_error.hpp"
#include "plan/job_limits.hpp"
#include "plan/scene_caps.hpp"

namespace sonodem::fuzz {
namespace {

// Where two canonical texts part: 60 characters of each from a little
// before the first difference (whole scenes are kilobytes).
std::string first_difference(const std::string& a, const std::string& b) {
  std::size_t at = 0;
  while (at < a.size() && at < b.size() && a[at] == b[at]) ++at;
  const std::size_t from = at > 20 ? at - 20 : 0;
  return "at character " + std::to_string(at) + ": ..." + a.substr(from, 60) + "... against ..." +
         b.substr(from, 60) + "...";
}

// Finite limits as well as none, so the refusal's own text (what dominates
// the estimate) is formatted too, as a server with limits formats it.
JobLimits finite_limits() {
  JobLimits l;
  l.memory_bytes = {1024.0 * 1024 * 1024, "--max-job-memory-gib"};
  l.wall_s = {3600.0, "--max-job-hours"};
  l.output_bytes = {1024.0 * 1024 * 1024, "--max-job-output-gib"};
  return l;
}

// A refusal reaches the client as v1::ErrorDetails in the status (service/
// status_mapping.cpp): a client's proto3 parse refuses a string that is not
// UTF-8, so a violation that echoes a broken value must not break the
// refusal itself.
std::string check_refusal(const FieldViolations& violations) {
  v1::ErrorDetails details;
  for (const auto& v : violations) *details.add_field_violations() = io::to_proto(v);
  v1::ErrorDetails back;
  if (!back.ParseFromString(details.SerializeAsString())) {
    return "the refusal's ErrorDetails do not parse back (a string not UTF-8?):\n" + io::describe(violations);
  }
  (void)io::describe(violations);
  return "";
}

std::string check_accepted(const io::PreparedScene& prepared) {
  const Scene& s = prepared.resolved;
  if (s.outputs.probes.size() > kMaxProbes || s.particles.explicit_particles.size() > kMaxExplicitParticles ||
      s.clusters.centres_m.size() > kMaxClusterCentres || s.pulse.table_time_s.size() > kMaxTablePoints ||
      s.drive.table.time_s.size() > kMaxTablePoints || s.name.size() > kMaxSceneNameChars) {
    return "accepted past a cap\n" + prepared.canonical_json;
  }
  // As JobManager::submit does: the estimate on the job's threads, the
  // per-job limits, the estimate and its expected errors as the response's
  // message.
  for (const int threads : {1, 16}) {
    const CostEstimate e = estimate_cost(s, threads);
    if (!(e.memory_bytes >= 0) || !(e.output_bytes >= 0) || !(e.total_wall_s >= 0)) {
      return "estimate not a non-negative number: memory " + std::to_string(e.memory_bytes) + " B, output " +
             std::to_string(e.output_bytes) + " B, wall " + std::to_string(e.total_wall_s) + " s\n" +
             describe_cost(e) + "\n" + prepared.canonical_json;
    }
    (void)check_job_limits(e, JobLimits{});
    const std::string refused = check_refusal(check_job_limits(e, finite_limits()));
    if (!refused.empty()) return refused;
    (void)io::to_proto(e, expected_errors(s));
  }
  // The canonical scene goes over the wire and into the store: it must
  // parse back (a proto3 parse refuses strings that are not UTF-8).
  v1::Scene wire;
  if (!wire.ParseFromString(prepared.validated.SerializeAsString())) {
    return "its canonical form does not parse back from the wire\n" + prepared.canonical_json;
  }
  // The store keeps the canonical JSON and GetJob reads it back: the text
  // must parse to a message that prints the same text, and admitting that
  // message again must give the same canonical form.
  v1::Scene reparsed;
  try {
    reparsed = io::parse_scene_json(prepared.canonical_json);
  } catch (const io::SceneFormatError& e) {
    return std::string("its canonical JSON does not parse back: ") + e.what() + "\n" + prepared.canonical_json;
  }
  if (io::scene_to_json(reparsed, /*pretty=*/false) != prepared.canonical_json) {
    return "its canonical JSON parses back to a different scene, " +
           first_difference(prepared.canonical_json, io::scene_to_json(reparsed, false)) + "\n" +
           prepared.canonical_json;
  }
  const io::PreparedScene again = io::prepare(reparsed);
  if (!again.violations.empty()) {
    return "its canonical form is refused: " + io::describe(again.violations) + "\n" + prepared.canonical_json;
  }
  if (again.canonical_json != prepared.canonical_json) {
    return "its canonical form changes when admitted again, " +
           first_difference(prepared.canonical_json, again.canonical_json) + "\n" + prepared.canonical_json;
  }
  return "";
}

}  // namespace

AdmissionOutcome admit_message(const v1::Scene& scene) {
  AdmissionOutcome out;
  out.parsed = true;
  try {
    const io::PreparedScene prepared = io::prepare(scene);
    if (!prepared.violations.empty()) {
      out.problem = check_refusal(prepared.violations);
      return out;
    }
    out.accepted = true;
    out.problem = check_accepted(prepared);
  } catch (const std::exception& e) {
    out.problem = std::string("admission threw: ") + e.what();
  }
  return out;
}

AdmissionOutcome admit_json(const std::string& json) {
  v1::Scene scene;
  try {
    scene = io::parse_scene_json(json);
  } catch (const io::SceneFormatError&) {
    return {};  // the parser's refusal is the right answer for broken JSON
  } catch (const std::exception& e) {
    return {false, false, std::string("the parser threw something but SceneFormatError: ") + e.what()};
  }
  return admit_message(scene);
}

}  // namespace sonodem::fuzz
