#include "dem_stage/dem_stage.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <numeric>

#include "analysis/aggregate_metrics.hpp"
#include "dem/cluster_builder.hpp"
#include "dem/contact/pair_properties.hpp"
#include "dem/dem_system.hpp"
#include "dem_stage/system_loop.hpp"
#include "coupling/fluid_coupling.hpp"
#include "core/solver_error.hpp"
#include "plan/validation.hpp"

namespace sonodem::dem {
namespace {

using Clock = std::chrono::steady_clock;

// A particle this far inside another (overlap / radius) means the step is
// too coarse for the impact: stop with the reason rather than let the
// particles pass through each other.
constexpr double kMaxOverlapRatio = 0.5;
// Steps between polls of the stop flag and checks for non-finite values.
constexpr std::int64_t kPollEverySteps = 256;

Eigen::Vector3d vec(const Vec3& v) { return {v.x, v.y, v.z}; }

double max_pulse_speed(const Pulse& pulse) {
  switch (pulse.signal) {
    case Pulse::Signal::kConstant: return std::abs(pulse.constant_velocity_m_s);
    case Pulse::Signal::kTable: {
      double m = 0;
      for (double v : pulse.table_velocity_m_s) m = std::max(m, std::abs(v));
      return m;
    }
    case Pulse::Signal::kNone: return 0;
  }
  return 0;
}

// Union-find over clusters for the systems.
int find_root(std::vector<int>& parent, int k) {
  while (parent[k] != k) k = parent[k] = parent[parent[k]];
  return k;
}

}  // namespace

DemStage::DemStage(const Scene& scene) : DemStage(scene, plan_effects_as_resolved(scene)) {}

DemStage::DemStage(const Scene& scene, const EffectPlan& plan, const StopRequested& stop_requested)
    : scene_(scene), normal_law_(plan.normal_law), tangential_law_(plan.tangential), fluid_forces_(plan.fluid_forces) {
  if (normal_law_ == nullptr) throw std::invalid_argument("DEM stage: the scene's plan has no normal contact law");
  const Material material = dem_material(scene);
  const double radius = scene.particles.radius_m;
  time_step_s_ = scene.numerics.dem.time_step_fraction * rayleigh_time_s(scene.particles);

  // Neighbours of a cluster touch at the zero-load JKR overlap, so an
  // adhesive cluster starts at rest in equilibrium (exactly touching for
  // Hertz and DMT).
  const double mass = material.density_kg_m3 * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
  const PairProperties pair = make_pair_properties(radius, radius, mass, mass, material, material);
  const double equilibrium_overlap = normal_law_->rest_overlap_m(pair);
  const double neighbour_distance = 2 * radius - equilibrium_overlap;

  std::vector<BuiltCluster>& built = built_;
  if (scene.clusters.present) {
    const auto& c = scene.clusters;
    std::vector<Eigen::Vector3d> centres;
    if (!c.centres_m.empty()) {
      for (const auto& v : c.centres_m) centres.push_back(vec(v));
    } else {
      centres = grid_centres(c.grid.rows, c.grid.columns, c.grid.first_column_x_m, c.grid.first_row_y_m,
                             c.grid.column_spacing_m, c.grid.row_spacing_m);
    }
    const std::vector<Eigen::Vector3d> local =
        c.packing == "random" ? random_dense_cluster(c.particle_count, radius, neighbour_distance, c.seed,
                                                     stop_requested)
                              : fcc_cluster(c.particle_count, neighbour_distance);
    for (std::size_t k = 0; k < centres.size(); ++k) {
      BuiltCluster b;
      b.info.name = fmt::format("cluster_{:04d}", k + 1);
      b.info.centre_m = centres[k];
      for (const auto& x : local) {
        b.positions.push_back(centres[k] + x);
        b.velocities.emplace_back(Eigen::Vector3d::Zero());
        b.spins.emplace_back(Eigen::Vector3d::Zero());
        b.radii.push_back(radius);
        b.extent = std::max(b.extent, x.norm() + radius);
      }
      built.push_back(std::move(b));
    }
  }
  if (!scene.particles.explicit_particles.empty()) {
    BuiltCluster b;
    b.info.name = "particles";
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (const auto& e : scene.particles.explicit_particles) centre += vec(e.position_m);
    centre /= static_cast<double>(scene.particles.explicit_particles.size());
    b.info.centre_m = centre;
    for (const auto& e : scene.particles.explicit_particles) {
      b.positions.push_back(vec(e.position_m));
      b.velocities.push_back(vec(e.velocity_m_s));
      b.spins.push_back(vec(e.angular_velocity_rad_s));
      b.radii.push_back(e.radius_m);
      b.extent = std::max(b.extent, (vec(e.position_m) - centre).norm() + e.radius_m);
    }
    built.push_back(std::move(b));
  }

  build_systems(std::vector<double>(built_.size(), max_pulse_speed(scene.pulse)));
}

void DemStage::set_pulse_traces(const std::vector<std::vector<double>>& time_s,
                                const std::vector<std::vector<double>>& velocity_m_s,
                                const std::vector<std::vector<double>>& acceleration_m_s2) {
  if (time_s.size() != clusters_.size() || velocity_m_s.size() != clusters_.size() ||
      (!acceleration_m_s2.empty() && acceleration_m_s2.size() != clusters_.size())) {
    throw std::invalid_argument(fmt::format("DEM: {} pulse traces for {} clusters", time_s.size(), clusters_.size()));
  }
  traces_.clear();
  // Which clusters can meet depends on how far the pulses push: a particle
  // does not outrun the fluid, so no farther than the fluid's own path
  // integral of |U| dt (a collapse's brief km/s spike moves it little).
  // Each cluster has its own pulse, so its own reach: the clusters under
  // the tip, whose pulses are strong, must not make the quiet ones far away
  // share a system (one thread) with them.
  std::vector<double> mean_speed;
  for (std::size_t c = 0; c < time_s.size(); ++c) {
    double path = 0;
    for (std::size_t k = 1; k < time_s[c].size(); ++k) {
      path += 0.5 * (std::abs(velocity_m_s[c][k]) + std::abs(velocity_m_s[c][k - 1])) * (time_s[c][k] - time_s[c][k - 1]);
    }
    mean_speed.push_back(path / scene_.end_time_s);
    traces_.push_back(PulseSignal::table(time_s[c], velocity_m_s[c],
                                         acceleration_m_s2.empty() ? std::vector<double>{} : acceleration_m_s2[c]));
  }
  build_systems(mean_speed);
}

void DemStage::build_systems(const std::vector<double>& pulse_speed_m_s) {
  const Material material = dem_material(scene_);
  const double radius = scene_.particles.radius_m;
  const auto& built = built_;
  // Declared outputs survive a regrouping (clusters keep their order).
  const std::vector<ClusterInfo> declared = clusters_;
  systems_.clear();
  clusters_.clear();
  // How far a cluster's particles can get in the run: no faster than its
  // fluid pulse (drag pulls them towards the fluid speed) or their own
  // initial speed, with a factor 2 for what inertia and contacts add.
  std::vector<double> travel(built.size());
  for (std::size_t c = 0; c < built.size(); ++c) {
    double fastest = pulse_speed_m_s.at(c);
    for (const auto& v : built[c].velocities) fastest = std::max(fastest, v.norm());
    travel[c] = 2.0 * fastest * scene_.end_time_s;
  }
  std::vector<int> parent(built.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (std::size_t a = 0; a < built.size(); ++a) {
    for (std::size_t b = a + 1; b < built.size(); ++b) {
      const double gap = (built[a].info.centre_m - built[b].info.centre_m).norm() - built[a].extent -
                         built[b].extent;
      if (gap <= travel[a] + travel[b] + 4 * radius) parent[find_root(parent, a)] = find_root(parent, b);
    }
  }
  std::vector<int> system_of_root(built.size(), -1);
  for (std::size_t k = 0; k < built.size(); ++k) {
    const int root = find_root(parent, k);
    if (system_of_root[root] < 0) {
      system_of_root[root] = static_cast<int>(systems_.size());
      systems_.emplace_back();
    }
    System& sys = systems_[system_of_root[root]];
    ClusterInfo info = built[k].info;
    info.system = system_of_root[root];
    info.assumed_reach_m = built[k].extent + travel[k];
    if (sys.clusters.empty()) sys.origin_m = built[k].info.centre_m;
    const int cluster_index = static_cast<int>(clusters_.size());
    for (std::size_t p = 0; p < built[k].positions.size(); ++p) {
      info.members.push_back(static_cast<int>(sys.particles.size()));
      // Positions relative to the system's origin: micrometre particles at
      // centimetre offsets keep their precision.
      sys.particles.add(built[k].positions[p] - sys.origin_m, built[k].velocities[p], built[k].spins[p],
                        built[k].radii[p], material.density_kg_m3, cluster_index);
    }
    sys.clusters.push_back(cluster_index);
    if (static_cast<std::size_t>(cluster_index) < declared.size()) {
      const ClusterInfo& d = declared[static_cast<std::size_t>(cluster_index)];
      info.d_agg = d.d_agg;
      info.subclusters = d.subclusters;
      info.largest_subcluster = d.largest_subcluster;
      info.position_frames = d.position_frames;
      info.velocity_frames = d.velocity_frames;
      info.label_frames = d.label_frames;
    }
    clusters_.push_back(std::move(info));
  }
}

void DemStage::follow_traces(const ClusterTraces& traces) {
  set_pulse_traces(traces.time_s, traces.wall_velocity_m_s, traces.wall_acceleration_m_s2);
  if (!fluid_forces_.has(FluidForce::kAcousticFlow)) return;
  // The cluster frame's x is the radial direction of a centre at x > 0
  // (and v_r vanishes on the axis); its y is the crucible's z.
  std::vector<AcousticFlowTrace> flows;
  const auto centres = cluster_centres();
  for (std::size_t c = 0; c < centres.size(); ++c) {
    std::vector<double> vx = traces.velocity_r_m_s.at(c);
    if (centres[c].x() < 0)
      for (double& v : vx) v = -v;
    flows.emplace_back(traces.time_s[c], std::move(vx), traces.velocity_z_m_s.at(c));
  }
  set_acoustic_flow_traces(std::move(flows));
}

std::vector<Eigen::Vector3d> DemStage::cluster_centres() const {
  std::vector<Eigen::Vector3d> out;
  for (const auto& c : clusters_) out.push_back(c.centre_m);
  return out;
}

void DemStage::declare_outputs(ResultSink& sink) {
  const bool snapshots = !scene_.outputs.snapshot_times_s.empty();
  for (auto& c : clusters_) {
    c.d_agg = sink.declare_series(c.name, "d_agg", "1");
    c.subclusters = sink.declare_series(c.name, "subclusters", "1");
    c.largest_subcluster = sink.declare_series(c.name, "largest_subcluster", "1");
    if (snapshots) {
      const std::size_t n = c.members.size();
      c.position_frames = sink.declare_frames(c.name, "position", "m", n, 3, ResultSink::FrameType::kFloat64);
      c.velocity_frames = sink.declare_frames(c.name, "velocity", "m/s", n, 3, ResultSink::FrameType::kFloat64);
      c.label_frames = sink.declare_frames(c.name, "subcluster", "1", n, 1, ResultSink::FrameType::kInt32);
    }
  }
}

void DemStage::run(ResultSink& sink, RunControl& control, RunReport& report) {
  ThreadPool pool(control.threads);
  run(sink, control, report, pool);
}

void DemStage::run(StageContext& context) {
  run(context.sink, context.control, context.report, context.pool);
}

void DemStage::run(ResultSink& sink, RunControl& control, RunReport& report, ThreadPool& pool) {
  if (trace_source_ != nullptr) follow_traces(trace_source_->cluster_traces());
  const auto started = Clock::now();
  const std::size_t count = systems_.size();
  std::vector<std::atomic<double>> sim_time(count);
  for (auto& t : sim_time) t.store(0.0);
  std::vector<SystemTally> tallies(count);
  // One entry per cluster; a cluster belongs to exactly one system, so the
  // workers write disjoint entries.
  std::vector<ClusterOutcome> outcomes(clusters_.size());
  std::atomic<bool> abort{false};
  std::atomic<std::size_t> next{0};
  // Largest systems first (longest-processing-time order): a big system
  // started last would leave the other threads idle at the end.
  std::vector<std::size_t> order(count);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return systems_[a].particles.size() > systems_[b].particles.size();
  });
  std::mutex sink_mutex, error_mutex;
  std::exception_ptr error;

  const int threads = std::max(1, std::min<int>(pool.size(), static_cast<int>(count)));
  auto worker = [&](std::size_t) {
    while (!abort.load()) {
      const std::size_t slot = next.fetch_add(1);
      if (slot >= count) break;
      const std::size_t k = order[slot];
      try {
        run_system(k, sink, control, sink_mutex, sim_time[k], abort, tallies[k], outcomes);
      } catch (...) {
        std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
        abort.store(true);
      }
    }
  };

  // This thread reports progress while the workers run the systems.
  const double end = scene_.end_time_s;
  const double start = scene_.particles.release_time_s;
  auto report_progress = [&](bool final) {
    if (!control.on_progress) return;
    double done = 0;  // simulated time past the release, summed over the systems
    for (auto& t : sim_time) done += std::clamp(t.load(), start, end) - start;
    const double fraction = count ? done / ((end - start) * static_cast<double>(count)) : 1.0;
    const double wall = std::chrono::duration<double>(Clock::now() - started).count();
    ProgressSample s;
    s.fraction = final ? 1.0 : fraction;
    s.stage = "dem";
    s.sim_time_s = count ? start + done / static_cast<double>(count) : end;
    s.wall_time_s = wall;
    s.eta_s = fraction > 0 ? wall * (1 - fraction) / fraction : 0;
    s.observables = {{"systems_done", static_cast<double>(std::min(next.load(), count))}};
    control.on_progress(s);
  };
  auto last_report = Clock::now();
  pool.parallel_for(static_cast<std::size_t>(threads), worker, std::chrono::milliseconds(20), [&] {
    if (Clock::now() - last_report > std::chrono::duration<double>(control.progress_interval_s)) {
      last_report = Clock::now();
      report_progress(false);
    }
  });
  if (error) std::rethrow_exception(error);

  std::int64_t total_steps = 0, particle_steps = 0, contact_evaluations = 0, batched_evaluations = 0;
  double overlap = 0;
  for (const SystemTally& t : tallies) {
    total_steps += t.steps;
    particle_steps += t.particle_steps;
    contact_evaluations += t.contact_evaluations;
    batched_evaluations += t.batched_contact_evaluations;
    overlap = std::max(overlap, t.max_overlap_ratio);
  }
  report.summary["dem.systems"] = static_cast<double>(count);
  report.summary["dem.clusters"] = static_cast<double>(clusters_.size());
  report.summary["dem.time_step_s"] = time_step_s_;
  report.summary["dem.steps"] = static_cast<double>(total_steps);
  // The work done, for speed per particle and per contact (sonodem bench dem).
  report.summary["dem.particle_steps"] = static_cast<double>(particle_steps);
  report.summary["dem.contact_evaluations"] = static_cast<double>(contact_evaluations);
  // Of those, the ones the batched JKR path took (dem/contact/bonded_jkr_batch.hpp).
  report.summary["dem.batched_contact_evaluations"] = static_cast<double>(batched_evaluations);
  report.summary["dem.max_overlap_ratio"] = overlap;
  // Over all clusters (the explicit particles count as one): the numbers a
  // sweep's summary table compares.
  {
    double d_agg_sum = 0, d_agg_max = 0, broken = 0, first_breakup = -1;
    std::size_t analysed = 0;
    for (const auto& o : outcomes) {
      if (!o.analysed) continue;
      ++analysed;
      d_agg_sum += o.final_d_agg;
      d_agg_max = std::max(d_agg_max, o.final_d_agg);
      if (o.final_subclusters > o.initial_subclusters) broken += 1;
      if (o.breakup_time_s >= 0 && (first_breakup < 0 || o.breakup_time_s < first_breakup)) {
        first_breakup = o.breakup_time_s;
      }
    }
    // The grouping into systems assumed each cluster's particles stay
    // within its reach; clusters in different systems cannot touch only if
    // that held. Say so when it did not (only the explicit particles, one
    // system of their own, are exempt).
    if (systems_.size() > 1) {
      for (std::size_t c = 0; c < outcomes.size() && c < clusters_.size(); ++c) {
        const auto& o = outcomes[c];
        if (o.analysed && o.farthest_m > clusters_[c].assumed_reach_m) {
          report.warnings.push_back(fmt::format(
              "DEM: a particle of {} got {:.3g} m from its centre, beyond the {:.3g} m assumed when the clusters "
              "were grouped into {} independent systems; contacts with another system's clusters were not computed",
              clusters_[c].name, o.farthest_m, clusters_[c].assumed_reach_m, systems_.size()));
        }
      }
    }
    if (analysed > 0) {
      report.summary["dem.d_agg_final_mean"] = d_agg_sum / static_cast<double>(analysed);
      report.summary["dem.d_agg_final_max"] = d_agg_max;
      report.summary["dem.clusters_broken"] = broken;
      if (first_breakup >= 0) report.summary["dem.breakup_time_first_s"] = first_breakup;
    }
  }
  report.stage_wall_time_s["dem"] = std::chrono::duration<double>(Clock::now() - started).count();
  if (control.stop_requested()) {
    report.cancelled = true;
  } else {
    report.sim_time_reached_s = std::max(report.sim_time_reached_s, end);
    report_progress(true);
  }
}

void DemStage::run_system(std::size_t index, ResultSink& sink, RunControl& control, std::mutex& sink_mutex,
                          std::atomic<double>& sim_time, std::atomic<bool>& abort, SystemTally& tally,
                          std::vector<ClusterOutcome>& outcomes) {
  const System& spec = systems_[index];
  DemSettings settings;
  settings.time_step_s = time_step_s_;
  settings.normal_damping_ratio = scene_.numerics.dem.normal_damping_ratio;
  settings.skin_m = scene_.numerics.dem.skin_fraction * scene_.particles.radius_m;
  settings.start_time_s = scene_.particles.release_time_s;
  const Material material = dem_material(scene_);
  // A bonded pair may hold beyond contact (JKR down to delta_f, whose
  // size grows with R* as R*^(1/3)): the pair of the two largest particles
  // reaches farthest. 2x margin.
  double range_extra = 0;
  {
    const double r = *std::max_element(spec.particles.radius_m.begin(), spec.particles.radius_m.end());
    const double mass = material.density_kg_m3 * 4.0 / 3.0 * std::numbers::pi * r * r * r;
    const double reach = -normal_law_->interaction_overlap_m(make_pair_properties(r, r, mass, mass, material, material));
    if (reach > 0) range_extra = 2 * reach;
  }
  DemSystem system(spec.particles, material, settings, range_extra);

  // Pulse centres in this system's frame, one per cluster.
  std::vector<Eigen::Vector3d> centres;
  for (int c : spec.clusters) centres.push_back(clusters_[c].centre_m - spec.origin_m);
  std::vector<int> local_cluster(clusters_.size(), -1);
  for (std::size_t k = 0; k < spec.clusters.size(); ++k) local_cluster[spec.clusters[k]] = static_cast<int>(k);
  std::vector<PulseSignal> signals;
  if (!traces_.empty()) {
    for (int c : spec.clusters) signals.push_back(traces_.at(static_cast<std::size_t>(c)));
  }
  std::vector<AcousticFlowTrace> flows;
  if (!acoustic_flow_.empty()) {
    for (int c : spec.clusters) flows.push_back(acoustic_flow_.at(static_cast<std::size_t>(c)));
  }
  const FluidCoupling fluid(scene_, fluid_forces_, centres, signals, flows);

  const double end = scene_.end_time_s;
  const double start = scene_.particles.release_time_s;
  const double sample_every = scene_.outputs.dem_sample_interval_s;
  const auto& snapshot_times = scene_.outputs.snapshot_times_s;
  // Snapshots asked for before the release have no particles to show.
  std::size_t next_snapshot = 0;
  while (next_snapshot < snapshot_times.size() && snapshot_times[next_snapshot] < start - 0.5 * time_step_s_) {
    ++next_snapshot;
  }
  std::int64_t sample_index = 0;

  // Per-cluster buffers, appended under the sink's lock in batches.
  struct Buffer {
    std::vector<double> time, d_agg, count, largest;
  };
  std::vector<Buffer> buffers(spec.clusters.size());
  auto flush_buffers = [&] {
    std::lock_guard lock(sink_mutex);
    for (std::size_t k = 0; k < spec.clusters.size(); ++k) {
      auto& b = buffers[k];
      if (b.time.empty()) continue;
      const ClusterInfo& c = clusters_[spec.clusters[k]];
      sink.append(c.d_agg, b.time, b.d_agg);
      sink.append(c.subclusters, b.time, b.count);
      sink.append(c.largest_subcluster, b.time, b.largest);
      b = Buffer{};
    }
  };

  // Sub-clusters of each cluster from the bonded contacts between its own
  // members (a cluster's D_agg and pieces are its own business).
  auto analyse = [&](double t, bool snapshot) {
    const auto bonds = system.bonded_pairs();
    const auto& p = system.particles();
    std::vector<int> position_in_cluster(p.size(), -1);
    for (std::size_t k = 0; k < spec.clusters.size(); ++k) {
      const ClusterInfo& c = clusters_[spec.clusters[k]];
      for (std::size_t m = 0; m < c.members.size(); ++m) position_in_cluster[c.members[m]] = static_cast<int>(m);
    }
    std::vector<std::vector<std::pair<int, int>>> cluster_bonds(spec.clusters.size());
    for (const auto& [i, j] : bonds) {
      if (p.cluster[i] != p.cluster[j]) continue;
      cluster_bonds[local_cluster[p.cluster[i]]].emplace_back(position_in_cluster[i], position_in_cluster[j]);
    }
    for (std::size_t k = 0; k < spec.clusters.size(); ++k) {
      const ClusterInfo& c = clusters_[spec.clusters[k]];
      std::vector<Eigen::Vector3d> x;
      x.reserve(c.members.size());
      for (int m : c.members) x.push_back(p.position_m[m]);
      const double d_agg = analysis::aggregate_dispersion(x, scene_.particles.radius_m);
      const Eigen::Vector3d centre = c.centre_m - spec.origin_m;
      double farthest = 0;
      for (const auto& xm : x) farthest = std::max(farthest, (xm - centre).norm());
      const auto sub = analysis::find_subclusters(static_cast<int>(c.members.size()), cluster_bonds[k]);
      auto& b = buffers[k];
      b.time.push_back(t);
      b.d_agg.push_back(d_agg);
      b.count.push_back(sub.count);
      b.largest.push_back(sub.largest);
      ClusterOutcome& o = outcomes[static_cast<std::size_t>(spec.clusters[k])];
      if (!o.analysed) {
        o.analysed = true;
        o.initial_subclusters = sub.count;
      }
      if (o.breakup_time_s < 0 && sub.count > o.initial_subclusters) o.breakup_time_s = t;
      o.final_subclusters = sub.count;
      o.final_d_agg = d_agg;
      o.farthest_m = std::max(o.farthest_m, farthest);
      if (snapshot) {
        std::vector<double> pos, vel;
        for (int m : c.members) {
          const Eigen::Vector3d xa = p.position_m[m] + spec.origin_m;
          pos.insert(pos.end(), {xa.x(), xa.y(), xa.z()});
          const auto& v = p.velocity_m_s[m];
          vel.insert(vel.end(), {v.x(), v.y(), v.z()});
        }
        std::lock_guard lock(sink_mutex);
        sink.append_frame(c.position_frames, system.step_count(), t, pos);
        sink.append_frame(c.velocity_frames, system.step_count(), t, vel);
        sink.append_frame_int(c.label_frames, system.step_count(), t, sub.labels);
      }
    }
  };

  auto check_finite = [&] {
    const auto& p = system.particles();
    for (std::size_t k = 0; k < p.size(); ++k) {
      if (!p.position_m[k].allFinite() || !p.velocity_m_s[k].allFinite() ||
          !p.angular_velocity_rad_s[k].allFinite()) {
        throw SolverError(fmt::format("DEM: particle {} of {} became non-finite at t = {:.6e} s; lower "
                                      "numerics.dem.time_step_fraction",
                                      k, clusters_[p.cluster[k]].name, system.time_s()),
                          system.time_s());
      }
    }
    if (system.diagnostics().max_overlap_ratio > kMaxOverlapRatio) {
      throw SolverError(fmt::format("DEM: an overlap reached {:.3g} particle radii at t = {:.6e} s (limit {}): the "
                                    "time step {:.3e} s is too coarse for this impact; lower "
                                    "numerics.dem.time_step_fraction",
                                    system.diagnostics().max_overlap_ratio, system.time_s(), kMaxOverlapRatio,
                                    time_step_s_),
                        system.time_s());
    }
  };

  // What happens between steps; the time loop itself is the normal law's
  // (dem_stage/system_loop.hpp), instantiated where the law is registered.
  // Samples on the run's own grid of sample_every from 0, the first at the
  // release: curves of runs released at different times line up.
  double next_sample_time = start;
  sample_index = static_cast<std::int64_t>(std::floor(start / sample_every + 1e-9));
  SystemLoop loop{system, fluid, local_cluster, {}, {}, kPollEverySteps};
  loop.observe = [&] {
    const double t = system.time_s();
    const bool sample_due = t >= next_sample_time - 0.5 * time_step_s_;
    const bool snapshot_due =
        next_snapshot < snapshot_times.size() && t >= snapshot_times[next_snapshot] - 0.5 * time_step_s_;
    const bool at_end = t >= end - 0.5 * time_step_s_;
    if (sample_due || snapshot_due || at_end) {
      analyse(t, snapshot_due);
      if (snapshot_due) ++next_snapshot;
      if (sample_due) next_sample_time = static_cast<double>(++sample_index) * sample_every;
      if (buffers.front().time.size() >= 64) flush_buffers();
    }
    return at_end;
  };
  loop.poll = [&] {
    try {
      check_finite();
    } catch (const SolverError&) {
      // Keep what was sampled before the failure readable (the samples
      // since the last poll may already hold NaN: cut them there).
      for (auto& b : buffers) {
        std::size_t keep = 0;
        while (keep < b.time.size() && std::isfinite(b.d_agg[keep])) ++keep;
        b.time.resize(keep);
        b.d_agg.resize(keep);
        b.count.resize(keep);
        b.largest.resize(keep);
      }
      flush_buffers();
      throw;
    }
    sim_time.store(system.time_s());
    return control.stop_requested() || abort.load();
  };
  normal_law_->run_system(loop, tangential_law_);
  check_finite();
  flush_buffers();
  sim_time.store(control.stop_requested() ? system.time_s() : end);
  tally.max_overlap_ratio = system.diagnostics().max_overlap_ratio;
  tally.steps = system.step_count();
  tally.particle_steps = system.step_count() * static_cast<std::int64_t>(system.particles().size());
  tally.contact_evaluations = system.diagnostics().contact_evaluations;
  tally.batched_contact_evaluations = system.diagnostics().batched_contact_evaluations;
}

}  // namespace sonodem::dem
