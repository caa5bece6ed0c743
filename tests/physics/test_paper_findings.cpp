// The paper's qualitative findings (Manoylov et al. 2017, docs/physics.md
// section 6), reproduced by the coupled model on a reduced version of its
// scene: five of the 54 cluster positions (under the tip; 2 cm out in the
// first row; on the axis and at cluster 23's place in the third row; the
// far corner of the grid), 40 us of processing, a 2 mm acoustic grid, for
// gamma = 0.2 and 2.0 J/m2. The second gamma reuses nothing: both runs are
// computed in full, so each finding is tested against two independent runs.
//
// The findings:
//  1. clusters with gamma = 0.2 break no later than those with gamma = 2.0
//     at every position (never broken counts as infinitely late);
//  2. breakup follows the large valley-to-peak swings of dR/dt: every
//     cluster that breaks saw a larger swing than every cluster that held
//     (same gamma), and none breaks before the first such swing has begun
//     (the swing, not the peak alone: a cluster may break before |dR/dt|
//     gets past the largest value an intact cluster saw);
//  3. breakup is strongest under the sonotrode: the cluster under the tip
//     ends with the largest D_agg.
// Each is a comparison between outcomes the model computes, so any of them
// can fail; the run also checks that the scene is not trivial (some
// clusters break and some hold, for each gamma).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "analysis/peak_valley.hpp"
#include "run/simulation.hpp"
#include "plan/validation.hpp"
#include "support/memory_sink.hpp"

namespace sonodem {
namespace {

constexpr double kNever = std::numeric_limits<double>::infinity();

Scene reduced_paper_scene(double gamma) {
  Scene s;
  s.end_time_s = 4e-5;
  s.sonotrode.amplitude_m = 5e-6;  // the paper's drive
  s.bubbles.equilibrium_radius_m = 1e-5;
  s.bubbles.number_density_per_m3 = 1e9;
  s.effects.acoustic = "linear";
  s.effects.bubbles = "rayleigh_plesset";
  s.effects.dem = "on";
  s.effects.normal_contact = "jkr";
  s.effects.fluid_forces = {"drag"};
  s.particles.surface_energy_j_m2 = gamma;
  s.clusters.present = true;
  s.clusters.particle_count = 55;
  s.clusters.centres_m = {{0.0, -0.03, 0}, {0.02, -0.03, 0}, {0.0, -0.05, 0}, {0.02, -0.05, 0}, {0.04, -0.08, 0}};
  s.numerics.acoustic.grid_spacing_m = 2e-3;
  s.numerics.dem.time_step_fraction = 0.4;  // the paper example's step (see the accuracy study)
  return s;
}

struct ClusterOutcome {
  double breakup_time_s = kNever;  // first sample with more sub-clusters than at t = 0
  double final_d_agg = 0;
  double largest_swing_m_s = 0;    // largest valley-to-peak swing of dR/dt
  std::vector<double> trace_time_s, trace_value_m_s;
};

std::vector<ClusterOutcome> run_reduced_paper(double gamma) {
  Scene s = reduced_paper_scene(gamma);
  if (!prepare_scene(s).empty()) throw std::runtime_error("invalid scene");
  test_support::MemorySink sink;
  RunControl control;
  control.threads = 2;
  run_simulation(s, sink, control);
  std::vector<ClusterOutcome> out;
  for (std::size_t c = 1; c <= s.clusters.centres_m.size(); ++c) {
    const std::string group = "cluster_000" + std::to_string(c);
    ClusterOutcome o;
    const auto& pieces = sink.values(group + "/subclusters");
    const auto& pieces_t = sink.times(group + "/subclusters");
    for (std::size_t k = 0; k < pieces.size(); ++k) {
      if (pieces[k] > pieces.front()) {
        o.breakup_time_s = pieces_t[k];
        break;
      }
    }
    o.final_d_agg = sink.values(group + "/d_agg").back();
    o.trace_time_s = sink.times(group + "/wall_velocity");
    o.trace_value_m_s = sink.values(group + "/wall_velocity");
    for (const auto& row : analysis::valley_peak_table(o.trace_time_s, o.trace_value_m_s, 1e-3))
      o.largest_swing_m_s = std::max(o.largest_swing_m_s, row.swing());
    out.push_back(std::move(o));
  }
  return out;
}

class PaperFindings : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    weak_ = new std::vector<ClusterOutcome>(run_reduced_paper(0.2));
    strong_ = new std::vector<ClusterOutcome>(run_reduced_paper(2.0));
  }
  static void TearDownTestSuite() {
    delete weak_;
    delete strong_;
  }
  static std::vector<ClusterOutcome>* weak_;
  static std::vector<ClusterOutcome>* strong_;
};
std::vector<ClusterOutcome>* PaperFindings::weak_ = nullptr;
std::vector<ClusterOutcome>* PaperFindings::strong_ = nullptr;

TEST_F(PaperFindings, TheReducedSceneHasClustersThatBreakAndClustersThatHold) {
  for (const auto* run : {weak_, strong_}) {
    const auto broken = std::count_if(run->begin(), run->end(), [](const auto& o) { return o.breakup_time_s < kNever; });
    EXPECT_GE(broken, 1);
    EXPECT_LT(broken, static_cast<long>(run->size()));
  }
}

TEST_F(PaperFindings, LowGammaBreaksNoLaterThanHighGammaAtEveryPosition) {
  ASSERT_EQ(weak_->size(), strong_->size());
  for (std::size_t c = 0; c < weak_->size(); ++c) {
    EXPECT_LE((*weak_)[c].breakup_time_s, (*strong_)[c].breakup_time_s) << "cluster " << c + 1;
  }
  // And adhesion matters somewhere: at some position gamma = 0.2 breaks
  // strictly earlier (or alone).
  bool earlier_somewhere = false;
  for (std::size_t c = 0; c < weak_->size(); ++c)
    earlier_somewhere |= (*weak_)[c].breakup_time_s < (*strong_)[c].breakup_time_s;
  EXPECT_TRUE(earlier_somewhere);
}

TEST_F(PaperFindings, BreakupFollowsTheLargeSwingsOfDrDt) {
  for (const auto* run : {weak_, strong_}) {
    double intact_swing = 0, broken_swing = kNever;
    for (const auto& o : *run) {
      if (o.breakup_time_s < kNever) {
        broken_swing = std::min(broken_swing, o.largest_swing_m_s);
      } else {
        intact_swing = std::max(intact_swing, o.largest_swing_m_s);
      }
    }
    EXPECT_GT(broken_swing, intact_swing);
    // In time: a cluster breaks during or after the first swing larger than
    // any intact cluster saw (the swing has begun: its valley is past), not
    // before it. The sampled trace places the valley within one sample.
    for (std::size_t c = 0; c < run->size(); ++c) {
      const auto& o = (*run)[c];
      if (!(o.breakup_time_s < kNever)) continue;
      double valley = kNever;
      for (const auto& row : analysis::valley_peak_table(o.trace_time_s, o.trace_value_m_s, 1e-3)) {
        if (row.swing() > intact_swing) {
          valley = row.valley_time_s;
          break;
        }
      }
      const double sample = o.trace_time_s.size() > 1 ? o.trace_time_s[1] - o.trace_time_s[0] : 0.0;
      EXPECT_LE(valley - sample, o.breakup_time_s) << "cluster " << c + 1;
    }
  }
}

TEST_F(PaperFindings, BreakupIsStrongestUnderTheSonotrode) {
  for (const auto* run : {weak_, strong_}) {
    for (std::size_t c = 1; c < run->size(); ++c) {
      EXPECT_GT(run->front().final_d_agg, (*run)[c].final_d_agg) << "cluster " << c + 1;
    }
  }
}

}  // namespace
}  // namespace sonodem
