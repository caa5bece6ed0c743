// The paper's scene end to end through the server, as a user drives it:
// `sonodem scene example paper`, shortened to a few microseconds so the
// test stays quick, submitted and watched, its results fetched and plotted;
// then the same scene with gamma = 2.0, which reuses the acoustic stage
// the first job stored on the server.
#include <gtest/gtest.h>

#include <unistd.h>

#include <fmt/format.h>

#include <filesystem>
#include <fstream>

#include "io/hdf5_result_reader.hpp"
#include "io/scene_codec.hpp"
#include "service/server_process.hpp"
#include "support/temp_dir.hpp"

namespace sonodem::test_support {
namespace {

const std::string kCli = SONODEM_CLI_BIN;

using test_support::is_png;

// Each test's own temporary directory.
struct TempDir : test_support::TempDir {
  TempDir() : test_support::TempDir("sonodem-paper") {}
};

// The example as the CLI prints it, with a short end time, the clusters
// released at 0 and snapshots in that window; everything else (54 clusters, the crucible, the numerics)
// is the paper's.
void write_short_paper(const TempDir& dir, const std::string& name, double gamma) {
  ASSERT_EQ(run_command(kCli + " scene example paper > " + dir / "example.json"), 0);
  std::ifstream in(dir / "example.json");
  const std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  v1::Scene scene = io::parse_scene_json(json);
  scene.set_end_time_s(1e-6);
  scene.mutable_particles()->set_release_time_s(0);  // the clusters from the start of this short window
  scene.mutable_outputs()->clear_snapshot_times_s();
  scene.mutable_outputs()->add_snapshot_times_s(5e-7);
  scene.mutable_outputs()->clear_field_snapshot_times_s();
  scene.mutable_outputs()->add_field_snapshot_times_s(5e-7);
  scene.mutable_particles()->set_surface_energy_j_m2(gamma);
  std::ofstream(dir / name) << io::scene_to_json(scene);
}

TEST(PaperEndToEnd, SubmitWatchFetchPlotAndReuseTheAcousticsForAnotherGamma) {
  ServerProcess server({"--workers", "1"});
  TempDir dir;
  const std::string cli = "SONODEM_SERVER=" + server.address() + " " + kCli;
  write_short_paper(dir, "paper.json", 0.2);
  write_short_paper(dir, "paper-gamma2.json", 2.0);

  std::string out;
  ASSERT_EQ(run_command(cli + " submit " + dir / "paper.json" + " --watch 2>&1", &out), 0) << out;
  EXPECT_NE(out.find("SUCCEEDED"), std::string::npos) << out;
  const std::string first = "job-000001";
  ASSERT_EQ(run_command(cli + " status " + first + " -o json", &out), 0);
  EXPECT_NE(out.find("pulse=acoustic_trace"), std::string::npos) << out;
  EXPECT_NE(out.find("bubble_field=rayleigh_plesset"), std::string::npos) << out;

  ASSERT_EQ(run_command(cli + " download " + first + " -o " + dir / "paper.h5" + " 2>/dev/null"), 0);
  {
    io::Hdf5ResultReader reader(dir / "paper.h5");
    EXPECT_EQ(reader.run_info().at("status"), "succeeded");
    // Every one of the 54 clusters has its D_agg curve and its dR/dt trace;
    // cluster 23 (x = 2 cm, y = -5 cm) has the valley/peak table.
    for (int c = 1; c <= 54; ++c) {
      const std::string group = fmt::format("cluster_{:04d}", c);
      EXPECT_GT(reader.read_series(group + "/d_agg").value.size(), 10u) << group;
      EXPECT_GE(reader.read_series(group + "/wall_velocity").value.size(), 2u) << group;  // 40 a period
    }
    EXPECT_NO_THROW(reader.read_series("cluster_0023/dr_dt_swing"));
  }
  ASSERT_EQ(run_command(cli + " plot " + first + " -o " + dir / "paper.png" + " 2>/dev/null"), 0);
  EXPECT_TRUE(is_png(dir / "paper.png"));
  EXPECT_TRUE(is_png(dir / "paper_clusters.png"));
  EXPECT_TRUE(is_png(dir / "paper_pressure_map.png"));

  // gamma = 2.0: the acoustic part of the scene is the same, so the server
  // replays the stored stage; the DEM runs with the new gamma.
  ASSERT_EQ(run_command(cli + " -o json submit " + dir / "paper-gamma2.json" + " --wait", &out), 0) << out;
  EXPECT_NE(out.find("\"state\": \"SUCCEEDED\""), std::string::npos) << out;
  EXPECT_NE(out.find("\"acoustic.reused\": 1"), std::string::npos) << out;
  ASSERT_EQ(run_command(cli + " status " + first + " -o json", &out), 0);
  EXPECT_NE(out.find("\"acoustic.reused\": 0"), std::string::npos) << out;
  EXPECT_TRUE(std::filesystem::exists(server.data_dir() / "acoustic-cache"));

  // The main job's last step: the comparison with the paper reads both
  // files (gamma order checked) and prints the paper's Table VI beside the
  // trace and both cluster matrices. This 1 us window has no valley near
  // the paper's, so those cells say none.
  ASSERT_EQ(run_command(cli + " download job-000002 -o " + dir / "paper-gamma2.h5" + " 2>/dev/null"), 0);
  const std::string script = std::string(SONODEM_SOURCE_DIR) + "/bench/paper_comparison.py";
  ASSERT_EQ(run_command("/usr/bin/python3 " + script + " " + dir / "paper.h5" + " " + dir / "paper-gamma2.h5" + " 2>&1",
                        &out),
            0)
      << out;
  EXPECT_NE(out.find("| v8 | 0.235 | -17.40 | p8 | 0.237 | 1.33 | 18.73 | none"), std::string::npos) << out;
  EXPECT_NE(out.find("of 54 broken"), std::string::npos) << out;
  EXPECT_NE(run_command("/usr/bin/python3 " + script + " " + dir / "paper-gamma2.h5" + " " + dir / "paper.h5" + " 2>&1",
                        &out),
            0)
      << "the gammas swapped are refused: " << out;
}

}  // namespace
}  // namespace sonodem::test_support
