// The job API through a real sonodem-server process on loopback with the
// generated C++ client: the path every user and program takes.
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <set>
#include <thread>

#include "grpc/health/v1/health.grpc.pb.h"
#include "grpc/reflection/v1alpha/reflection.grpc.pb.h"
#include "io/example_scenes.hpp"
#include "io/hdf5_result_reader.hpp"
#include "io/scene_codec.hpp"
#include "service/server_process.hpp"

namespace sonodem::test_support {
namespace {

using namespace std::chrono_literals;

// Reads a WatchJob stream to its end.
std::vector<v1::JobEvent> watch_to_end(v1::SimulationService::Stub& stub, const std::string& id,
                                       grpc::Status* status_out = nullptr) {
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 120s);
  v1::WatchJobRequest request;
  request.set_job_id(id);
  auto reader = stub.WatchJob(&ctx, request);
  std::vector<v1::JobEvent> events;
  v1::JobEvent event;
  while (reader->Read(&event)) events.push_back(event);
  const auto status = reader->Finish();
  if (status_out) *status_out = status;
  return events;
}

TEST(JobService, SubmitWatchToTheEndAndReadResults) {
  ServerProcess server;
  auto stub = server.stub();
  const auto response = submit_job(*stub, single_bubble_scene());
  const std::string id = response.job().id();
  EXPECT_EQ(response.job().state(), v1::QUEUED);
  // The validated scene has every default explicit.
  EXPECT_TRUE(response.validated_scene().numerics().bubble().has_max_step_s());

  grpc::Status status;
  const auto events = watch_to_end(*stub, id, &status);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_GE(events.size(), 2u);
  // Revisions never go back; states move forward; the stream ends terminal.
  for (std::size_t i = 1; i < events.size(); ++i) {
    EXPECT_GE(events[i].job().revision(), events[i - 1].job().revision());
    EXPECT_GE(static_cast<int>(events[i].job().state()), static_cast<int>(events[i - 1].job().state()));
  }
  EXPECT_EQ(events.back().job().state(), v1::SUCCEEDED);

  const v1::Job job = get_job(*stub, id);
  EXPECT_EQ(job.attempts(), 1);
  EXPECT_EQ(job.progress().fraction(), 1.0);
  ASSERT_GT(job.summary().count("bubble.radius_max_m"), 0u);
  std::vector<std::string> effects(job.effects().begin(), job.effects().end());
  EXPECT_EQ(effects, (std::vector<std::string>{"bubbles=rayleigh_plesset", "drive=harmonic"}));

  v1::ListResultsRequest list_request;
  list_request.set_job_id(id);
  v1::ListResultsResponse listing;
  auto ctx = context_with_deadline();
  ASSERT_TRUE(stub->ListResults(ctx.get(), list_request, &listing).ok());
  std::set<std::string> series(listing.series().begin(), listing.series().end());
  for (const char* name : {"bubble/radius", "bubble/wall_velocity", "bubble/driving_pressure"}) {
    EXPECT_TRUE(series.count(name)) << name;
  }

  v1::ReadSeriesRequest read;
  read.set_job_id(id);
  read.set_name("bubble/radius");
  v1::Series radius;
  ctx = context_with_deadline();
  ASSERT_TRUE(stub->ReadSeries(ctx.get(), read, &radius).ok());
  ASSERT_GT(radius.value_size(), 10);
  EXPECT_EQ(radius.value_size(), radius.time_s_size());
  EXPECT_EQ(radius.unit(), "m");
  EXPECT_DOUBLE_EQ(radius.time_s(0), 0.0);
  EXPECT_DOUBLE_EQ(radius.value(0), 10e-6);  // starts at R0
  EXPECT_NEAR(radius.time_s(radius.time_s_size() - 1), 5.65e-5, 1e-15);
  double r_max = 0;
  for (double r : radius.value()) r_max = std::max(r_max, r);
  // The stored samples cannot exceed the integrator's own maximum, and come
  // close to it at 40 samples per shortest period.
  EXPECT_LE(r_max, job.summary().at("bubble.radius_max_m") * (1 + 1e-12));
  EXPECT_GT(r_max, job.summary().at("bubble.radius_max_m") * 0.99);

  // Download: the whole HDF5 file, byte for byte.
  grpc::ClientContext dctx;
  v1::DownloadResultsRequest dl;
  dl.set_job_id(id);
  dl.set_chunk_bytes(64 * 1024);
  auto reader = stub->DownloadResults(&dctx, dl);
  std::string bytes;
  v1::FileChunk chunk;
  int chunks = 0;
  while (reader->Read(&chunk)) {
    EXPECT_EQ(chunk.offset(), bytes.size());
    bytes += chunk.data();
    ++chunks;
  }
  ASSERT_TRUE(reader->Finish().ok());
  std::ifstream file(server.data_dir() / job.result_file(), std::ios::binary);
  const std::string on_disk((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  EXPECT_EQ(bytes, on_disk);
  EXPECT_GT(chunks, 1);
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x89HDF\r\n\x1a\n", 8));
}

TEST(JobService, InvalidSceneNamesEveryFieldAndServerStaysUp) {
  ServerProcess server;
  auto stub = server.stub();
  v1::Scene scene = single_bubble_scene();
  scene.mutable_melt()->set_density_kg_m3(-5);
  scene.mutable_bubbles()->set_polytropic_exponent(7);
  scene.mutable_effects()->set_bubbles("gilmore_typo");
  grpc::Status status;
  submit_job(*stub, scene, "", &status);
  ASSERT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  v1::ErrorDetails details;
  ASSERT_TRUE(details.ParseFromString(status.error_details()));
  std::map<std::string, v1::FieldViolation> by_field;
  for (const auto& v : details.field_violations()) by_field[v.field()] = v;
  ASSERT_TRUE(by_field.count("melt.density_kg_m3"));
  EXPECT_EQ(by_field["melt.density_kg_m3"].value(), "-5");
  EXPECT_EQ(by_field["melt.density_kg_m3"].valid_range(), "[1, 30000]");
  ASSERT_TRUE(by_field.count("bubbles.polytropic_exponent"));
  ASSERT_TRUE(by_field.count("effects.bubbles"));
  EXPECT_NE(by_field["effects.bubbles"].valid_range().find("keller_miksis"), std::string::npos);

  // Nothing was queued, and the server answers on.
  v1::ListJobsRequest list;
  v1::ListJobsResponse jobs;
  auto ctx = context_with_deadline();
  ASSERT_TRUE(stub->ListJobs(ctx.get(), list, &jobs).ok());
  EXPECT_EQ(jobs.jobs_size(), 0);

  auto health = grpc::health::v1::Health::NewStub(server.channel());
  grpc::health::v1::HealthCheckRequest hreq;
  grpc::health::v1::HealthCheckResponse hres;
  ctx = context_with_deadline();
  ASSERT_TRUE(health->Check(ctx.get(), hreq, &hres).ok());
  EXPECT_EQ(hres.status(), grpc::health::v1::HealthCheckResponse::SERVING);
}

TEST(JobService, ValidateOnlyQueuesNothingAndFillsDefaults) {
  ServerProcess server;
  auto stub = server.stub();
  v1::SubmitJobRequest request;
  v1::Scene scene;
  scene.set_end_time_s(1e-4);
  scene.mutable_drive()->mutable_harmonic()->set_amplitude_pa(5e4);
  *request.mutable_scene() = scene;
  request.set_validate_only(true);
  v1::SubmitJobResponse response;
  auto ctx = context_with_deadline();
  ASSERT_TRUE(stub->SubmitJob(ctx.get(), request, &response).ok());
  EXPECT_FALSE(response.has_job());
  const auto& v = response.validated_scene();
  EXPECT_EQ(v.melt().density_kg_m3(), 2375);                 // Al default
  EXPECT_EQ(v.drive().harmonic().frequency_hz(), 17700);     // sonotrode default
  EXPECT_EQ(v.bubbles().initial_radius_m(), v.bubbles().equilibrium_radius_m());
  EXPECT_EQ(v.effects().bubbles(), "rayleigh_plesset");
  EXPECT_GT(v.outputs().sample_interval_s(), 0);
  v1::ListJobsResponse jobs;
  ctx = context_with_deadline();
  ASSERT_TRUE(stub->ListJobs(ctx.get(), v1::ListJobsRequest(), &jobs).ok());
  EXPECT_EQ(jobs.jobs_size(), 0);
}

TEST(JobService, UnknownJobIsNotFound) {
  ServerProcess server;
  auto stub = server.stub();
  v1::GetJobRequest request;
  request.set_job_id("job-424242");
  v1::Job job;
  auto ctx = context_with_deadline();
  EXPECT_EQ(stub->GetJob(ctx.get(), request, &job).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(cancel_job(*stub, "job-424242").error_code(), grpc::StatusCode::NOT_FOUND);
  grpc::Status status;
  watch_to_end(*stub, "job-424242", &status);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST(JobService, SameRequestIdSameSceneIsTheSameJobDifferentSceneIsAnError) {
  ServerProcess server;
  auto stub = server.stub();
  const auto first = submit_job(*stub, single_bubble_scene(), "sweep-7");
  const auto again = submit_job(*stub, single_bubble_scene(), "sweep-7");
  EXPECT_EQ(first.job().id(), again.job().id());
  EXPECT_FALSE(first.deduplicated());
  EXPECT_TRUE(again.deduplicated());
  grpc::Status status;
  submit_job(*stub, single_bubble_scene(2e-5), "sweep-7", &status);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::ALREADY_EXISTS);
  EXPECT_NE(status.error_message().find(first.job().id()), std::string::npos);
}

TEST(JobService, CancelMidRunIsQuickAndIdempotentAndFinishedJobsRefuse) {
  ServerProcess server;
  auto stub = server.stub();
  const std::string id = submit_job(*stub, long_running_scene()).job().id();
  wait_for_job(*stub, id, [](const v1::Job& j) { return j.state() == v1::RUNNING && j.progress().fraction() > 0; });
  const auto asked = std::chrono::steady_clock::now();
  v1::Job job;
  ASSERT_TRUE(cancel_job(*stub, id, &job).ok());
  EXPECT_TRUE(job.state() == v1::CANCELLING || job.state() == v1::CANCELLED);
  job = wait_for_state(*stub, id, v1::CANCELLED, 5s);
  const auto took = std::chrono::steady_clock::now() - asked;
  EXPECT_EQ(job.state(), v1::CANCELLED);
  EXPECT_LT(took, 1s) << "cancel must take effect within a fraction of a second";
  EXPECT_EQ(job.error().code(), 1);
  ASSERT_TRUE(cancel_job(*stub, id, &job).ok());  // idempotent
  EXPECT_EQ(job.state(), v1::CANCELLED);
  // A cancelled job keeps its partial results readable.
  io::Hdf5ResultReader partial(server.data_dir() / job.result_file());
  EXPECT_GT(partial.read_series("bubble/radius").value.size(), 0u);
  EXPECT_EQ(partial.run_info().at("status"), "cancelled");

  const std::string done = submit_job(*stub, single_bubble_scene(1e-5)).job().id();
  watch_to_end(*stub, done);
  EXPECT_EQ(cancel_job(*stub, done).error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  // Queued jobs cancel at once, without running.
  ServerProcess one_worker({"--workers", "1"});
  auto stub1 = one_worker.stub();
  const std::string busy = submit_job(*stub1, long_running_scene()).job().id();
  const std::string queued = submit_job(*stub1, single_bubble_scene()).job().id();
  ASSERT_TRUE(cancel_job(*stub1, queued, &job).ok());
  EXPECT_EQ(job.state(), v1::CANCELLED);
  EXPECT_EQ(get_job(*stub1, queued).attempts(), 0);
  ASSERT_TRUE(cancel_job(*stub1, busy).ok());
}

TEST(JobService, ClientLeavingTheWatchDoesNotTouchTheJob) {
  ServerProcess server;
  auto stub = server.stub();
  const std::string id = submit_job(*stub, single_bubble_scene(3e-3)).job().id();
  {
    grpc::ClientContext ctx;
    v1::WatchJobRequest request;
    request.set_job_id(id);
    auto reader = stub->WatchJob(&ctx, request);
    v1::JobEvent event;
    ASSERT_TRUE(reader->Read(&event));
    ctx.TryCancel();  // the client goes away mid-stream
    while (reader->Read(&event)) {
    }
  }
  const auto job = wait_for_job(*stub, id, [](const v1::Job& j) { return is_terminal(j.state()); });
  EXPECT_EQ(job.state(), v1::SUCCEEDED);
}

TEST(JobService, WatchResumesWithoutRepeatingSamples) {
  ServerProcess server;
  auto stub = server.stub();
  const std::string id = submit_job(*stub, long_running_scene(1.0)).job().id();  // ~2 s of wall time
  const auto events = watch_to_end(*stub, id);
  std::int64_t last_sample = 0;
  std::size_t samples = 0;
  for (const auto& e : events) {
    for (const auto& s : e.samples()) {
      EXPECT_GT(s.revision(), last_sample);  // each sample once, in order
      last_sample = s.revision();
      ++samples;
    }
  }
  ASSERT_GT(samples, 2u);
  // Asking again from the middle sends only the later samples.
  grpc::ClientContext ctx;
  v1::WatchJobRequest request;
  request.set_job_id(id);
  request.set_since_revision(last_sample - 1);
  auto reader = stub->WatchJob(&ctx, request);
  v1::JobEvent first;
  ASSERT_TRUE(reader->Read(&first));
  EXPECT_EQ(first.job().state(), v1::SUCCEEDED);
  ASSERT_EQ(first.samples_size(), 1);
  EXPECT_EQ(first.samples(0).revision(), last_sample);
  EXPECT_FALSE(reader->Read(&first));  // terminal: the stream ends
  EXPECT_TRUE(reader->Finish().ok());
}

TEST(JobService, FiftyConcurrentSubmitsAndWatchers) {
  ServerProcess server({"--workers", "2"});
  constexpr int kClients = 50;
  std::vector<std::string> ids(kClients);
  std::vector<v1::JobState> final_states(kClients, v1::JOB_STATE_UNSPECIFIED);
  std::vector<std::thread> clients;
  for (int i = 0; i < kClients; ++i) {
    clients.emplace_back([&, i] {
      auto stub = server.stub();  // each client its own channel
      ids[i] = submit_job(*stub, single_bubble_scene(2e-5 + 1e-7 * i)).job().id();
      const auto events = watch_to_end(*stub, ids[i]);
      if (!events.empty()) final_states[i] = events.back().job().state();
    });
  }
  for (auto& t : clients) t.join();
  std::set<std::string> unique(ids.begin(), ids.end());
  EXPECT_EQ(unique.size(), static_cast<std::size_t>(kClients));
  for (int i = 0; i < kClients; ++i) EXPECT_EQ(final_states[i], v1::SUCCEEDED) << ids[i];

  // Paging lists every job exactly once, newest first.
  auto stub = server.stub();
  v1::ListJobsRequest request;
  request.set_page_size(7);
  std::vector<std::string> listed;
  while (true) {
    v1::ListJobsResponse page;
    auto ctx = context_with_deadline();
    ASSERT_TRUE(stub->ListJobs(ctx.get(), request, &page).ok());
    for (const auto& j : page.jobs()) listed.push_back(j.id());
    if (page.next_page_token().empty()) break;
    request.set_page_token(page.next_page_token());
  }
  ASSERT_EQ(listed.size(), static_cast<std::size_t>(kClients));
  EXPECT_TRUE(std::is_sorted(listed.rbegin(), listed.rend()));
  EXPECT_EQ(std::set<std::string>(listed.begin(), listed.end()), unique);
  // State filter.
  v1::ListJobsRequest running_only;
  running_only.add_states(v1::RUNNING);
  v1::ListJobsResponse none;
  auto ctx = context_with_deadline();
  ASSERT_TRUE(stub->ListJobs(ctx.get(), running_only, &none).ok());
  EXPECT_EQ(none.jobs_size(), 0);
}

TEST(JobService, QueueFullIsResourceExhausted) {
  ServerProcess server({"--workers", "1", "--max-queue", "2"});
  auto stub = server.stub();
  const std::string running = submit_job(*stub, long_running_scene()).job().id();
  wait_for_state(*stub, running, v1::RUNNING);
  submit_job(*stub, single_bubble_scene());
  submit_job(*stub, single_bubble_scene());
  grpc::Status status;
  submit_job(*stub, single_bubble_scene(), "", &status);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  cancel_job(*stub, running);
}

TEST(JobService, KillNineMidJobThenRestartLosesNothing) {
  auto server = std::make_unique<ServerProcess>(std::vector<std::string>{"--workers", "1"});
  server->keep_data_dir();
  const auto data_dir = server->data_dir();
  auto stub = server->stub();
  // A finished job, whose result must survive untouched.
  const std::string finished = submit_job(*stub, single_bubble_scene()).job().id();
  watch_to_end(*stub, finished);
  const auto finished_path = data_dir / get_job(*stub, finished).result_file();
  const auto finished_series = io::Hdf5ResultReader(finished_path).read_series("bubble/radius").value;
  // A job far too long to finish before the kill, and one queued behind it.
  const std::string victim = submit_job(*stub, long_running_scene()).job().id();
  const std::string waiting = submit_job(*stub, single_bubble_scene()).job().id();
  wait_for_job(*stub, victim, [](const v1::Job& j) { return j.progress().sim_time_s() > 0; });
  std::this_thread::sleep_for(1200ms);  // past a flush of the result file
  EXPECT_EQ(server->stop(SIGKILL), 128 + SIGKILL);

  // The crash left its attempt's file, which opens and holds samples, and
  // nothing under the result file's name (io/attempt_file.hpp).
  EXPECT_FALSE(std::filesystem::exists(data_dir / (victim + ".h5")));
  {
    io::Hdf5ResultReader partial(data_dir / (victim + ".attempt-1.h5.partial"));
    EXPECT_GT(partial.read_series("bubble/radius").value.size(), 0u);
    EXPECT_TRUE(partial.run_info().empty());  // it never finished
  }

  server = std::make_unique<ServerProcess>(data_dir, std::vector<std::string>{"--workers", "1"});
  stub = server->stub();
  EXPECT_EQ(get_job(*stub, finished).state(), v1::SUCCEEDED);
  EXPECT_EQ(io::Hdf5ResultReader(finished_path).read_series("bubble/radius").value, finished_series);
  // Re-queued and started again (oldest first, so before `waiting`).
  const auto rerun = wait_for_job(*stub, victim, [](const v1::Job& j) {
    return j.state() == v1::RUNNING && j.attempts() == 2;
  });
  EXPECT_EQ(rerun.state(), v1::RUNNING);
  EXPECT_EQ(rerun.attempts(), 2);
  EXPECT_EQ(get_job(*stub, waiting).state(), v1::QUEUED);
  ASSERT_TRUE(cancel_job(*stub, victim).ok());
  EXPECT_EQ(wait_for_job(*stub, waiting, [](const v1::Job& j) { return is_terminal(j.state()); }).state(),
            v1::SUCCEEDED);
  server.reset();
  std::filesystem::remove_all(data_dir);
}

TEST(JobService, CrashLoopEndsFailedWithTheReason) {
  auto server = std::make_unique<ServerProcess>(std::vector<std::string>{"--workers", "1", "--max-attempts", "1"});
  server->keep_data_dir();
  const auto data_dir = server->data_dir();
  auto stub = server->stub();
  const std::string id = submit_job(*stub, long_running_scene()).job().id();
  wait_for_state(*stub, id, v1::RUNNING);
  server->stop(SIGKILL);
  server = std::make_unique<ServerProcess>(data_dir, std::vector<std::string>{"--workers", "1", "--max-attempts", "1"});
  stub = server->stub();
  const v1::Job job = get_job(*stub, id);
  EXPECT_EQ(job.state(), v1::FAILED);
  EXPECT_NE(job.error().message().find("max_attempts"), std::string::npos) << job.error().message();
  server.reset();
  std::filesystem::remove_all(data_dir);
}

TEST(JobService, SigtermDrainsAndTheNextStartResumes) {
  auto server = std::make_unique<ServerProcess>(
      std::vector<std::string>{"--workers", "1", "--drain-timeout-s", "0.2"});
  server->keep_data_dir();
  const auto data_dir = server->data_dir();
  auto stub = server->stub();
  const std::string id = submit_job(*stub, long_running_scene()).job().id();
  wait_for_state(*stub, id, v1::RUNNING);
  const auto asked = std::chrono::steady_clock::now();
  EXPECT_EQ(server->stop(SIGTERM), 0);  // a clean exit
  EXPECT_LT(std::chrono::steady_clock::now() - asked, 10s);

  server = std::make_unique<ServerProcess>(data_dir, std::vector<std::string>{"--workers", "1"});
  stub = server->stub();
  // Back in the queue and started again; the drained start is not held
  // against it.
  const auto job = wait_for_job(*stub, id, [](const v1::Job& j) { return j.state() == v1::RUNNING; });
  EXPECT_EQ(job.state(), v1::RUNNING);
  EXPECT_EQ(job.attempts(), 1);
  ASSERT_TRUE(cancel_job(*stub, id).ok());
  server.reset();
  std::filesystem::remove_all(data_dir);
}

TEST(JobService, PulseSceneThroughTheServerWritesDaggSubclustersAndSnapshots) {
  ServerProcess server;
  auto stub = server.stub();
  v1::Scene scene = io::parse_scene_json(io::find_example_scene("pulse")->json);
  scene.set_end_time_s(5e-7);
  scene.mutable_outputs()->clear_snapshot_times_s();
  scene.mutable_outputs()->add_snapshot_times_s(0);
  scene.mutable_outputs()->add_snapshot_times_s(5e-7);
  const std::string id = submit_job(*stub, scene).job().id();
  const auto events = watch_to_end(*stub, id);
  ASSERT_FALSE(events.empty());
  ASSERT_EQ(events.back().job().state(), v1::SUCCEEDED) << events.back().job().error().message();
  const v1::Job job = get_job(*stub, id);
  std::vector<std::string> effects(job.effects().begin(), job.effects().end());
  EXPECT_EQ(effects, (std::vector<std::string>{"dem=on", "normal_contact=jkr", "tangential_contact=thornton_yin",
                                               "fluid_force=drag", "pulse=constant"}));
  v1::ReadSeriesRequest read;
  read.set_job_id(id);
  read.set_name("cluster_0001/subclusters");
  v1::Series pieces;
  auto ctx = context_with_deadline();
  ASSERT_TRUE(stub->ReadSeries(ctx.get(), read, &pieces).ok());
  ASSERT_GT(pieces.value_size(), 10);
  EXPECT_EQ(pieces.value(0), 1);  // one bonded cluster at t = 0
  EXPECT_GT(pieces.value(pieces.value_size() - 1), 1);  // a 100 m/s pulse breaks it
  v1::ListResultsRequest list;
  list.set_job_id(id);
  v1::ListResultsResponse listing;
  ctx = context_with_deadline();
  ASSERT_TRUE(stub->ListResults(ctx.get(), list, &listing).ok());
  bool found_positions = false;
  for (const auto& d : listing.datasets()) {
    if (d.path() == "/particles/cluster_0001/position/value") {
      found_positions = true;
      EXPECT_EQ(std::vector<std::uint64_t>(d.shape().begin(), d.shape().end()),
                (std::vector<std::uint64_t>{2, 55, 3}));
    }
  }
  EXPECT_TRUE(found_positions);
}

TEST(JobService, CrucibleSceneThroughTheServerWritesProbesFieldsAndXdmf) {
  ServerProcess server;
  auto stub = server.stub();
  v1::Scene scene = io::parse_scene_json(io::find_example_scene("crucible")->json);
  scene.set_end_time_s(2e-5);
  scene.mutable_numerics()->mutable_acoustic()->set_grid_spacing_m(2e-3);
  scene.mutable_outputs()->clear_field_snapshot_times_s();
  scene.mutable_outputs()->add_field_snapshot_times_s(1e-5);
  scene.mutable_outputs()->add_field_snapshot_times_s(2e-5);
  const std::string id = submit_job(*stub, scene).job().id();
  const auto events = watch_to_end(*stub, id);
  ASSERT_FALSE(events.empty());
  ASSERT_EQ(events.back().job().state(), v1::SUCCEEDED) << events.back().job().error().message();
  const v1::Job job = get_job(*stub, id);
  std::vector<std::string> effects(job.effects().begin(), job.effects().end());
  EXPECT_EQ(effects, (std::vector<std::string>{"acoustic=linear", "acoustic_scheme=leapfrog_order6",
                                               "sonotrode=vibrating_tip", "bubble_field=rayleigh_plesset"}));
  io::Hdf5ResultReader reader(server.data_dir() / job.result_file());
  const auto pressure = reader.read_series("probe_0001/pressure");
  // At least 40 samples per sonotrode period (17.7 kHz) over 20 us.
  EXPECT_GE(pressure.value.size(), static_cast<std::size_t>(2e-5 * 17.7e3 * 40));
  double peak = 0;
  for (double p : pressure.value) peak = std::max(peak, std::abs(p));
  EXPECT_GT(peak, 1e4) << "the vibrating tip drives the melt under it";
  EXPECT_GT(reader.read_series("probe_0002/wall_velocity").value.size(), 10u);
  const auto field = reader.read_field("pressure");
  EXPECT_EQ(field.total_frames, 2u);
  EXPECT_EQ(field.components, 30u);   // r: 6 cm / 2 mm
  EXPECT_EQ(field.particles, 87u);    // z: 0.175 / 0.002 is 87.4999... in binary, rounded
  EXPECT_TRUE(std::filesystem::exists(server.data_dir() / (job.result_file() + ".xdmf")));
}

TEST(JobService, ReflectionListsTheService) {
  ServerProcess server;
  auto stub = grpc::reflection::v1alpha::ServerReflection::NewStub(server.channel());
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 10s);
  auto stream = stub->ServerReflectionInfo(&ctx);
  grpc::reflection::v1alpha::ServerReflectionRequest request;
  request.set_list_services("");
  ASSERT_TRUE(stream->Write(request));
  stream->WritesDone();
  grpc::reflection::v1alpha::ServerReflectionResponse response;
  ASSERT_TRUE(stream->Read(&response));
  std::set<std::string> names;
  for (const auto& s : response.list_services_response().service()) names.insert(s.name());
  EXPECT_TRUE(names.count("sonodem.v1.SimulationService"));
  EXPECT_TRUE(stream->Finish().ok());
}

}  // namespace
}  // namespace sonodem::test_support
