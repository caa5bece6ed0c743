// Access control through a real server with --auth-tokens and real
// clients: who may see which job, tokens, per-user quotas, and error
// messages that show nothing of the server's file system.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <thread>

#include "grpc/reflection/v1alpha/reflection.grpc.pb.h"

#include "service/server_process.hpp"
#include "support/temp_dir.hpp"

namespace sonodem::test_support {
namespace {

using namespace std::chrono_literals;

const std::string kCli = SONODEM_CLI_BIN;

// The tokens file as the README says to make one: sha256sum of the token.
std::string token_line(const std::string& token, const std::string& user, const std::string& role = "") {
  std::string hash;
  EXPECT_EQ(run_command(fmt::format("printf %s '{}' | sha256sum", token), &hash), 0);
  return fmt::format("sha256:{} {} {}\n", hash.substr(0, 64), user, role);
}

struct TokensFile {
  TempDir dir{"sonodem-tokens"};
  std::string path = dir / "tokens";
  TokensFile() {
    std::ofstream(path) << "# users of the test server\n"
                        << token_line("alice-secret", "alice") << token_line("bob-secret", "bob")
                        << "\n"
                        << token_line("root-secret", "root", "admin");
  }
};

// One user's client: every call carries the user's token ("" = none).
struct User {
  std::unique_ptr<v1::SimulationService::Stub> stub;
  std::string token;

  std::unique_ptr<grpc::ClientContext> context() const {
    auto ctx = context_with_deadline(30s);
    if (!token.empty()) ctx->AddMetadata("authorization", "Bearer " + token);
    return ctx;
  }
  grpc::Status submit(const v1::Scene& scene, const std::string& request_id, v1::SubmitJobResponse* out) const {
    v1::SubmitJobRequest request;
    *request.mutable_scene() = scene;
    request.set_request_id(request_id);
    auto ctx = context();
    return stub->SubmitJob(ctx.get(), request, out);
  }
  std::string submit_ok(const v1::Scene& scene, const std::string& request_id = "") const {
    v1::SubmitJobResponse response;
    const auto status = submit(scene, request_id, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return response.job().id();
  }
  grpc::Status get(const std::string& id, v1::Job* job) const {
    v1::GetJobRequest request;
    request.set_job_id(id);
    auto ctx = context();
    return stub->GetJob(ctx.get(), request, job);
  }
  grpc::Status list(v1::ListJobsResponse* out) const {
    auto ctx = context();
    return stub->ListJobs(ctx.get(), {}, out);
  }
  v1::Job wait_for(const std::string& id, v1::JobState state) const {
    const auto deadline = std::chrono::steady_clock::now() + 60s;
    v1::Job job;
    while (std::chrono::steady_clock::now() < deadline) {
      const auto status = get(id, &job);
      if (!status.ok()) throw std::runtime_error("GetJob " + id + ": " + status.error_message());
      if (job.state() == state) return job;
      std::this_thread::sleep_for(20ms);
    }
    throw std::runtime_error(fmt::format("{} did not become {} (it is {})", id, v1::JobState_Name(state),
                                         v1::JobState_Name(job.state())));
  }
  grpc::Status read_series(const std::string& id, v1::Series* out, const std::string& name = "bubble/radius") const {
    v1::ReadSeriesRequest request;
    request.set_job_id(id);
    request.set_name(name);
    auto ctx = context();
    return stub->ReadSeries(ctx.get(), request, out);
  }
  grpc::Status list_results(const std::string& id) const {
    v1::ListResultsRequest request;
    request.set_job_id(id);
    v1::ListResultsResponse out;
    auto ctx = context();
    return stub->ListResults(ctx.get(), request, &out);
  }
  grpc::Status cancel(const std::string& id) const {
    v1::CancelJobRequest request;
    request.set_job_id(id);
    v1::Job out;
    auto ctx = context();
    return stub->CancelJob(ctx.get(), request, &out);
  }
  // A stream's status and how many messages came before it ended.
  grpc::Status download(const std::string& id, int* chunks) const {
    v1::DownloadResultsRequest request;
    request.set_job_id(id);
    auto ctx = context();
    auto reader = stub->DownloadResults(ctx.get(), request);
    v1::FileChunk chunk;
    *chunks = 0;
    while (reader->Read(&chunk)) ++*chunks;
    return reader->Finish();
  }
  grpc::Status watch(const std::string& id, int* events) const {
    v1::WatchJobRequest request;
    request.set_job_id(id);
    auto ctx = context();
    auto reader = stub->WatchJob(ctx.get(), request);
    v1::JobEvent event;
    *events = 0;
    while (reader->Read(&event)) ++*events;
    return reader->Finish();
  }
};

User user(const ServerProcess& server, const std::string& token) { return {server.stub(), token}; }

std::vector<std::string> ids_of(const v1::ListJobsResponse& r) {
  std::vector<std::string> ids;
  for (const auto& j : r.jobs()) ids.push_back(j.id());
  return ids;
}

TEST(Access, UsersSeeOnlyTheirOwnJobsAndAdminSeesAll) {
  TokensFile tokens;
  ServerProcess server({"--auth-tokens", tokens.path, "--workers", "2"});
  const User alice = user(server, "alice-secret"), bob = user(server, "bob-secret"), root = user(server, "root-secret");

  // The same request_id is each user's own: bob's does not find alice's job
  // (nor learn that the id is taken).
  const std::string a = alice.submit_ok(single_bubble_scene(), "run-1");
  v1::SubmitJobResponse bobs;
  ASSERT_TRUE(bob.submit(single_bubble_scene(2e-5), "run-1", &bobs).ok());
  const std::string b = bobs.job().id();
  EXPECT_NE(a, b);
  EXPECT_FALSE(bobs.deduplicated());
  alice.wait_for(a, v1::SUCCEEDED);
  bob.wait_for(b, v1::SUCCEEDED);

  // Bob gets for alice's job exactly what he gets for a job that does not
  // exist: NOT_FOUND, the same message with the other id.
  v1::Job job;
  const grpc::Status missing = bob.get("job-999999", &job);
  const grpc::Status foreign = bob.get(a, &job);
  EXPECT_EQ(missing.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(foreign.error_code(), grpc::StatusCode::NOT_FOUND);
  std::string expected = missing.error_message();
  expected.replace(expected.find("job-999999"), 10, a);
  EXPECT_EQ(foreign.error_message(), expected);

  v1::Series series;
  EXPECT_EQ(bob.read_series(a, &series).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(bob.list_results(a).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(bob.cancel(a).error_code(), grpc::StatusCode::NOT_FOUND);
  int n = -1;
  EXPECT_EQ(bob.download(a, &n).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(n, 0);
  EXPECT_EQ(bob.watch(a, &n).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(n, 0);

  // The owner reads and downloads it; the other user's series are his own.
  EXPECT_TRUE(alice.read_series(a, &series).ok());
  EXPECT_GT(series.value_size(), 0);
  EXPECT_TRUE(alice.download(a, &n).ok());
  EXPECT_GT(n, 0);
  EXPECT_TRUE(bob.read_series(b, &series).ok());

  v1::ListJobsResponse listed;
  ASSERT_TRUE(alice.list(&listed).ok());
  EXPECT_EQ(ids_of(listed), std::vector<std::string>{a});
  ASSERT_TRUE(bob.list(&listed).ok());
  EXPECT_EQ(ids_of(listed), std::vector<std::string>{b});
  ASSERT_TRUE(root.list(&listed).ok());
  EXPECT_EQ(ids_of(listed), (std::vector<std::string>{b, a}));  // newest first
  EXPECT_TRUE(root.get(a, &job).ok());
  EXPECT_TRUE(root.read_series(b, &series).ok());
}

TEST(Access, MissingOrWrongTokenIsUnauthenticated) {
  TokensFile tokens;
  ServerProcess server({"--auth-tokens", tokens.path});
  const User alice = user(server, "alice-secret");
  const std::string a = alice.submit_ok(single_bubble_scene(2e-5));

  for (const std::string& token : {std::string(), std::string("alice-secreT"), std::string("x")}) {
    SCOPED_TRACE("token '" + token + "'");
    const User stranger = user(server, token);
    v1::Job job;
    EXPECT_EQ(stranger.get(a, &job).error_code(), grpc::StatusCode::UNAUTHENTICATED);
    v1::ListJobsResponse listed;
    EXPECT_EQ(stranger.list(&listed).error_code(), grpc::StatusCode::UNAUTHENTICATED);
    v1::SubmitJobResponse submitted;
    EXPECT_EQ(stranger.submit(single_bubble_scene(), "", &submitted).error_code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_EQ(stranger.cancel(a).error_code(), grpc::StatusCode::UNAUTHENTICATED);
    int n = -1;
    EXPECT_EQ(stranger.watch(a, &n).error_code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_EQ(n, 0);
    EXPECT_EQ(stranger.download(a, &n).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  // Another scheme than Bearer, with the right token, is refused too.
  auto ctx = context_with_deadline(30s);
  ctx->AddMetadata("authorization", "Basic alice-secret");
  v1::ListJobsResponse listed;
  EXPECT_EQ(server.stub()->ListJobs(ctx.get(), {}, &listed).error_code(), grpc::StatusCode::UNAUTHENTICATED);

  // The CLI: the token from SONODEM_TOKEN or --token; none is an error that says how.
  std::string out;
  EXPECT_EQ(run_command("SONODEM_TOKEN=alice-secret " + kCli + " --server " + server.address() + " status " + a), 0);
  EXPECT_EQ(run_command(kCli + " --server " + server.address() + " --token alice-secret status " + a), 0);
  EXPECT_EQ(run_command(kCli + " --server " + server.address() + " status " + a + " 2>&1", &out), 6);
  EXPECT_NE(out.find("SONODEM_TOKEN"), std::string::npos) << out;
}

TEST(Access, QueuedQuotaRefusesOneUserWhileAnotherCanSubmit) {
  TokensFile tokens;
  ServerProcess server({"--auth-tokens", tokens.path, "--workers", "1", "--max-queued-per-user", "2"});
  const User alice = user(server, "alice-secret"), bob = user(server, "bob-secret");
  // Bob's job takes the only worker, so alice's stay queued.
  const std::string running = bob.submit_ok(long_running_scene());
  bob.wait_for(running, v1::RUNNING);
  alice.submit_ok(long_running_scene());
  alice.submit_ok(long_running_scene());
  v1::SubmitJobResponse refused;
  const auto status = alice.submit(long_running_scene(), "", &refused);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(status.error_message().find("--max-queued-per-user"), std::string::npos) << status.error_message();
  EXPECT_NE(status.error_message().find("2 queued"), std::string::npos) << status.error_message();
  // Bob has nothing queued: his submit goes in.
  bob.submit_ok(long_running_scene());
}

TEST(Access, RunningQuotaLetsAnotherUsersJobOvertake) {
  TokensFile tokens;
  ServerProcess server({"--auth-tokens", tokens.path, "--workers", "2", "--max-running-per-user", "1"});
  const User alice = user(server, "alice-secret"), bob = user(server, "bob-secret");
  const std::string first = alice.submit_ok(long_running_scene());
  alice.wait_for(first, v1::RUNNING);
  const std::string second = alice.submit_ok(long_running_scene());
  // The second worker is free, but alice runs one job already: bob's
  // later job gets the worker, and alice's second waits.
  const std::string bobs = bob.submit_ok(long_running_scene());
  bob.wait_for(bobs, v1::RUNNING);
  v1::Job job;
  ASSERT_TRUE(alice.get(second, &job).ok());
  EXPECT_EQ(job.state(), v1::QUEUED);
  // Once alice's first ends, her second runs.
  ASSERT_TRUE(alice.cancel(first).ok());
  alice.wait_for(second, v1::RUNNING);
}

TEST(Access, ErrorMessagesShowNoServerPathAndAreCapped) {
  ServerProcess server({"--workers", "1"});
  const User local = user(server, "");
  const std::string id = local.submit_ok(single_bubble_scene(2e-5));
  local.wait_for(id, v1::SUCCEEDED);
  // A result file that is no longer HDF5: the reader's error names the file.
  std::ofstream(server.data_dir() / (id + ".h5"), std::ios::trunc) << "not hdf5";
  const std::string dir = std::filesystem::canonical(server.data_dir()).string();
  v1::Series series;
  const grpc::Status damaged = local.read_series(id, &series);
  EXPECT_FALSE(damaged.ok());
  EXPECT_EQ(damaged.error_message().find(dir), std::string::npos) << damaged.error_message();
  EXPECT_EQ(damaged.error_message().find(server.data_dir().string()), std::string::npos) << damaged.error_message();
  EXPECT_NE(damaged.error_message().find(id + ".h5"), std::string::npos) << damaged.error_message();
  EXPECT_EQ(local.list_results(id).error_message().find(dir), std::string::npos);

  // A 100 kB job id comes back in the message, cut to 2 KiB.
  v1::Job job;
  const grpc::Status long_id = local.get(std::string(100000, 'x'), &job);
  EXPECT_EQ(long_id.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_LE(long_id.error_message().size(), 2048u);
  EXPECT_NE(long_id.error_message().find("... (truncated)"), std::string::npos);
}

// The services reflection lists, or the status that refused the listing.
grpc::Status reflected_services(const ServerProcess& server, std::set<std::string>* names) {
  auto stub = grpc::reflection::v1alpha::ServerReflection::NewStub(server.channel());
  auto ctx = context_with_deadline(10s);
  auto stream = stub->ServerReflectionInfo(ctx.get());
  grpc::reflection::v1alpha::ServerReflectionRequest request;
  request.set_list_services("");
  stream->Write(request);
  stream->WritesDone();
  grpc::reflection::v1alpha::ServerReflectionResponse response;
  while (stream->Read(&response)) {
    for (const auto& s : response.list_services_response().service()) names->insert(s.name());
  }
  return stream->Finish();
}

TEST(Access, ReflectionIsOffWithTokensUnlessAskedFor) {
  TokensFile tokens;
  std::set<std::string> names;
  {
    ServerProcess server({"--auth-tokens", tokens.path});
    EXPECT_EQ(reflected_services(server, &names).error_code(), grpc::StatusCode::UNIMPLEMENTED);
    EXPECT_TRUE(names.empty());
  }
  ServerProcess server({"--auth-tokens", tokens.path, "--reflection"});
  EXPECT_TRUE(reflected_services(server, &names).ok());
  EXPECT_TRUE(names.count("sonodem.v1.SimulationService"));
}

}  // namespace
}  // namespace sonodem::test_support
