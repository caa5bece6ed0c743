// The coupled scene (sound -> bubbles -> clusters) and the rule that only
// the effects a scene asks for are built.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <utility>
#include <vector>

#include "run/simulation.hpp"
#include "plan/validation.hpp"
#include "support/memory_sink.hpp"

namespace sonodem {
namespace {

Scene small_coupled_scene() {
  Scene s;
  s.end_time_s = 1e-5;
  s.sonotrode.amplitude_m = 5e-6;
  s.bubbles.number_density_per_m3 = 1e9;
  s.effects.acoustic = "linear";
  s.effects.bubbles = "rayleigh_plesset";
  s.effects.dem = "on";
  s.effects.normal_contact = "jkr";
  s.effects.fluid_forces = {"drag"};
  s.clusters.present = true;
  s.clusters.grid.rows = 2;  // cluster 1 on the axis under the tip, cluster 2 a row lower
  s.clusters.grid.columns = 1;
  s.clusters.grid.first_row_y_m = -0.03;
  s.numerics.acoustic.grid_spacing_m = 2e-3;
  return s;
}

TEST(CoupledScene, EachClusterIsDrivenByTheBubbleUnderItsCentre) {
  Scene s = small_coupled_scene();
  ASSERT_TRUE(prepare_scene(s).empty());
  test_support::MemorySink sink;
  RunControl control;
  control.threads = 2;
  const RunReport report = run_simulation(s, sink, control);
  EXPECT_EQ(report.effects,
            (std::vector<std::string>{"acoustic=linear", "acoustic_scheme=leapfrog_order6", "sonotrode=vibrating_tip",
                                      "bubble_field=rayleigh_plesset", "dem=on", "normal_contact=jkr",
                                      "tangential_contact=thornton_yin", "fluid_force=drag", "pulse=acoustic_trace"}));
  EXPECT_EQ(sink.effects(), report.effects);
  // Both stages ran, and each cluster has its dR/dt trace next to its D_agg.
  EXPECT_TRUE(report.stage_wall_time_s.count("acoustic"));
  EXPECT_TRUE(report.stage_wall_time_s.count("dem"));
  for (const char* c : {"cluster_0001", "cluster_0002"}) {
    const auto& dr_dt = sink.values(std::string(c) + "/wall_velocity");
    const auto& d_agg = sink.values(std::string(c) + "/d_agg");
    ASSERT_FALSE(dr_dt.empty());
    ASSERT_FALSE(d_agg.empty());
    double swing = 0;
    for (double v : dr_dt) swing = std::max(swing, std::abs(v));
    EXPECT_GT(swing, 0.0) << c << ": the sound reaches the bubble under the cluster";
  }
  // The valley/peak table of the chosen cluster (the last one here: 23 is
  // clamped to the 2 clusters there are).
  const auto& swings = sink.values("cluster_0002/dr_dt_swing");
  const auto& peaks = sink.values("cluster_0002/dr_dt_peak");
  const auto& valleys = sink.values("cluster_0002/dr_dt_valley");
  ASSERT_FALSE(swings.empty());
  ASSERT_EQ(peaks.size(), swings.size());
  for (std::size_t k = 0; k < swings.size(); ++k) EXPECT_DOUBLE_EQ(swings[k], peaks[k] - valleys[k]);
  EXPECT_DOUBLE_EQ(report.summary.at("table.largest_swing_m_s"), *std::max_element(swings.begin(), swings.end()));
  // Different positions, different traces, different breakup.
  EXPECT_NE(sink.values("cluster_0001/wall_velocity"), sink.values("cluster_0002/wall_velocity"));
  EXPECT_NE(sink.values("cluster_0001/d_agg").back(), sink.values("cluster_0002/d_agg").back());
  EXPECT_EQ(sink.non_finite_values(), 0u);
}

TEST(CoupledScene, AStageTheSceneDoesNotAskForIsNeverEntered) {
  Scene s;
  s.end_time_s = 1e-5;
  s.drive.waveform = PressureDrive::Waveform::kHarmonic;
  ASSERT_TRUE(prepare_scene(s).empty());
  test_support::MemorySink sink;
  RunControl control;
  const RunReport report = run_simulation(s, sink, control);
  // Only the single-bubble stage ran (and timed itself); nothing of the
  // acoustic or particle stages was declared.
  EXPECT_EQ(report.stage_wall_time_s.size(), 1u);
  EXPECT_TRUE(report.stage_wall_time_s.count("bubble"));
  EXPECT_EQ(report.effects, (std::vector<std::string>{"bubbles=rayleigh_plesset", "drive=harmonic"}));
  EXPECT_FALSE(sink.has_frames("fields/pressure"));
  for (const auto& [key, value] : report.summary) {
    EXPECT_EQ(key.rfind("bubble.", 0), 0u) << key << " comes from a stage that should not have run";
  }
}

TEST(CoupledScene, SwitchingOffAnEffectThatIsZeroLeavesResultsIdentical) {
  // Without friction the particles never spin and the pulse's flow is
  // irrotational, so Magnus and Saffman forces are exactly zero here.
  Scene base;
  base.end_time_s = 3e-7;
  base.effects.bubbles = "off";
  base.effects.dem = "on";
  base.effects.normal_contact = "jkr";
  base.effects.tangential_contact = "none";
  base.effects.fluid_forces = {"drag"};
  base.clusters.present = true;
  base.pulse.signal = Pulse::Signal::kConstant;
  base.pulse.constant_velocity_m_s = 30;
  base.pulse.bubble_radius_m = 1e-5;
  Scene more = base;
  more.effects.fluid_forces = {"drag", "magnus", "saffman"};
  ASSERT_TRUE(prepare_scene(base).empty());
  ASSERT_TRUE(prepare_scene(more).empty());
  test_support::MemorySink a, b;
  RunControl ca, cb;
  const RunReport ra = run_simulation(base, a, ca);
  const RunReport rb = run_simulation(more, b, cb);
  EXPECT_EQ(a.values("cluster_0001/d_agg"), b.values("cluster_0001/d_agg"));
  EXPECT_EQ(a.values("cluster_0001/subclusters"), b.values("cluster_0001/subclusters"));
  // The effects lists say what was built.
  EXPECT_EQ(std::count(rb.effects.begin(), rb.effects.end(), "fluid_force=magnus"), 1);
  EXPECT_EQ(std::count(ra.effects.begin(), ra.effects.end(), "fluid_force=magnus"), 0);
}

TEST(CoupledScene, TheAcousticFlowActsOnTheClustersWhenAskedFor) {
  Scene plain = small_coupled_scene();
  plain.end_time_s = 4e-6;
  plain.effects.fluid_forces = {"drag", "pressure_gradient"};
  Scene with_flow = plain;
  with_flow.effects.fluid_forces = {"drag", "pressure_gradient", "acoustic_flow"};
  ASSERT_TRUE(prepare_scene(plain).empty());
  ASSERT_TRUE(prepare_scene(with_flow).empty());
  test_support::MemorySink a, b;
  RunControl ca, cb;
  run_simulation(plain, a, ca);
  const RunReport rb = run_simulation(with_flow, b, cb);
  EXPECT_EQ(std::count(rb.effects.begin(), rb.effects.end(), "fluid_force=acoustic_flow"), 1);
  // The same sound and bubbles; the clusters now also ride the acoustic
  // flow, so their particles end elsewhere.
  EXPECT_EQ(a.values("cluster_0002/wall_velocity"), b.values("cluster_0002/wall_velocity"));
  EXPECT_NE(a.values("cluster_0002/d_agg"), b.values("cluster_0002/d_agg"));
  // Without the acoustic stage there is no acoustic flow to add.
  Scene prescribed;
  prescribed.end_time_s = 1e-7;
  prescribed.effects.bubbles = "off";
  prescribed.effects.dem = "on";
  prescribed.effects.fluid_forces = {"drag", "acoustic_flow"};
  prescribed.clusters.present = true;
  prescribed.pulse.signal = Pulse::Signal::kConstant;
  const auto problems = prepare_scene(prescribed);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].value, "acoustic_flow");
}

// A trace's samples as a pulse table, every interval split at its midpoint
// (velocity: the linear interpolant there; acceleration: the interval's
// step mean for both halves, the mean over each half being unknown).
void resample_at_half_step(const std::vector<double>& t, const std::vector<double>& v, const std::vector<double>& a,
                           Pulse& pulse) {
  pulse.signal = Pulse::Signal::kTable;
  pulse.table_time_s.clear();
  pulse.table_velocity_m_s.clear();
  pulse.table_acceleration_m_s2.clear();
  for (std::size_t k = 0; k < t.size(); ++k) {
    pulse.table_time_s.push_back(t[k]);
    pulse.table_velocity_m_s.push_back(v[k]);
    pulse.table_acceleration_m_s2.push_back(a[k]);
    if (k + 1 == t.size()) break;
    pulse.table_time_s.push_back(0.5 * (t[k] + t[k + 1]));
    pulse.table_velocity_m_s.push_back(0.5 * (v[k] + v[k + 1]));
    pulse.table_acceleration_m_s2.push_back(a[k]);
  }
}

TEST(CoupledScene, ATraceResampledAtHalfTheAcousticStepGivesTheSameDemOutcome) {
  // The pulse's dU/dt is the bubble integrator's step mean, written next to
  // the trace (pulse_acceleration). Fed back as a pulse table at the
  // acoustic step, or resampled at half of it, the DEM must come out the
  // same as in the coupled run: the pressure-gradient force follows the
  // bubble model, not the trace's sampling.
  Scene coupled = small_coupled_scene();
  coupled.clusters.grid.rows = 1;  // one cluster: one pulse, as a table gives
  coupled.effects.fluid_forces = {"drag", "pressure_gradient"};
  coupled.outputs.snapshot_times_s = {coupled.end_time_s};
  Scene replay = coupled;
  ASSERT_TRUE(prepare_scene(coupled).empty());
  test_support::MemorySink a;
  RunControl control;
  control.threads = 2;
  run_simulation(coupled, a, control);
  const auto& t = a.times("cluster_0001/pulse_velocity");
  const auto& v = a.values("cluster_0001/pulse_velocity");
  const auto& acc = a.values("cluster_0001/pulse_acceleration");
  ASSERT_GT(t.size(), 10u);
  ASSERT_EQ(a.times("cluster_0001/pulse_acceleration"), t);
  // Consistent with the recorded velocity: v_k + a_k (t_k+1 - t_k) = v_k+1
  // to rounding (1e-9 of the trace's largest speed); the last is 0.
  double speed = 0, largest_rate = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    speed = std::max(speed, std::abs(v[k]));
    largest_rate = std::max(largest_rate, std::abs(acc[k]));
  }
  ASSERT_GT(speed, 0.0);
  for (std::size_t k = 0; k + 1 < t.size(); ++k) {
    EXPECT_NEAR(v[k] + acc[k] * (t[k + 1] - t[k]), v[k + 1], 1e-9 * speed) << "sample " << k;
  }
  EXPECT_EQ(acc.back(), 0.0);

  replay.effects.acoustic = "off";
  replay.effects.bubbles = "off";
  const auto dem_outcome = [&](Pulse pulse) {
    Scene s = replay;
    s.pulse = std::move(pulse);
    s.pulse.bubble_radius_m = coupled.pulse.bubble_radius_m;  // the same core
    const auto violations = prepare_scene(s);
    EXPECT_TRUE(violations.empty()) << violations.front().field;
    auto sink = std::make_unique<test_support::MemorySink>();
    RunControl c;
    c.threads = 2;
    run_simulation(s, *sink, c);
    return sink;
  };
  Pulse same;
  same.signal = Pulse::Signal::kTable;
  same.table_time_s = t;
  same.table_velocity_m_s = v;
  same.table_acceleration_m_s2 = acc;
  Pulse half;
  resample_at_half_step(t, v, acc, half);
  ASSERT_EQ(half.table_time_s.size(), 2 * t.size() - 1);
  Pulse no_pressure_gradient = same;  // Du/Dt = 0: must differ
  std::fill(no_pressure_gradient.table_acceleration_m_s2.begin(), no_pressure_gradient.table_acceleration_m_s2.end(),
            0.0);

  const auto final_velocities = [](const test_support::MemorySink& s) {
    const auto& f = s.frames("cluster_0001/velocity");
    const auto last = f.frame(f.frame_count() - 1);
    return std::vector<double>(last.begin(), last.end());
  };
  const std::vector<double> reference = final_velocities(a);
  double particle_speed = 0;
  for (double x : reference) particle_speed = std::max(particle_speed, std::abs(x));
  ASSERT_GT(particle_speed, 0.0);
  const auto largest_gap = [&](const std::vector<double>& other) {
    double gap = 0;
    for (std::size_t k = 0; k < reference.size(); ++k) gap = std::max(gap, std::abs(other[k] - reference[k]));
    return gap;
  };
  const auto& d_ref = a.values("cluster_0001/d_agg");
  const auto largest_d_agg_gap = [&](const test_support::MemorySink& s) {
    const auto& d = s.values("cluster_0001/d_agg");
    EXPECT_EQ(d.size(), d_ref.size());
    double gap = 0;
    for (std::size_t k = 0; k < std::min(d.size(), d_ref.size()); ++k) {
      gap = std::max(gap, std::abs(d[k] - d_ref[k]) / std::max(1.0, std::abs(d_ref[k])));
    }
    return gap;
  };
  const auto same_run = dem_outcome(same);
  const auto half_run = dem_outcome(half);
  const auto without = dem_outcome(no_pressure_gradient);
  std::printf("  trace: %zu samples, |U| <= %.3g m/s, |dU/dt| <= %.3g m/s2; final D_agg %.6g, %g subclusters; "
              "particles <= %.3g m/s\n",
              t.size(), speed, largest_rate, d_ref.back(), a.values("cluster_0001/subclusters").back(), particle_speed);
  for (const auto& [label, run] : {std::pair{"at the acoustic step", same_run.get()},
                                   std::pair{"at half of it", half_run.get()}, std::pair{"without Du/Dt", without.get()}}) {
    std::printf("  %s: D_agg %.3g relative, velocities %.3g of the fastest apart\n", label, largest_d_agg_gap(*run),
                largest_gap(final_velocities(*run)) / particle_speed);
  }
  // The same trace as a table: the same numbers in the same operations but
  // for the time differences (t_k+1 - t_k against the acoustic dt), so the
  // DEM agrees to the regression tolerance.
  EXPECT_LE(largest_d_agg_gap(*same_run), 1e-9);
  EXPECT_LE(largest_gap(final_velocities(*same_run)), 1e-9 * particle_speed);
  // Resampled at half the step: the same piecewise-linear U and piecewise-
  // constant dU/dt, its midpoints rounded once. Here a collapse under the
  // cluster (|U| up to ~330 m/s) breaks it into single particles (D_agg
  // from 3.2 to ~25.6), and a breakup amplifies a rounding-level change of
  // when a contact lets go: seen 4e-8 relative in D_agg, 2e-6 of the
  // fastest particle's speed. Tolerances 1e-6 and 2e-5: far below what
  // dropping Du/Dt changes (0.7 and 0.8 of the same scales).
  EXPECT_EQ(half_run->values("cluster_0001/subclusters"), a.values("cluster_0001/subclusters"));
  EXPECT_LE(largest_d_agg_gap(*half_run), 1e-6);
  EXPECT_LE(largest_gap(final_velocities(*half_run)), 2e-5 * particle_speed);
  // The check can fail: without the bubble's acceleration (Du/Dt = 0) the
  // pressure-gradient force is gone and the outcome moves far more.
  EXPECT_GT(largest_d_agg_gap(*without), 0.1);
}

TEST(CoupledScene, APrescribedPulseAndTheAcousticStageAreRefusedTogether) {
  Scene s = small_coupled_scene();
  s.pulse.signal = Pulse::Signal::kConstant;
  s.pulse.constant_velocity_m_s = 10;
  const auto problems = prepare_scene(s);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].field, "pulse");
  Scene no_bubbles = small_coupled_scene();
  no_bubbles.bubbles.number_density_per_m3 = 0;
  const auto missing = prepare_scene(no_bubbles);
  ASSERT_EQ(missing.size(), 1u);
  EXPECT_EQ(missing[0].field, "effects.bubbles");
}

}  // namespace
}  // namespace sonodem
