// Reading finished result files through a real server (issue 11, items 1
// and 3): concurrent ReadSeries of one file agree sample for sample with a
// serial read and with the known sample times, and so do scenes importing
// the same series as a job_trace; a damaged result file fails its own calls
// at once with a clear error naming no server path, while other jobs' reads
// and new jobs go on, before and after a restart, and SIGTERM still drains.
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <functional>
#include <thread>

#include "io/scene_codec.hpp"
#include "service/server_process.hpp"

namespace sonodem::test_support {
namespace {

using namespace std::chrono_literals;

// 12001 samples per series: three 4096-sample chunks in the file (the
// writer's chunk size), so a read that takes chunk 0 for a later chunk
// shows from sample 4096 on.
constexpr double kInterval = 1e-8;
constexpr double kEnd = 1.2e-4;
constexpr int kSamples = 12001;

v1::Scene many_samples_scene() {
  v1::Scene scene = single_bubble_scene(kEnd);
  scene.mutable_outputs()->set_sample_interval_s(kInterval);
  return scene;
}

std::string run_to_end(v1::SimulationService::Stub& stub, const v1::Scene& scene) {
  v1::SubmitJobRequest request;
  *request.mutable_scene() = scene;
  v1::SubmitJobResponse response;
  auto ctx = context_with_deadline();
  const grpc::Status status = stub.SubmitJob(ctx.get(), request, &response);
  EXPECT_TRUE(status.ok()) << status.error_message();
  const std::string id = response.job().id();
  const v1::Job job = wait_for_job(stub, id, [](const v1::Job& j) { return is_terminal(j.state()); });
  EXPECT_EQ(job.state(), v1::SUCCEEDED) << job.error().message();
  return id;
}

grpc::Status read_series(v1::SimulationService::Stub& stub, const std::string& id, const std::string& name,
                         v1::Series* out, std::chrono::seconds deadline = 30s) {
  v1::ReadSeriesRequest read;
  read.set_job_id(id);
  read.set_name(name);
  auto ctx = context_with_deadline(deadline);
  return stub.ReadSeries(ctx.get(), read, out);
}

grpc::Status list_results(v1::SimulationService::Stub& stub, const std::string& id,
                          std::chrono::seconds deadline) {
  v1::ListResultsRequest request;
  request.set_job_id(id);
  v1::ListResultsResponse response;
  auto ctx = context_with_deadline(deadline);
  return stub.ListResults(ctx.get(), request, &response);
}

bool same_samples(const v1::Series& a, const v1::Series& b) {
  return std::equal(a.time_s().begin(), a.time_s().end(), b.time_s().begin(), b.time_s().end()) &&
         std::equal(a.value().begin(), a.value().end(), b.value().begin(), b.value().end());
}

// The first sample whose time is not the one the stage samples at (k times
// the interval, the last one exactly at the end), or -1.
int first_wrong_time(const v1::Series& s) {
  for (int k = 0; k < s.time_s_size(); ++k) {
    const double expected = k + 1 == kSamples ? kEnd : static_cast<double>(k) * kInterval;
    if (s.time_s(k) != expected) return k;
  }
  return -1;
}

// Runs `call` on `threads` threads, `rounds` times each, all released at
// once; returns how many calls returned false.
int count_failures(int threads, int rounds, const std::function<bool()>& call) {
  std::atomic<int> failures{0};
  std::atomic<int> waiting{threads};
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&] {
      waiting.fetch_sub(1);
      while (waiting.load() > 0) std::this_thread::yield();
      for (int r = 0; r < rounds; ++r)
        if (!call()) failures.fetch_add(1);
    });
  }
  for (auto& t : pool) t.join();
  return failures.load();
}

TEST(ResultReads, ConcurrentReadSeriesOfOneFinishedFileAgreeSampleForSample) {
  ServerProcess server;
  auto stub = server.stub();
  const std::string id = run_to_end(*stub, many_samples_scene());

  v1::Series serial;
  const grpc::Status status = read_series(*stub, id, "bubble/radius", &serial);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(serial.time_s_size(), kSamples);
  ASSERT_EQ(serial.value_size(), kSamples);
  EXPECT_EQ(serial.total_samples(), static_cast<std::uint64_t>(kSamples));
  EXPECT_EQ(first_wrong_time(serial), -1);
  EXPECT_EQ(serial.value(0), 10e-6);  // starts at R0
  // The radius oscillates: samples of different chunks are not one chunk's
  // values repeated.
  EXPECT_NE(serial.value(4096), serial.value(0));
  EXPECT_NE(serial.value(8192), serial.value(4096));

  for (const int threads : {8, 32}) {
    const int failures = count_failures(threads, 320 / threads, [&] {
      v1::Series got;
      const grpc::Status s = read_series(*stub, id, "bubble/radius", &got);
      return s.ok() && same_samples(got, serial) && first_wrong_time(got) == -1;
    });
    EXPECT_EQ(failures, 0) << "of " << (320 / threads) * threads << " reads on " << threads << " threads";
  }
}

// A DEM-only scene driven by the single-bubble job's wall velocity: the
// job_trace is read from the other job's result file at validation.
v1::Scene importing_scene(const std::string& job_id) {
  return io::parse_scene_json(R"({
  "end_time_s": 1e-5,
  "bubbles": { "equilibrium_radius_m": 1e-5 },
  "effects": { "bubbles": "off", "dem": "on", "normal_contact": "jkr", "fluid_forces": ["drag"] },
  "clusters": { "particle_count": 13, "centres_m": [ { "x": 0, "y": -0.03, "z": 0 } ] },
  "pulse": { "job_trace": { "job_id": ")" + job_id + R"(", "series": "bubble/wall_velocity" } }
})");
}

grpc::Status validate(v1::SimulationService::Stub& stub, const v1::Scene& scene, v1::SubmitJobResponse* out,
                      std::chrono::seconds deadline = 30s) {
  v1::SubmitJobRequest request;
  *request.mutable_scene() = scene;
  request.set_validate_only(true);
  auto ctx = context_with_deadline(deadline);
  return stub.SubmitJob(ctx.get(), request, out);
}

TEST(ResultReads, ConcurrentJobTraceImportsReadTheWholeSeries) {
  ServerProcess server;
  auto stub = server.stub();
  const std::string id = run_to_end(*stub, many_samples_scene());
  v1::Series velocity;
  ASSERT_TRUE(read_series(*stub, id, "bubble/wall_velocity", &velocity).ok());
  ASSERT_EQ(velocity.time_s_size(), kSamples);
  EXPECT_EQ(first_wrong_time(velocity), -1);

  const v1::Scene scene = importing_scene(id);
  const int failures = count_failures(8, 10, [&] {
    v1::SubmitJobResponse response;
    const grpc::Status s = validate(*stub, scene, &response);
    if (!s.ok()) {
      ADD_FAILURE() << s.error_message();
      return false;
    }
    const auto& table = response.validated_scene().pulse().table();
    return std::equal(table.time_s().begin(), table.time_s().end(), velocity.time_s().begin(),
                      velocity.time_s().end()) &&
           std::equal(table.velocity_m_s().begin(), table.velocity_m_s().end(), velocity.value().begin(),
                      velocity.value().end());
  });
  EXPECT_EQ(failures, 0) << "of 80 imports on 8 threads";
}

// ---- damaged files -------------------------------------------------------

std::string file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Inverts `count` bytes at each offset, in place.
void flip_bytes(const std::filesystem::path& path, const std::vector<std::size_t>& offsets, std::size_t count) {
  std::string bytes = file_bytes(path);
  ASSERT_FALSE(bytes.empty()) << path;
  for (const std::size_t at : offsets) {
    ASSERT_LE(at + count, bytes.size()) << path;
    for (std::size_t i = at; i < at + count; ++i) bytes[i] = static_cast<char>(~bytes[i]);
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
  ASSERT_TRUE(out.good()) << path;
}

// Just after every signature of the checksummed metadata the writer's file
// format (1.10, SWMR) holds: object headers, the chunk indexes (extensible
// arrays) and the global heap of the strings.
std::vector<std::size_t> metadata_offsets(const std::filesystem::path& path) {
  const std::string bytes = file_bytes(path);
  std::vector<std::size_t> offsets;
  for (const char* signature : {"OHDR", "EAHD", "EAIB", "EADB", "FRHP", "FHDB", "BTHD"}) {
    for (std::size_t at = bytes.find(signature); at != std::string::npos; at = bytes.find(signature, at + 1))
      if (at + 12 <= bytes.size()) offsets.push_back(at + 6);
  }
  return offsets;
}

struct Damaged {
  std::string job;
  const char* how;
  bool must_fail;  // damaged metadata must fail; raw sample bytes have no checksum
};

// What must hold while the damaged files are there: their calls end at
// once (well inside the deadline) with a clear error naming no server
// path; the intact job's reads, running alongside, stay exact; and a new
// job still runs to the end.
void expect_damage_contained(ServerProcess& server, const std::vector<Damaged>& damaged,
                             const std::string& intact, const v1::Series& intact_radius) {
  auto stub = server.stub();
  const std::string data_dir = server.data_dir().string();
  std::atomic<bool> stop{false};
  std::atomic<int> intact_failures{0};
  std::atomic<int> intact_reads{0};
  std::thread intact_reader([&] {
    auto own = server.stub();
    while (!stop.load()) {
      v1::Series got;
      const grpc::Status s = read_series(*own, intact, "bubble/radius", &got);
      if (!s.ok() || !same_samples(got, intact_radius)) intact_failures.fetch_add(1);
      intact_reads.fetch_add(1);
    }
  });

  for (const Damaged& d : damaged) {
    for (int round = 0; round < 3; ++round) {
      v1::Series got;
      const auto started = std::chrono::steady_clock::now();
      const grpc::Status read = read_series(*stub, d.job, "bubble/radius", &got, 10s);
      const grpc::Status list = list_results(*stub, d.job, 10s);
      v1::SubmitJobResponse imported;
      const grpc::Status import = validate(*stub, importing_scene(d.job), &imported, 10s);
      const auto took = std::chrono::steady_clock::now() - started;
      // The three calls return promptly (they took 40 s and more when
      // HDF5 retried the damaged metadata; 10 s leaves room for a loaded
      // machine).
      EXPECT_LT(took, 10s) << d.how;
      for (const grpc::Status* s : {&read, &list, &import}) {
        EXPECT_NE(s->error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << d.how << ": " << s->error_message();
        if (d.must_fail) EXPECT_FALSE(s->ok()) << d.how;
        if (s->ok()) continue;
        EXPECT_EQ(s->error_message().find(data_dir), std::string::npos) << d.how << ": " << s->error_message();
        EXPECT_EQ(s->error_details().find(data_dir), std::string::npos) << d.how;
      }
      if (d.must_fail) {
        EXPECT_EQ(read.error_code(), grpc::StatusCode::DATA_LOSS) << d.how << ": " << read.error_message();
        // It names the file (by its name in the data directory) and says what is wrong.
        EXPECT_NE(read.error_message().find(d.job + ".h5"), std::string::npos) << read.error_message();
        EXPECT_NE(read.error_message().find("damaged"), std::string::npos) << read.error_message();
        EXPECT_EQ(import.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << import.error_message();
      }
    }
  }

  const std::string fresh = run_to_end(*stub, single_bubble_scene());
  EXPECT_FALSE(fresh.empty());
  while (intact_reads.load() < 5) std::this_thread::sleep_for(10ms);
  stop.store(true);
  intact_reader.join();
  EXPECT_EQ(intact_failures.load(), 0) << "of " << intact_reads.load() << " reads of the intact job";
}

TEST(ResultReads, DamagedResultFileFailsItsOwnCallsAndNothingElse) {
  auto server = std::make_unique<ServerProcess>(std::vector<std::string>{"--workers", "2"});
  server->keep_data_dir();
  const auto data_dir = server->data_dir();
  auto stub = server->stub();
  const std::string intact = run_to_end(*stub, many_samples_scene());
  std::vector<Damaged> damaged = {{"", "superblock", true}, {"", "metadata", true}, {"", "middle", false}};
  for (auto& d : damaged) d.job = run_to_end(*stub, many_samples_scene());
  v1::Series intact_radius;
  ASSERT_TRUE(read_series(*stub, intact, "bubble/radius", &intact_radius).ok());
  ASSERT_EQ(intact_radius.time_s_size(), kSamples);

  const auto file_of = [&](const Damaged& d) { return data_dir / (d.job + ".h5"); };
  // Superblock v3: 8 signature bytes, then versions, flags and addresses
  // covered by its checksum.
  flip_bytes(file_of(damaged[0]), {12}, 16);
  const auto metadata = metadata_offsets(file_of(damaged[1]));
  ASSERT_GT(metadata.size(), 10u);  // every dataset's header and index
  flip_bytes(file_of(damaged[1]), metadata, 2);
  flip_bytes(file_of(damaged[2]), {std::filesystem::file_size(file_of(damaged[2])) / 2}, 64);

  expect_damage_contained(*server, damaged, intact, intact_radius);

  // SIGTERM while damaged reads are in flight still drains promptly.
  std::atomic<bool> stop{false};
  std::thread hammer([&] {
    auto own = server->stub();
    while (!stop.load()) {
      v1::Series ignored;
      read_series(*own, damaged[1].job, "bubble/radius", &ignored, 5s);
    }
  });
  std::this_thread::sleep_for(200ms);
  const auto asked = std::chrono::steady_clock::now();
  EXPECT_EQ(server->stop(SIGTERM), 0);
  EXPECT_LT(std::chrono::steady_clock::now() - asked, 10s);
  stop.store(true);
  hammer.join();

  // The files are still damaged after a restart: the same holds.
  server = std::make_unique<ServerProcess>(data_dir, std::vector<std::string>{"--workers", "2"});
  expect_damage_contained(*server, damaged, intact, intact_radius);
  const auto asked_again = std::chrono::steady_clock::now();
  EXPECT_EQ(server->stop(SIGTERM), 0);
  EXPECT_LT(std::chrono::steady_clock::now() - asked_again, 10s);
  server.reset();
  std::filesystem::remove_all(data_dir);
}

}  // namespace
}  // namespace sonodem::test_support
