// Admission caps: the sizes of a scene's repeated fields, strings and
// tables, checked before anything else of the scene is looked at (issue 11:
// one small request must never make the server build millions of things
// before it reads a range). validate() runs these first and, when one
// fails, reports only these: every later check may loop over the fields
// these bound.
//
// Each cap is a constant here so that the codec and the job-trace import
// can refuse the same sizes before they copy anything.
#pragma once

#include <cstddef>
#include <string>

#include "scene/field_violation.hpp"
#include "scene/scene.hpp"

namespace sonodem {

inline constexpr std::size_t kMaxSceneNameChars = 256;
inline constexpr std::size_t kMaxDescriptionChars = 64 * 1024;
inline constexpr std::size_t kMaxKeywordChars = 64;       // effects, packing, time_scheme
inline constexpr std::size_t kMaxFluidForces = 16;
inline constexpr std::size_t kMaxProbes = 1000;
inline constexpr std::size_t kMaxProbeNameChars = 64;
inline constexpr std::size_t kMaxExplicitParticles = 10000;
inline constexpr std::size_t kMaxClusterCentres = 100000;
inline constexpr int kMaxGridRowsOrColumns = 1000;
// Points of one table (drive.table, pulse.table; an imported job_trace
// becomes a pulse table): 1e5 points are 1.6 MB in the stored scene.
inline constexpr std::size_t kMaxTablePoints = 100000;
// pulse.table.source (the proto's: "job id:series" of an imported trace),
// and job_trace's job_id and series.
inline constexpr std::size_t kMaxTableSourceChars = 1024;
inline constexpr std::size_t kMaxSnapshotTimes = 1000;       // outputs.snapshot_times_s
inline constexpr std::size_t kMaxFieldSnapshotTimes = 1000;  // outputs.field_snapshot_times_s

// Empty when every cap holds. Each violation names the field path, its
// size and the cap.
FieldViolations check_scene_caps(const Scene& scene);

// Probe names become HDF5 group names in the result file beside the
// clusters' (cluster_NNNN) and the unnamed probes' (probe_NNNN): a name
// must be 1..kMaxProbeNameChars of [A-Za-z0-9_-] ("/" would nest groups),
// and no two probes may end up with the same group (checked by
// check_scene_caps, which also reports a name that clashes with a default).
bool valid_probe_name(const std::string& name);

// Whether `text` is well-formed UTF-8 (no overlong forms, surrogates or
// code points past U+10FFFF). Every string of a scene must be: a scene file
// may hold any bytes, but the canonical scene is a protobuf message whose
// strings a peer refuses to parse otherwise (found by tests/unit/
// test_scene_fuzz.cpp).
bool valid_utf8(const std::string& text);

}  // namespace sonodem
