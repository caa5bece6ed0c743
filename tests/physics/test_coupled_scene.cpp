// The coupled scene (sound -> bubbles -> clusters) and the rule that only
// the effects a scene asks for are built.
#include <gtest/gtest.h>

#include <algorithm>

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
