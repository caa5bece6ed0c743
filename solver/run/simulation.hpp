// Runs a validated scene: builds only the stages its effects ask for, runs
// them, and writes results to the sink.
#pragma once

#include "acoustic_stage/acoustic_stage_record.hpp"
#include "core/result_sink.hpp"
#include "core/run_control.hpp"
#include "scene/scene.hpp"

namespace sonodem {

// The scene must have passed resolve_defaults() and validate() (an invalid
// scene throws std::invalid_argument). Throws SolverError on numerical
// failure, after calling sink.finish() with the error so that partial
// results stay readable. A stop request returns a report with
// cancelled = true.
//
// With `reuse` set, the acoustic stage is looked up by reuse.key first: a
// stored record replaces the stage (it is then never built; the summary
// says acoustic.reused = 1), and a stage that runs to its end is stored.
RunReport run_simulation(const Scene& scene, ResultSink& sink, RunControl& control,
                         const AcousticReuse& reuse = {});

}  // namespace sonodem
