// Sweeps: a scene run once per combination of values of some of its
// numeric fields. This is the part the server and the CLI's embedded run
// share: resolving field paths (proto reflection on v1::Scene), checking
// the values, expanding the cartesian product into child scenes and
// validating each like a submitted scene, and the summary table that
// compares the children.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "io/scene_codec.hpp"
#include "scene/field_violation.hpp"
#include "sonodem/v1/job_service.pb.h"
#include "sonodem/v1/scene.pb.h"

namespace sonodem::io {

// More children than this is refused: a sweep is for comparing a handful
// of cases, and each child is a full run on the shared worker pool.
inline constexpr std::size_t kMaxSweepChildren = 64;

struct SweepChildPlan {
  std::size_t index = 0;                // 0-based, cartesian order (first parameter slowest)
  std::vector<v1::SweepValue> point;    // one per parameter, in parameter order
  PreparedScene prepared;               // the child's scene, validated
};

struct SweepPlan {
  // The parameters of the scene's own sweep followed by `extra`'s, with
  // canonical (snake_case) field paths.
  v1::Sweep sweep;
  // The scene without its sweep, validated: what the parent job shows.
  PreparedScene base;
  std::vector<SweepChildPlan> children;
  // Every problem, with the field, the value and the valid range; empty
  // when the sweep and every child are valid. A bad parameter leaves
  // `children` empty.
  FieldViolations violations;
};

// True when the scene's sweep or `extra` has at least one parameter.
bool has_sweep(const v1::Scene& scene, const v1::Sweep& extra = {});

// Resolves, checks and expands the sweep, then validates the base scene
// and every child scene. The children are the base scene as submitted (not
// its validated form, so defaults that follow a swept field, such as the
// sample interval from the frequency, are derived again for each child)
// with the swept fields replaced.
// Violations name the scene's own parameters "sweep.parameters[i]..." and
// those of `extra` "<extra_label>.parameters[i]...".
SweepPlan plan_sweep(const v1::Scene& scene, const v1::Sweep& extra = {},
                     const std::string& extra_label = "request.sweep");

// The validated base scene with the canonical sweep attached: a scene file
// that reproduces the whole sweep.
v1::Scene scene_with_sweep(const SweepPlan& plan);

// "particles.surface_energy_j_m2=0.2, sonotrode.amplitude_m=5e-06"
std::string sweep_point_label(const std::vector<v1::SweepValue>& point);
std::string sweep_point_label(const google::protobuf::RepeatedPtrField<v1::SweepValue>& point);

// The summary keys a sweep table compares, in display order: what tells
// one child from another (final dispersion, breakup, peak radius, ...),
// not bookkeeping (step counts, time steps).
const std::vector<std::string>& sweep_summary_keys();

// The table from rows that carry each child's whole summary map: keys are
// the sweep_summary_keys() at least one row has, and each row keeps only
// those.
v1::SweepSummary make_sweep_summary(const v1::Sweep& sweep, std::vector<v1::SweepRow> rows);

}  // namespace sonodem::io
