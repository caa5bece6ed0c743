#include "run/simulation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <optional>
#include <stdexcept>

#include "bubble_stage/single_bubble_stage.hpp"
#include "acoustic_stage/acoustic_stage.hpp"
#include "acoustic_stage/acoustic_stage_recorder.hpp"
#include "dem_stage/dem_stage.hpp"
#include "core/solver_error.hpp"
#include "plan/cost_estimate.hpp"
#include "plan/effect_plan.hpp"
#include "plan/validation.hpp"

namespace sonodem {
namespace {

using Clock = std::chrono::steady_clock;

// A key reserved in the acoustic cache (load() said "not there"): released
// unless the stage's record was stored, on every way out of the run.
class CacheReservation {
 public:
  CacheReservation(AcousticStageCache* cache, std::string key) : cache_(cache), key_(std::move(key)) {}
  ~CacheReservation() {
    if (cache_ != nullptr) cache_->release(key_);
  }
  CacheReservation(const CacheReservation&) = delete;
  CacheReservation& operator=(const CacheReservation&) = delete;
  void store(const AcousticStageRecord& record) {
    cache_->store(key_, record);
    cache_ = nullptr;
  }

 private:
  AcousticStageCache* cache_;
  std::string key_;
};

void merge_stage_report(const RunReport& stage, RunReport& into) {
  into.warnings.insert(into.warnings.end(), stage.warnings.begin(), stage.warnings.end());
  for (const auto& [k, v] : stage.summary) into.summary[k] = v;
  for (const auto& [k, v] : stage.stage_wall_time_s) into.stage_wall_time_s[k] = v;
  into.cancelled = into.cancelled || stage.cancelled;
  into.sim_time_reached_s = std::max(into.sim_time_reached_s, stage.sim_time_reached_s);
}

}  // namespace

RunReport run_simulation(const Scene& scene, ResultSink& sink, RunControl& control, const AcousticReuse& reuse) {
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

  // Build only the stages the effects ask for: a stage that is off is never
  // constructed, declares no output and allocates nothing.
  std::optional<SingleBubbleStage> bubble;
  if (plan.single_bubble) {
    bubble.emplace(scene, plan);
    bubble->declare_outputs(sink);
  }
  // The acoustic stage, or its stored record from an earlier job with the
  // same acoustic inputs (then the stage is never built).
  const bool acoustic = plan.acoustic_stage;
  std::optional<AcousticStageRecord> reused;
  std::optional<CacheReservation> reservation;
  if (acoustic && reuse.cache != nullptr && !reuse.key.empty()) {
    reused = reuse.cache->load(reuse.key);
    if (!reused) reservation.emplace(reuse.cache, reuse.key);
  }
  std::optional<AcousticStage> cavitation;
  if (acoustic && !reused) cavitation.emplace(scene, plan);
  std::optional<dem::DemStage> particles;
  if (plan.dem) {
    particles.emplace(scene, plan);
    particles->declare_outputs(sink);
  }
  // The coupled scene (one way): the sound drives the bubbles, and the
  // dR/dt of the cell under each cluster's centre is that cluster's pulse.
  const bool coupled = plan.coupled;
  if (coupled && cavitation) {
    std::vector<std::string> names;
    for (const auto& c : particles->clusters()) names.push_back(c.name);
    cavitation->add_trace_points(particles->cluster_centres(), names);
    const int table = std::min<int>(scene.outputs.peak_valley_cluster, static_cast<int>(names.size()));
    cavitation->tabulate_peaks_of(static_cast<std::size_t>(std::max(table, 1) - 1));
  }
  std::optional<AcousticStageRecorder> recorder;
  if (cavitation && reservation) recorder.emplace(sink);
  ResultSink& acoustic_sink = recorder ? static_cast<ResultSink&>(*recorder) : sink;
  if (cavitation) cavitation->declare_outputs(acoustic_sink);
  std::optional<AcousticStageReplay> replay;
  if (reused) {
    if (coupled && reused->trace_time_s.size() != particles->clusters().size())
      throw std::logic_error("acoustic cache: the stored record traces another set of clusters (key collision?)");
    replay.emplace(*reused);
    replay->declare(sink);
  }

  // Progress over the whole run: each stage reports its own fraction, which
  // is mapped into its share of the run, estimated from its work (cells x
  // steps, particles x steps) and what a unit of each costs here (a wave
  // cell update ~3 ns, a bubble cell step ~250 ns, a particle step ~300 ns).
  double acoustic_work = 0, dem_work = 0;
  if (cavitation) {
    const double cells = static_cast<double>(cavitation->solver().fluid_cells().size());
    const double steps = scene.end_time_s / cavitation->solver().time_step_s();
    acoustic_work = cells * steps * (cavitation->has_bubbles() ? 253e-9 : 3e-9);
  }
  if (particles) {
    double count = 0;
    for (const auto& c : particles->clusters()) count += static_cast<double>(c.members.size());
    dem_work = count * scene.end_time_s / particles->time_step_s() * 300e-9;
  }
  const auto report_progress = control.on_progress;
  auto stage_share = [&](double offset, double share) {
    if (!report_progress) return;
    control.on_progress = [report_progress, offset, share](const ProgressSample& sample) {
      ProgressSample whole = sample;
      whole.fraction = offset + share * sample.fraction;
      report_progress(whole);
    };
  };
  const double total_work = acoustic_work + dem_work;
  const double acoustic_share = total_work > 0 ? acoustic_work / total_work : 1.0;

  sink.begin();
  try {
    if (bubble) bubble->run(sink, control, report);
    if (cavitation && !report.cancelled) {
      stage_share(0.0, particles ? acoustic_share : 1.0);
      RunReport stage_report;
      cavitation->run(acoustic_sink, control, stage_report);
      stage_report.summary["acoustic.reused"] = 0;
      merge_stage_report(stage_report, report);
      stage_share(acoustic_share, 1.0 - acoustic_share);
      if (recorder && !stage_report.cancelled) {
        AcousticStageRecord& record = recorder->record();
        record.trace_time_s = cavitation->trace_time_s();
        record.trace_wall_velocity_m_s = cavitation->trace_wall_velocity_m_s();
        record.trace_velocity_r_m_s = cavitation->trace_velocity_r_m_s();
        record.trace_velocity_z_m_s = cavitation->trace_velocity_z_m_s();
        record.warnings = stage_report.warnings;
        record.summary = stage_report.summary;
        record.sim_time_reached_s = stage_report.sim_time_reached_s;
        record.wall_time_s = stage_report.stage_wall_time_s["acoustic"];
        reservation->store(record);
      }
    }
    if (replay && !report.cancelled) {
      const auto started = Clock::now();
      replay->append(sink);
      RunReport stage_report;
      stage_report.warnings = reused->warnings;
      stage_report.summary = reused->summary;
      stage_report.summary["acoustic.reused"] = 1;
      stage_report.summary["acoustic.reused_wall_time_s"] = reused->wall_time_s;
      stage_report.sim_time_reached_s = reused->sim_time_reached_s;
      stage_report.stage_wall_time_s["acoustic"] = std::chrono::duration<double>(Clock::now() - started).count();
      merge_stage_report(stage_report, report);
    }
    // The traces the DEM follows: this run's, or the stored ones.
    static const std::vector<std::vector<double>> kNoTraces;
    const auto& trace_time = cavitation ? cavitation->trace_time_s() : reused ? reused->trace_time_s : kNoTraces;
    const auto& trace_wall_velocity = cavitation ? cavitation->trace_wall_velocity_m_s()
                                      : reused   ? reused->trace_wall_velocity_m_s
                                                 : kNoTraces;
    const auto& trace_vr =
        cavitation ? cavitation->trace_velocity_r_m_s() : reused ? reused->trace_velocity_r_m_s : kNoTraces;
    const auto& trace_vz =
        cavitation ? cavitation->trace_velocity_z_m_s() : reused ? reused->trace_velocity_z_m_s : kNoTraces;
    if (coupled && !report.cancelled) {
      particles->set_pulse_traces(trace_time, trace_wall_velocity);
      if (plan.fluid_forces.has(dem::FluidForce::kAcousticFlow)) {
        // The cluster frame's x is the radial direction of a centre at
        // x > 0 (and v_r vanishes on the axis); its y is the crucible's z.
        std::vector<dem::AcousticFlowTrace> flows;
        const auto centres = particles->cluster_centres();
        for (std::size_t c = 0; c < centres.size(); ++c) {
          std::vector<double> vx = trace_vr[c];
          if (centres[c].x() < 0) for (double& v : vx) v = -v;
          flows.emplace_back(trace_time[c], std::move(vx), trace_vz[c]);
        }
        particles->set_acoustic_flow_traces(std::move(flows));
      }
    }
    if (particles && !report.cancelled) particles->run(sink, control, report);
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
