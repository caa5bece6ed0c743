// The paper's qualitative findings (Manoylov et al. 2017, docs/physics.md
// section 6), reproduced by the coupled model on a reduced version of the
// `paper` example: the same physics (Rayleigh-Plesset bubbles in every
// cell, the Table III fluid forces, the clusters released at 0.12 ms, the
// DEM at 0.1 T_R) at five of the 54 cluster positions (on the axis 4 and
// 6 cm under the tip: clusters 28 and 46; cluster 23's place; 4 cm out in
// the first and the last row: clusters 9 and 54), for the first 30 us after
// the release, on a 2 mm acoustic grid, for gamma = 0.2 and 2.0 J/m2 and,
// at gamma = 0.2, with drag alone. Every run is computed in full.
//
// The findings are those that the accuracy study's outcome_grid knob
// (README "What accuracy costs") finds on the full scene at every grid it
// measured (2, 1 and 0.5 mm), so they are the model's and not one grid's:
//  1. clusters with gamma = 0.2 break no later than those with gamma = 2.0
//     at every position (never broken counts as infinitely late), and
//     strictly earlier somewhere; at gamma = 0.2 every cluster breaks;
//  2. at gamma = 2.0 breakup belongs to the sonotrode's axis: the clusters
//     on it break, those 4 cm out in the first and last rows hold, and the
//     largest D_agg of either gamma is on the axis;
//  3. the fluid's acceleration, not its velocity, breaks clusters: with
//     drag alone (the paper's Eq. [1]: breaking by drag needs 100 m/s and
//     more) the clusters away from the axis hold at gamma = 0.2, where the
//     Table III forces (the pressure-gradient force among them) break them
//     under swings of dR/dt below 100 m/s;
//  4. every cluster that breaks saw a larger valley-to-peak swing of dR/dt
//     peaking after the release than every cluster that held (same gamma).
// What does NOT survive the grid, and so is not tested: how many clusters
// break at gamma = 2.0 (40, 21, 12 at 2, 1, 0.5 mm, each set inside the
// coarser one), whether cluster 23 breaks at gamma = 2.0, and which axis
// cluster ends with the largest D_agg.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "analysis/peak_valley.hpp"
#include "run/simulation.hpp"
#include "plan/validation.hpp"
#include "support/memory_sink.hpp"

namespace sonodem {
namespace {

constexpr double kNever = std::numeric_limits<double>::infinity();

constexpr double kRelease = 1.2e-4;  // the `paper` example's release

// The `paper` example's physics at five positions; `forces` replaces its
// Table III list (for the drag-only comparison).
Scene reduced_paper_scene(double gamma, std::vector<std::string> forces = {"drag", "buoyancy", "pressure_gradient",
                                                                           "saffman", "magnus"}) {
  Scene s;
  s.end_time_s = kRelease + 3e-5;
  s.sonotrode.amplitude_m = 5e-6;  // the paper's drive
  s.bubbles.equilibrium_radius_m = 1e-5;
  s.bubbles.number_density_per_m3 = 1e9;
  s.effects.acoustic = "linear";
  s.effects.bubbles = "rayleigh_plesset";
  s.effects.dem = "on";
  s.effects.normal_contact = "jkr";
  s.effects.tangential_contact = "thornton_yin";
  s.effects.fluid_forces = std::move(forces);
  s.particles.surface_energy_j_m2 = gamma;
  s.particles.release_time_s = kRelease;
  s.clusters.present = true;
  s.clusters.particle_count = 55;
  // Clusters 28, 46 (on the axis), 23, 9 and 54 of the paper's grid.
  s.clusters.centres_m = {{0.0, -0.06, 0}, {0.0, -0.08, 0}, {0.02, -0.05, 0}, {0.04, -0.03, 0}, {0.04, -0.08, 0}};
  s.numerics.acoustic.grid_spacing_m = 2e-3;
  s.numerics.dem.time_step_fraction = 0.1;  // the paper example's step
  return s;
}

struct ClusterOutcome {
  double breakup_time_s = kNever;  // first sample with more sub-clusters than at t = 0
  double final_d_agg = 0;
  double largest_swing_m_s = 0;    // largest valley-to-peak swing of dR/dt peaking after the release
};

std::vector<ClusterOutcome> run_reduced_paper(Scene s) {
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
    // What the cluster met: every swing whose peak comes after the release.
    // A swing in progress at the release counts whole (its valley may lie
    // before): a cluster broken within a microsecond of its release was
    // broken by that swing, and a trace cut at the release would record
    // only its tail (cluster 28 here: 2.5 of a 56 m/s swing, or 31 of 99
    // in a build whose powers round differently; which collapse is under
    // way at the release is round-off-sensitive at the tip).
    const auto& t = sink.times(group + "/wall_velocity");
    const auto& v = sink.values(group + "/wall_velocity");
    for (const auto& row : analysis::valley_peak_table(t, v, 1e-3)) {
      if (row.peak_time_s >= kRelease) o.largest_swing_m_s = std::max(o.largest_swing_m_s, row.swing());
    }
    out.push_back(std::move(o));
  }
  return out;
}

class PaperFindings : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    weak_ = new std::vector<ClusterOutcome>(run_reduced_paper(reduced_paper_scene(0.2)));
    strong_ = new std::vector<ClusterOutcome>(run_reduced_paper(reduced_paper_scene(2.0)));
    drag_only_ = new std::vector<ClusterOutcome>(run_reduced_paper(reduced_paper_scene(0.2, {"drag"})));
  }
  static void TearDownTestSuite() {
    delete weak_;
    delete strong_;
    delete drag_only_;
  }
  static bool broken(const ClusterOutcome& o) { return o.breakup_time_s < kNever; }
  static std::vector<ClusterOutcome>* weak_;
  static std::vector<ClusterOutcome>* strong_;
  static std::vector<ClusterOutcome>* drag_only_;
};
std::vector<ClusterOutcome>* PaperFindings::weak_ = nullptr;
std::vector<ClusterOutcome>* PaperFindings::strong_ = nullptr;
std::vector<ClusterOutcome>* PaperFindings::drag_only_ = nullptr;

TEST_F(PaperFindings, AtLowGammaEveryClusterBreaksAtHighGammaSomeHold) {
  for (std::size_t c = 0; c < weak_->size(); ++c) EXPECT_TRUE(broken((*weak_)[c])) << "position " << c + 1;
  const auto n = std::count_if(strong_->begin(), strong_->end(), broken);
  EXPECT_GE(n, 1);
  EXPECT_LT(n, static_cast<long>(strong_->size()));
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
      if (broken(o)) {
        broken_swing = std::min(broken_swing, o.largest_swing_m_s);
      } else {
        intact_swing = std::max(intact_swing, o.largest_swing_m_s);
      }
    }
    EXPECT_GT(broken_swing, intact_swing);
  }
}

TEST_F(PaperFindings, AtHighGammaBreakupBelongsToTheAxis) {
  EXPECT_TRUE(broken((*strong_)[0])) << "cluster 28, on the axis";
  EXPECT_TRUE(broken((*strong_)[1])) << "cluster 46, on the axis";
  EXPECT_FALSE(broken((*strong_)[3])) << "cluster 9, 4 cm out in the first row";
  EXPECT_FALSE(broken((*strong_)[4])) << "cluster 54, 4 cm out in the last row";
  for (const auto* run : {weak_, strong_}) {
    const double axis = std::max((*run)[0].final_d_agg, (*run)[1].final_d_agg);
    for (std::size_t c = 2; c < run->size(); ++c) EXPECT_GT(axis, (*run)[c].final_d_agg) << "position " << c + 1;
  }
}

TEST_F(PaperFindings, TheFluidsAccelerationNotDragBreaksTheClustersAwayFromTheAxis) {
  for (std::size_t c : {2u, 3u, 4u}) {
    EXPECT_FALSE(broken((*drag_only_)[c])) << "position " << c + 1 << " with drag alone";
    EXPECT_TRUE(broken((*weak_)[c])) << "position " << c + 1 << " with the Table III forces";
    EXPECT_LT((*weak_)[c].largest_swing_m_s, 100.0) << "position " << c + 1 << ": below what drag would need";
  }
}

}  // namespace
}  // namespace sonodem
