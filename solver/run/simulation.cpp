#include "run/simulation.hpp"

#include <fmt/format.h>

#include <memory>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "acoustic_stage/acoustic_stage.hpp"
#include "acoustic_stage/acoustic_stage_reuse.hpp"
#include "bubble_stage/single_bubble_stage.hpp"
#include "core/run_stopped.hpp"
#include "core/solver_error.hpp"
#include "core/stage.hpp"
#include "core/thread_pool.hpp"
#include "dem_stage/dem_stage.hpp"
#include "plan/cost_estimate.hpp"
#include "plan/effect_plan.hpp"
#include "plan/validation.hpp"

namespace sonodem {
namespace {

// A stage of this run and its share of the run's work, for progress.
struct PlannedStage {
  std::unique_ptr<Stage> stage;
  double estimated_wall_s = 0;
};

// The stages the plan names, in the order they run, each weighted by the
// cost model's estimate of its wall time (the same coefficients that
// SubmitJob's cost estimate reports). A stage the plan does not name is
// never constructed, declares nothing and allocates nothing.
//
// Building can take seconds before any stage runs (a random cluster of
// thousands of particles, the wait for another job computing the same
// acoustic stage): both ask the stop flag and throw RunStopped.
std::vector<PlannedStage> build_stages(const Scene& scene, const EffectPlan& plan, const RunControl& control,
                                       const AcousticReuse& reuse) {
  const CostEstimate cost = estimate_cost(scene, control.threads);
  const StopRequested stop_requested = [&control] { return control.stop_requested(); };
  std::vector<PlannedStage> stages;
  if (plan.single_bubble) {
    stages.push_back({std::make_unique<SingleBubbleStage>(scene, plan), cost.single_bubble_wall_s});
  }
  // The DEM is built before the acoustic stage (which traces the clusters'
  // centres) but runs after it.
  std::unique_ptr<dem::DemStage> particles;
  if (plan.dem) particles = std::make_unique<dem::DemStage>(scene, plan, stop_requested);
  if (plan.acoustic_stage) {
    // The acoustic stage, or its stored record from an earlier job with the
    // same acoustic inputs (then the stage is never built).
    std::optional<AcousticStageRecord> stored;
    const bool reusable = reuse.cache != nullptr && !reuse.key.empty();
    if (reusable) stored = reuse.cache->load(reuse.key, stop_requested);
    const ClusterTraceSource* traces = nullptr;
    if (stored) {
      auto replay = std::make_unique<AcousticReplayStage>(std::move(*stored));
      if (plan.coupled && replay->traced_points() != particles->clusters().size())
        throw std::logic_error("acoustic cache: the stored record traces another set of clusters (key collision?)");
      traces = replay.get();
      stages.push_back({std::move(replay), 0.0});  // a replay is a copy, not a computation
    } else {
      auto acoustic = std::make_unique<AcousticStage>(scene, plan);
      if (plan.coupled) {
        // The coupled scene (one way): the sound drives the bubbles, and
        // the dR/dt of the cell under each cluster's centre is that
        // cluster's pulse.
        std::vector<std::string> names;
        for (const auto& c : particles->clusters()) names.push_back(c.name);
        acoustic->add_trace_points(particles->cluster_centres(), names);
        const int table = std::min<int>(scene.outputs.peak_valley_cluster, static_cast<int>(names.size()));
        acoustic->tabulate_peaks_of(static_cast<std::size_t>(std::max(table, 1) - 1));
      }
      const double wall = cost.acoustic_wall_s + cost.bubble_wall_s;
      if (reusable) {
        auto recording = std::make_unique<RecordingAcousticStage>(std::move(acoustic), *reuse.cache, reuse.key);
        traces = recording.get();
        stages.push_back({std::move(recording), wall});
      } else {
        traces = acoustic.get();
        stages.push_back({std::move(acoustic), wall});
      }
    }
    if (plan.coupled) particles->follow(*traces);
  }
  if (particles) stages.push_back({std::move(particles), cost.dem_wall_s});
  return stages;
}

void merge_stage_report(const RunReport& stage, RunReport& into) {
  into.warnings.insert(into.warnings.end(), stage.warnings.begin(), stage.warnings.end());
  for (const auto& [k, v] : stage.summary) into.summary[k] = v;
  for (const auto& [k, v] : stage.stage_wall_time_s) into.stage_wall_time_s[k] = v;
  into.cancelled = into.cancelled || stage.cancelled;
  into.sim_time_reached_s = std::max(into.sim_time_reached_s, stage.sim_time_reached_s);
}

}  // namespace

RunReport run_simulation(const Scene& scene, ResultSink& sink, RunControl& control, const AcousticReuse& reuse) {
  // The solver's own precondition check, kept on purpose although the
  // server and `sonodem run` validate a scene once at admission and run it
  // from its stored canonical form without validating it again:
  // - Scene is a plain struct that cannot say it was validated (a flag in
  //   it would also survive any later edit of its fields), and this entry
  //   point is called directly by tests, benchmarks and the study, some
  //   of which build scenes by hand; the contract (simulation.hpp) and
  //   tests/physics/test_hard_cases.cpp rely on an invalid scene throwing
  //   std::invalid_argument before any stage is built.
  // - For the server it is the last line against a stored row that
  //   decodes but is not a valid scene (changed outside the server): the
  //   job fails with this message instead of reaching the stages.
  // - It is cheap against any run: range checks over the fields and the
  //   listed particles, probes and table points plus one effect plan, under
  //   a microsecond for a single bubble or a DEM scene and about half a
  //   millisecond with the acoustic stage (its stability limit), against a
  //   run's seconds. It does not resolve defaults (the caller has).
  if (const FieldViolations problems = validate(scene); !problems.empty()) {
    const FieldViolation& first = problems.front();
    throw std::invalid_argument(fmt::format("invalid scene: {} = {} (valid: {}) and {} more",
                                            first.field, first.value, first.valid_range,
                                            problems.size() - 1));
  }

  // The scene's effects, resolved once: every stage below is built from
  // this plan, and the result records what it says runs.
  const EffectPlan plan = plan_effects(scene);
  RunReport report;
  report.effects = plan.effects;
  sink.set_effects(report.effects);

  std::vector<PlannedStage> stages;
  try {
    stages = build_stages(scene, plan, control, reuse);
  } catch (const RunStopped&) {
    // Cancelled before any stage began: a result with the run's effects,
    // no outputs and the cancel recorded.
    report.cancelled = true;
    sink.begin();
    sink.finish(report, "");
    return report;
  }
  for (auto& s : stages) s.stage->declare_outputs(sink);

  // Progress over the whole run: each stage reports its own fraction,
  // mapped into its share of the estimated wall time.
  double total = 0;
  for (const auto& s : stages) total += s.estimated_wall_s;
  const auto report_progress = control.on_progress;
  ThreadPool pool(control.threads);

  sink.begin();
  double done = 0;
  try {
    for (auto& s : stages) {
      if (report.cancelled) break;
      const double share = total > 0 ? s.estimated_wall_s / total : 1.0 / static_cast<double>(stages.size());
      if (report_progress) {
        const double offset = done;
        control.on_progress = [report_progress, offset, share](const ProgressSample& sample) {
          ProgressSample whole = sample;
          whole.fraction = offset + share * sample.fraction;
          report_progress(whole);
        };
      }
      done += share;
      RunReport stage_report;
      StageContext context{sink, control, stage_report, pool};
      try {
        s.stage->run(context);
      } catch (const SolverError&) {
        merge_stage_report(stage_report, report);  // what the stage reported up to the failure
        throw;
      }
      merge_stage_report(stage_report, report);
    }
  } catch (const SolverError& e) {
    control.on_progress = report_progress;
    report.sim_time_reached_s = e.sim_time_s();
    sink.finish(report, e.what());
    SolverError failed = e;
    failed.attach_report(report);
    throw failed;
  }
  control.on_progress = report_progress;
  sink.finish(report, "");
  return report;
}

}  // namespace sonodem
