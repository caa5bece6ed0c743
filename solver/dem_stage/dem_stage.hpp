// The particle stage: builds the scene's clusters (and explicit particles),
// splits them into systems that can touch one another, runs each system's
// DEM on the run's threads, and writes per cluster D_agg, sub-cluster
// counts and snapshots.
//
// Clusters far enough apart that no particle can reach another cluster in
// the run (centre distance above both cluster radii plus twice the largest
// distance a particle can travel, from the pulse speed and initial speeds)
// run as separate systems in parallel; closer ones share a system. Each
// system is deterministic, so results do not depend on the thread count.
#pragma once

#include <Eigen/Core>

#include <atomic>
#include <mutex>
#include <string>
#include <vector>

#include "coupling/pulse_field.hpp"
#include "coupling/fluid_coupling.hpp"
#include "dem/particle_arrays.hpp"
#include "core/result_sink.hpp"
#include "core/run_control.hpp"
#include "core/run_stopped.hpp"
#include "core/stage.hpp"
#include "coupling/cluster_traces.hpp"
#include "plan/effect_plan.hpp"
#include "scene/scene.hpp"

namespace sonodem::dem {

class DemStage final : public Stage {
 public:
  // Builds every cluster now (a random packing of thousands of particles
  // takes seconds: stop_requested is asked meanwhile, RunStopped thrown).
  DemStage(const Scene& scene, const EffectPlan& plan, const StopRequested& stop_requested = {});
  // Plans the scene's effects itself (tests, the accuracy study).
  explicit DemStage(const Scene& scene);
  // The coupled scene: each cluster's pulse is the dR/dt trace of the
  // acoustic cell holding its centre (cluster order), replacing scene.pulse.
  // acceleration_m_s2: per cluster the bubble integrator's step-mean d2R/dt2
  // (ClusterTraces), the pulse's dU/dt; empty: the trace's slope.
  void set_pulse_traces(const std::vector<std::vector<double>>& time_s,
                        const std::vector<std::vector<double>>& velocity_m_s,
                        const std::vector<std::vector<double>>& acceleration_m_s2 = {});
  // The effect "acoustic_flow": the acoustic velocity at each cluster's
  // centre (cluster frame x, y), added to its pulse's flow.
  void set_acoustic_flow_traces(std::vector<AcousticFlowTrace> traces) { acoustic_flow_ = std::move(traces); }
  // Initial cluster centres, absolute (x, y, z) [m], in cluster order.
  std::vector<Eigen::Vector3d> cluster_centres() const;
  // The coupled scene: at the start of its run the stage takes each
  // cluster's pulse (and, with acoustic_flow, the sound's velocity) from
  // the source, which must outlive the stage and have run first.
  void follow(const ClusterTraceSource& source) { trace_source_ = &source; }

  std::string_view name() const override { return "dem"; }
  void declare_outputs(ResultSink& sink) override;
  void run(StageContext& context) override;
  // The same on a pool of its own (control.threads), for a stage run alone.
  void run(ResultSink& sink, RunControl& control, RunReport& report);

  // What the stage built (for tests and the run report).
  struct ClusterInfo {
    std::string name;            // cluster_0001 ..., or "particles" for explicit ones
    Eigen::Vector3d centre_m;    // initial centre (pulse origin), absolute
    int system = 0;              // which DEM system it runs in
    std::vector<int> members;    // particle indices within that system
    // How far from centre_m its particles may get, as assumed when the
    // clusters were grouped into systems (its extent plus its reach); the
    // run checks it and warns when a particle got farther.
    double assumed_reach_m = 0;
    SeriesId d_agg = 0, subclusters = 0, largest_subcluster = 0;
    SeriesId position_frames = 0, velocity_frames = 0, label_frames = 0;
  };
  struct System {
    ParticleArrays particles;    // positions relative to origin_m
    Eigen::Vector3d origin_m = Eigen::Vector3d::Zero();
    std::vector<int> clusters;   // indices into clusters()
  };
  const std::vector<ClusterInfo>& clusters() const { return clusters_; }
  const std::vector<System>& systems() const { return systems_; }
  double time_step_s() const { return time_step_s_; }
  const NormalLawEntry& normal_law() const { return *normal_law_; }

 private:
  // A cluster's particles before they are split into systems.
  struct BuiltCluster {
    ClusterInfo info;
    std::vector<Eigen::Vector3d> positions, velocities, spins;
    std::vector<double> radii;
    double extent = 0;  // farthest particle surface from the centre
  };
  // Groups the clusters into systems that can touch, given how fast each
  // cluster's pulse can push its particles (one mean speed per cluster).
  void build_systems(const std::vector<double>& pulse_speed_m_s);
  void follow_traces(const ClusterTraces& traces);
  void run(ResultSink& sink, RunControl& control, RunReport& report, ThreadPool& pool);
  // How one cluster ended, for the run's summary (comparable across the
  // children of a sweep): its D_agg and sub-cluster count at the last
  // analysis, and when it first had more sub-clusters than at t = 0.
  struct ClusterOutcome {
    bool analysed = false;
    double initial_subclusters = 0;
    double final_subclusters = 0;
    double final_d_agg = 0;
    double breakup_time_s = -1;  // < 0: never more pieces than at the start
    double farthest_m = 0;       // the farthest any member got from centre_m (at the analyses)
  };
  // What one system's run counted, for the run's summary.
  struct SystemTally {
    double max_overlap_ratio = 0;
    std::int64_t steps = 0;
    std::int64_t particle_steps = 0;       // steps x particles
    std::int64_t contact_evaluations = 0;  // StepDiagnostics::contact_evaluations
    std::int64_t batched_contact_evaluations = 0;
  };
  void run_system(std::size_t index, ResultSink& sink, RunControl& control, std::mutex& sink_mutex,
                  std::atomic<double>& sim_time, std::atomic<bool>& abort, SystemTally& tally,
                  std::vector<ClusterOutcome>& outcomes);

  Scene scene_;
  std::vector<PulseSignal> traces_;  // per cluster, or empty
  std::vector<AcousticFlowTrace> acoustic_flow_;  // per cluster, or empty
  const ClusterTraceSource* trace_source_ = nullptr;
  const NormalLawEntry* normal_law_ = nullptr;  // from the plan: "auto" resolved
  TangentialLaw tangential_law_ = TangentialLaw::kThorntonYin;
  FluidForceSet fluid_forces_;
  double time_step_s_ = 0;
  std::vector<BuiltCluster> built_;
  std::vector<ClusterInfo> clusters_;
  std::vector<System> systems_;
};

}  // namespace sonodem::dem
