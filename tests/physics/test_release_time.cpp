// particles.release_time_s: the DEM starts at the release, under the pulse
// of that moment on. A cluster released at t0 into a pulse U(t) that is
// the pulse of a cluster released at 0, delayed by t0, must live the same
// life t0 later (the DEM sees only its own clock and U at it). Small
// differences come from the clock itself: time accumulates dt by dt from
// a different start, so the pulse is looked up at times that differ in the
// last bits.
#include <gtest/gtest.h>

#include <cmath>

#include "plan/cost_estimate.hpp"
#include "plan/validation.hpp"
#include "run/simulation.hpp"
#include "support/memory_sink.hpp"

namespace sonodem {
namespace {

// One paper cluster under a pulse that rises from 0 to 60 m/s in 0.2 us
// after `delay_s` and holds (enough to break it at gamma 0.2).
Scene delayed_pulse_scene(double delay_s, double release_s, double end_s) {
  Scene s;
  s.end_time_s = end_s;
  s.effects.bubbles = "off";
  s.effects.dem = "on";
  s.effects.normal_contact = "jkr";
  s.effects.tangential_contact = "thornton_yin";
  s.effects.fluid_forces = {"drag", "pressure_gradient"};
  s.particles.surface_energy_j_m2 = 0.2;
  s.particles.release_time_s = release_s;
  s.clusters.present = true;
  s.pulse.signal = Pulse::Signal::kTable;
  s.pulse.table_time_s = {0.0, delay_s, delay_s + 0.2e-6, end_s};
  s.pulse.table_velocity_m_s = {0.0, 0.0, 60.0, 60.0};
  if (delay_s == 0) {
    s.pulse.table_time_s.erase(s.pulse.table_time_s.begin());
    s.pulse.table_velocity_m_s.erase(s.pulse.table_velocity_m_s.begin());
  }
  s.pulse.bubble_radius_m = 10e-6;
  s.outputs.dem_sample_interval_s = 0.05e-6;
  return s;
}

TEST(ReleaseTime, AClusterReleasedLaterLivesTheSameLifeUnderTheSameDelayedPulse) {
  const double t0 = 3e-6, span = 1.5e-6;
  Scene now = delayed_pulse_scene(0.0, 0.0, span);
  Scene later = delayed_pulse_scene(t0, t0, t0 + span);
  ASSERT_TRUE(prepare_scene(now).empty());
  ASSERT_TRUE(prepare_scene(later).empty());
  test_support::MemorySink a, b;
  RunControl ca, cb;
  run_simulation(now, a, ca);
  run_simulation(later, b, cb);

  const auto& ta = a.times("cluster_0001/d_agg");
  const auto& da = a.values("cluster_0001/d_agg");
  const auto& tb = b.times("cluster_0001/d_agg");
  const auto& db = b.values("cluster_0001/d_agg");
  ASSERT_EQ(ta.size(), tb.size());
  ASSERT_GT(ta.size(), 20u);
  EXPECT_NEAR(tb.front(), t0, 1e-15) << "the first sample is at the release";
  for (std::size_t i = 0; i < ta.size(); ++i) {
    ASSERT_NEAR(tb[i] - t0, ta[i], 1e-12) << "sample " << i;
    // 1e-6 of D_agg: the clocks' last bits, nothing more.
    ASSERT_NEAR(db[i], da[i], 1e-6 * da[i]) << "t = " << ta[i];
  }
  EXPECT_GT(a.values("cluster_0001/subclusters").back(), 1) << "the pulse breaks the cluster (the test has teeth)";
  EXPECT_EQ(a.values("cluster_0001/subclusters").back(), b.values("cluster_0001/subclusters").back());
}

TEST(ReleaseTime, TheDemCostsOnlyTheTimeAfterTheRelease) {
  Scene whole = delayed_pulse_scene(1e-6, 0.0, 4e-6);
  Scene last_quarter = delayed_pulse_scene(1e-6, 3e-6, 4e-6);
  ASSERT_TRUE(prepare_scene(whole).empty());
  ASSERT_TRUE(prepare_scene(last_quarter).empty());
  const auto steps_whole = estimate_cost(whole, 1).dem_steps;
  const auto steps_quarter = estimate_cost(last_quarter, 1).dem_steps;
  EXPECT_NEAR(static_cast<double>(steps_quarter), 0.25 * static_cast<double>(steps_whole), 2.0);
  test_support::MemorySink sink;
  RunControl control;
  const RunReport report = run_simulation(last_quarter, sink, control);
  EXPECT_NEAR(report.summary.at("dem.steps"), static_cast<double>(steps_quarter), 2.0);
}

TEST(ReleaseTime, AReleaseAtOrAfterTheEndIsRefusedNamingTheField) {
  for (double release : {4e-6, 5e-6, -1e-9}) {
    Scene s = delayed_pulse_scene(1e-6, release, 4e-6);
    const FieldViolations problems = prepare_scene(s);
    ASSERT_EQ(problems.size(), 1u) << release;
    EXPECT_EQ(problems[0].field, "particles.release_time_s");
    EXPECT_EQ(problems[0].valid_range, "[0, 4e-06) (end_time_s)");
  }
}

}  // namespace
}  // namespace sonodem
