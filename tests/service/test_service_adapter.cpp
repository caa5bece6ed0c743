// The gRPC adapter (SimulationService) in this process on a loopback port,
// over a fake JobBackend: the error mapping, WatchJob's stream (the current
// state first, then each change, merged for a slow client, the terminal
// event, a client that leaves, shutdown) and DownloadResults. The test
// decides every event the backend sends and waits on conditions, never on
// time, so each run sees the same sequence.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <condition_variable>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <vector>

#include "io/hdf5_result_reader.hpp"
#include "service/job_backend.hpp"
#include "service/service_error.hpp"
#include "service/simulation_service.hpp"
#include "support/temp_dir.hpp"

namespace sonodem::test_support {
namespace {

using namespace std::chrono_literals;
using service::ErrorCode;
using service::ServiceError;

// The bound of every wait on a condition: far above what any of them takes.
constexpr auto kWait = 10s;

v1::JobEvent event_of(const std::string& id, v1::JobState state, std::int64_t revision,
                      const std::vector<std::int64_t>& sample_revisions = {}) {
  v1::JobEvent event;
  event.mutable_job()->set_id(id);
  event.mutable_job()->set_state(state);
  event.mutable_job()->set_revision(revision);
  for (const auto r : sample_revisions) {
    auto* s = event.add_samples();
    s->set_revision(r);
    s->set_fraction(static_cast<double>(r) / 100.0);
  }
  return event;
}

std::vector<std::int64_t> sample_revisions(const v1::JobEvent& event) {
  std::vector<std::int64_t> out;
  for (const auto& s : event.samples()) out.push_back(s.revision());
  return out;
}

// A JobBackend whose answers the test sets, and whose subscribers it calls
// itself (as the job manager does from the thread that made a change).
class FakeBackend final : public service::JobBackend {
 public:
  // Every call throws this from now on (null: calls succeed).
  void fail_with(std::exception_ptr failure) {
    std::lock_guard lock(mutex_);
    failure_ = std::move(failure);
  }
  // The job as get() returns it and subscribe() sends it first.
  void set_current(const v1::JobEvent& event) {
    std::lock_guard lock(mutex_);
    current_[event.job().id()] = event;
  }
  void set_result_file(std::filesystem::path path) {
    std::lock_guard lock(mutex_);
    result_file_ = std::move(path);
  }

  // Calls the job's subscribers with `event` on this thread; returns how
  // many there were.
  int emit(const v1::JobEvent& event) {
    std::lock_guard delivery(delivery_mutex_);
    std::vector<service::JobEventCallback> targets;
    {
      std::lock_guard lock(mutex_);
      for (const auto& [id, s] : subscriptions_) {
        if (s.job_id == event.job().id()) targets.push_back(s.callback);
      }
    }
    for (const auto& callback : targets) callback(event);
    return static_cast<int>(targets.size());
  }

  // Until n subscriptions have had their first event / have been dropped.
  bool wait_subscribed(int n) { return wait([&] { return subscribed_ >= n; }); }
  bool wait_unsubscribed(int n) { return wait([&] { return unsubscribed_ >= n; }); }

  int calls() {
    std::lock_guard lock(mutex_);
    return calls_;
  }
  int cancels() {
    std::lock_guard lock(mutex_);
    return cancels_;
  }
  int open_subscriptions() {
    std::lock_guard lock(mutex_);
    return static_cast<int>(subscriptions_.size());
  }
  std::int64_t last_since_revision() {
    std::lock_guard lock(mutex_);
    return last_since_;
  }

  v1::SubmitJobResponse submit(const service::Caller&, const v1::SubmitJobRequest& request) override {
    enter();
    v1::SubmitJobResponse response;
    response.mutable_job()->set_id("job-000001");
    response.mutable_job()->set_name(request.scene().name());
    response.mutable_job()->set_state(v1::QUEUED);
    return response;
  }
  v1::Job get(const service::Caller&, const std::string& job_id) override {
    enter();
    std::lock_guard lock(mutex_);
    return find_locked(job_id).job();
  }
  v1::ListJobsResponse list(const service::Caller&, const v1::ListJobsRequest&) override {
    enter();
    std::lock_guard lock(mutex_);
    v1::ListJobsResponse response;
    for (const auto& [id, event] : current_) *response.add_jobs() = event.job();
    return response;
  }
  v1::Job cancel(const service::Caller&, const std::string& job_id) override {
    enter();
    std::lock_guard lock(mutex_);
    ++cancels_;
    return find_locked(job_id).job();
  }
  std::unique_ptr<service::Subscription> subscribe(const service::Caller&, const std::string& job_id,
                                                   std::int64_t since_revision,
                                                   service::JobEventCallback callback) override {
    enter();
    v1::JobEvent first;
    int id = 0;
    {
      std::lock_guard lock(mutex_);
      first = find_locked(job_id);
      last_since_ = since_revision;
      id = next_id_++;
    }
    {
      std::lock_guard delivery(delivery_mutex_);
      {
        std::lock_guard lock(mutex_);
        subscriptions_[id] = {job_id, callback};
      }
      callback(first);
    }
    {
      std::lock_guard lock(mutex_);
      ++subscribed_;
    }
    changed_.notify_all();
    return std::make_unique<Handle>(*this, id);
  }
  std::filesystem::path result_path(const service::Caller&, const std::string&) override {
    enter();
    std::lock_guard lock(mutex_);
    return result_file_;
  }

 private:
  // Unsubscribes on destruction, after a delivery in progress has ended,
  // as the interface promises.
  class Handle final : public service::Subscription {
   public:
    Handle(FakeBackend& owner, int id) : owner_(owner), id_(id) {}
    ~Handle() override {
      {
        std::lock_guard delivery(owner_.delivery_mutex_);
        std::lock_guard lock(owner_.mutex_);
        owner_.subscriptions_.erase(id_);
        ++owner_.unsubscribed_;
      }
      owner_.changed_.notify_all();
    }

   private:
    FakeBackend& owner_;
    int id_;
  };
  struct Entry {
    std::string job_id;
    service::JobEventCallback callback;
  };

  void enter() {
    std::lock_guard lock(mutex_);
    ++calls_;
    if (failure_) std::rethrow_exception(failure_);
  }
  const v1::JobEvent& find_locked(const std::string& job_id) {
    const auto it = current_.find(job_id);
    if (it == current_.end()) throw ServiceError(ErrorCode::kNotFound, "no job '" + job_id + "'");
    return it->second;
  }
  template <class Pred>
  bool wait(Pred pred) {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, kWait, pred);
  }

  std::mutex delivery_mutex_;  // one delivery at a time; a Handle waits for it
  std::mutex mutex_;
  std::condition_variable changed_;
  std::exception_ptr failure_;
  std::map<std::string, v1::JobEvent> current_;
  std::filesystem::path result_file_;
  std::map<int, Entry> subscriptions_;
  int next_id_ = 1;
  int subscribed_ = 0;
  int unsubscribed_ = 0;
  int calls_ = 0;
  int cancels_ = 0;
  std::int64_t last_since_ = -1;
};

class ServiceAdapter : public ::testing::Test {
 protected:
  ServiceAdapter() : service_(backend_) {
    grpc::ServerBuilder builder;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port_);
    builder.RegisterService(&service_);
    server_ = builder.BuildAndStart();
  }
  ~ServiceAdapter() override {
    service_.stop_streams();
    // Returns once every call is done, so no reactor outlives the fake.
    server_->Shutdown(std::chrono::system_clock::now() + 5s);
  }

  void SetUp() override { ASSERT_TRUE(server_ && port_ > 0) << "no loopback port"; }

  // A client on a channel of its own. Without BDP probing the stream's
  // flow-control window stays at its initial 64 KiB, so a larger message
  // stays in flight on the server until this client reads it: the test's
  // way to hold a write pending.
  std::unique_ptr<v1::SimulationService::Stub> stub() const {
    grpc::ChannelArguments args;
    args.SetInt(GRPC_ARG_HTTP2_BDP_PROBE, 0);
    return v1::SimulationService::NewStub(grpc::CreateCustomChannel(
        "127.0.0.1:" + std::to_string(port_), grpc::InsecureChannelCredentials(), args));
  }

  static void set_deadline(grpc::ClientContext& context) {
    context.set_deadline(std::chrono::system_clock::now() + 30s);
  }

  // Every RPC once, each returning its status.
  std::vector<std::pair<std::string, std::function<grpc::Status()>>> every_rpc(const std::string& job_id) {
    auto s = stub();
    std::shared_ptr<v1::SimulationService::Stub> shared(std::move(s));
    auto unary = [shared](auto method, auto request, auto response) {
      return [shared, method, request, response]() mutable {
        grpc::ClientContext context;
        set_deadline(context);
        return ((*shared).*method)(&context, request, &response);
      };
    };
    v1::SubmitJobRequest submit;
    v1::GetJobRequest get;
    get.set_job_id(job_id);
    v1::CancelJobRequest cancel;
    cancel.set_job_id(job_id);
    v1::ListResultsRequest list_results;
    list_results.set_job_id(job_id);
    v1::ReadSeriesRequest read;
    read.set_job_id(job_id);
    read.set_name("bubble/radius");
    return {
        {"SubmitJob", unary(&v1::SimulationService::Stub::SubmitJob, submit, v1::SubmitJobResponse())},
        {"GetJob", unary(&v1::SimulationService::Stub::GetJob, get, v1::Job())},
        {"ListJobs", unary(&v1::SimulationService::Stub::ListJobs, v1::ListJobsRequest(), v1::ListJobsResponse())},
        {"CancelJob", unary(&v1::SimulationService::Stub::CancelJob, cancel, v1::Job())},
        {"ListResults", unary(&v1::SimulationService::Stub::ListResults, list_results, v1::ListResultsResponse())},
        {"ReadSeries", unary(&v1::SimulationService::Stub::ReadSeries, read, v1::Series())},
        {"WatchJob", [shared, job_id] { return watch_status(*shared, job_id); }},
        {"DownloadResults", [shared, job_id] { return download_status(*shared, job_id); }},
    };
  }

  static grpc::Status watch_status(v1::SimulationService::Stub& stub, const std::string& job_id) {
    grpc::ClientContext context;
    set_deadline(context);
    v1::WatchJobRequest request;
    request.set_job_id(job_id);
    auto reader = stub.WatchJob(&context, request);
    v1::JobEvent event;
    while (reader->Read(&event)) {
    }
    return reader->Finish();
  }

  static grpc::Status download_status(v1::SimulationService::Stub& stub, const std::string& job_id,
                                      std::uint32_t chunk_bytes = 0, std::vector<v1::FileChunk>* chunks = nullptr) {
    grpc::ClientContext context;
    set_deadline(context);
    v1::DownloadResultsRequest request;
    request.set_job_id(job_id);
    request.set_chunk_bytes(chunk_bytes);
    auto reader = stub.DownloadResults(&context, request);
    v1::FileChunk chunk;
    while (reader->Read(&chunk)) {
      if (chunks) chunks->push_back(chunk);
    }
    return reader->Finish();
  }

  FakeBackend backend_;
  service::SimulationService service_;
  int port_ = 0;
  std::unique_ptr<grpc::Server> server_;
};

TEST_F(ServiceAdapter, EveryServiceErrorBecomesItsStatusCodeWithTheMessageOnEveryRpc) {
  // Against grpc's own enum, not the cast the adapter uses.
  const std::vector<std::pair<ErrorCode, grpc::StatusCode>> codes = {
      {ErrorCode::kCancelled, grpc::StatusCode::CANCELLED},
      {ErrorCode::kInvalidArgument, grpc::StatusCode::INVALID_ARGUMENT},
      {ErrorCode::kNotFound, grpc::StatusCode::NOT_FOUND},
      {ErrorCode::kAlreadyExists, grpc::StatusCode::ALREADY_EXISTS},
      {ErrorCode::kResourceExhausted, grpc::StatusCode::RESOURCE_EXHAUSTED},
      {ErrorCode::kFailedPrecondition, grpc::StatusCode::FAILED_PRECONDITION},
      {ErrorCode::kAborted, grpc::StatusCode::ABORTED},
      {ErrorCode::kInternal, grpc::StatusCode::INTERNAL},
      {ErrorCode::kUnavailable, grpc::StatusCode::UNAVAILABLE},
  };
  const auto rpcs = every_rpc("job-000001");
  for (const auto& [code, expected] : codes) {
    const std::string message = "backend says no (" + std::to_string(static_cast<int>(code)) + ")";
    backend_.fail_with(std::make_exception_ptr(ServiceError(code, message)));
    for (const auto& [name, call] : rpcs) {
      const grpc::Status status = call();
      EXPECT_EQ(status.error_code(), expected) << name << " " << message;
      EXPECT_EQ(status.error_message(), message) << name;
      EXPECT_TRUE(status.error_details().empty()) << name;
    }
  }
  EXPECT_EQ(backend_.cancels(), 0);
}

TEST_F(ServiceAdapter, FieldViolationsTravelAsErrorDetails) {
  backend_.fail_with(std::make_exception_ptr(
      ServiceError(ErrorCode::kInvalidArgument, "invalid scene: 1 problem(s)",
                   {{"melt.density_kg_m3", "-5", "[1, 30000]", "the melt's density"}})));
  for (const auto& [name, call] : every_rpc("job-000001")) {
    const grpc::Status status = call();
    ASSERT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << name;
    EXPECT_EQ(status.error_message(), "invalid scene: 1 problem(s)") << name;
    v1::ErrorDetails details;
    ASSERT_TRUE(details.ParseFromString(status.error_details())) << name;
    ASSERT_EQ(details.field_violations_size(), 1) << name;
    EXPECT_EQ(details.field_violations(0).field(), "melt.density_kg_m3");
    EXPECT_EQ(details.field_violations(0).value(), "-5");
    EXPECT_EQ(details.field_violations(0).valid_range(), "[1, 30000]");
    EXPECT_EQ(details.field_violations(0).description(), "the melt's density");
  }
}

TEST_F(ServiceAdapter, AnUnreadableResultFileIsNotFoundAndAnyOtherFailureInternal) {
  backend_.fail_with(std::make_exception_ptr(io::ResultFileError("job-000001.h5 has no series bubble/x")));
  for (const auto& [name, call] : every_rpc("job-000001")) {
    const grpc::Status status = call();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND) << name;
    EXPECT_EQ(status.error_message(), "job-000001.h5 has no series bubble/x") << name;
  }
  backend_.fail_with(std::make_exception_ptr(std::runtime_error("the disk is on fire")));
  for (const auto& [name, call] : every_rpc("job-000001")) {
    const grpc::Status status = call();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INTERNAL) << name;
    EXPECT_EQ(status.error_message(), "the disk is on fire") << name;
  }
}

TEST_F(ServiceAdapter, AnEmptyJobIdIsInvalidArgumentAndNeverReachesTheBackend) {
  for (const auto& [name, call] : every_rpc("")) {
    if (name == "SubmitJob" || name == "ListJobs") continue;  // they take no job id
    const grpc::Status status = call();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << name;
    EXPECT_EQ(status.error_message(), "job_id is empty") << name;
    v1::ErrorDetails details;
    ASSERT_TRUE(details.ParseFromString(status.error_details())) << name;
    ASSERT_EQ(details.field_violations_size(), 1) << name;
    EXPECT_EQ(details.field_violations(0).field(), "job_id") << name;
  }
  EXPECT_EQ(backend_.calls(), 0);
}

TEST_F(ServiceAdapter, UnaryCallsReturnTheBackendsAnswer) {
  v1::JobEvent current = event_of("job-000007", v1::RUNNING, 12);
  current.mutable_job()->set_name("a bubble");
  backend_.set_current(current);
  auto client = stub();
  grpc::ClientContext context;
  set_deadline(context);
  v1::GetJobRequest request;
  request.set_job_id("job-000007");
  v1::Job job;
  ASSERT_TRUE(client->GetJob(&context, request, &job).ok());
  EXPECT_EQ(job.name(), "a bubble");
  EXPECT_EQ(job.revision(), 12);
  grpc::ClientContext submit_context;
  set_deadline(submit_context);
  v1::SubmitJobRequest submit;
  submit.mutable_scene()->set_name("new one");
  v1::SubmitJobResponse submitted;
  ASSERT_TRUE(client->SubmitJob(&submit_context, submit, &submitted).ok());
  EXPECT_EQ(submitted.job().name(), "new one");
  EXPECT_EQ(submitted.job().state(), v1::QUEUED);
}

TEST_F(ServiceAdapter, WatchSendsTheCurrentStateFirstThenEachChangeAndEndsAtTheTerminalState) {
  backend_.set_current(event_of("job-000001", v1::QUEUED, 3, {2, 3}));
  auto client = stub();
  grpc::ClientContext context;
  set_deadline(context);
  v1::WatchJobRequest request;
  request.set_job_id("job-000001");
  request.set_since_revision(1);
  auto reader = client->WatchJob(&context, request);

  v1::JobEvent event;
  ASSERT_TRUE(reader->Read(&event));
  EXPECT_EQ(event.job().state(), v1::QUEUED);
  EXPECT_EQ(event.job().revision(), 3);
  EXPECT_EQ(sample_revisions(event), (std::vector<std::int64_t>{2, 3}));
  EXPECT_EQ(backend_.last_since_revision(), 1);

  // Each change is emitted only once the previous one has been read, so
  // none can be merged with another.
  const std::vector<v1::JobEvent> changes = {
      event_of("job-000001", v1::RUNNING, 4, {4}),
      event_of("job-000001", v1::RUNNING, 5, {5}),
      event_of("job-000001", v1::SUCCEEDED, 6, {6}),
  };
  for (const auto& change : changes) {
    ASSERT_EQ(backend_.emit(change), 1);
    ASSERT_TRUE(reader->Read(&event));
    EXPECT_EQ(event.job().state(), change.job().state());
    EXPECT_EQ(event.job().revision(), change.job().revision());
    EXPECT_EQ(sample_revisions(event), sample_revisions(change));
  }
  EXPECT_FALSE(reader->Read(&event));  // ended at the terminal state
  EXPECT_TRUE(reader->Finish().ok());
  EXPECT_TRUE(backend_.wait_unsubscribed(1));
  EXPECT_EQ(backend_.cancels(), 0);
}

TEST_F(ServiceAdapter, ASlowWatcherGetsTheNewestStateWithEverySampleAndTheTerminalEvent) {
  // A first event larger than the client's flow-control window: its write
  // stays in flight until the client reads, and every change meanwhile
  // must wait behind it.
  v1::JobEvent current = event_of("job-000001", v1::RUNNING, 1, {1});
  current.mutable_job()->set_name(std::string(1 << 20, 'x'));
  backend_.set_current(current);
  auto client = stub();
  grpc::ClientContext context;
  set_deadline(context);
  v1::WatchJobRequest request;
  request.set_job_id("job-000001");
  auto reader = client->WatchJob(&context, request);
  ASSERT_TRUE(backend_.wait_subscribed(1));

  std::vector<std::int64_t> emitted_samples;
  for (std::int64_t revision = 2; revision <= 20; ++revision) {
    ASSERT_EQ(backend_.emit(event_of("job-000001", v1::RUNNING, revision, {revision})), 1);
    emitted_samples.push_back(revision);
  }
  ASSERT_EQ(backend_.emit(event_of("job-000001", v1::SUCCEEDED, 21, {21})), 1);
  emitted_samples.push_back(21);

  std::vector<v1::JobEvent> events;
  v1::JobEvent event;
  while (reader->Read(&event)) events.push_back(event);
  ASSERT_TRUE(reader->Finish().ok());
  // The first event, then one: the newest state with every sample, in order.
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].job().revision(), 1);
  EXPECT_EQ(events[0].job().name().size(), std::size_t{1} << 20);
  EXPECT_EQ(events[1].job().state(), v1::SUCCEEDED);
  EXPECT_EQ(events[1].job().revision(), 21);
  EXPECT_EQ(sample_revisions(events[1]), emitted_samples);
  EXPECT_TRUE(backend_.wait_unsubscribed(1));
  EXPECT_EQ(backend_.cancels(), 0);
}

TEST_F(ServiceAdapter, AWatcherThatLeavesUnsubscribesAndTheJobIsNotCancelled) {
  backend_.set_current(event_of("job-000001", v1::RUNNING, 1));
  auto client = stub();
  {
    grpc::ClientContext context;
    set_deadline(context);
    v1::WatchJobRequest request;
    request.set_job_id("job-000001");
    auto reader = client->WatchJob(&context, request);
    v1::JobEvent event;
    ASSERT_TRUE(reader->Read(&event));
    context.TryCancel();  // the client goes away mid-stream
    while (reader->Read(&event)) {
    }
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  }
  ASSERT_TRUE(backend_.wait_unsubscribed(1));
  EXPECT_EQ(backend_.open_subscriptions(), 0);
  EXPECT_EQ(backend_.emit(event_of("job-000001", v1::RUNNING, 2)), 0);  // nobody is told any more

  // Leaving while a write is in flight (a first event the client never
  // reads) ends the same way.
  v1::JobEvent large = event_of("job-000002", v1::RUNNING, 1);
  large.mutable_job()->set_name(std::string(1 << 20, 'x'));
  backend_.set_current(large);
  {
    grpc::ClientContext context;
    set_deadline(context);
    v1::WatchJobRequest request;
    request.set_job_id("job-000002");
    auto reader = client->WatchJob(&context, request);
    ASSERT_TRUE(backend_.wait_subscribed(2));
    context.TryCancel();
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  }
  ASSERT_TRUE(backend_.wait_unsubscribed(2));
  EXPECT_EQ(backend_.open_subscriptions(), 0);
  EXPECT_EQ(backend_.cancels(), 0);
}

TEST_F(ServiceAdapter, ShutdownEndsAnOpenWatchWithUnavailable) {
  backend_.set_current(event_of("job-000001", v1::RUNNING, 1));
  auto client = stub();
  grpc::ClientContext context;
  set_deadline(context);
  v1::WatchJobRequest request;
  request.set_job_id("job-000001");
  auto reader = client->WatchJob(&context, request);
  v1::JobEvent event;
  ASSERT_TRUE(reader->Read(&event));
  service_.stop_streams();
  EXPECT_FALSE(reader->Read(&event));
  const grpc::Status status = reader->Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(status.error_message(), "the server is shutting down");
  EXPECT_TRUE(backend_.wait_unsubscribed(1));
  EXPECT_EQ(backend_.cancels(), 0);
}

TEST_F(ServiceAdapter, DownloadSendsTheResultFileInChunksAndRefusesOversizedChunks) {
  test_support::TempDir dir("sonodem-adapter");
  std::string bytes(200'000, '\0');
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<char>((i * 7919) % 251);
  std::ofstream(dir.path / "r.h5", std::ios::binary) << bytes;
  backend_.set_result_file(dir.path / "r.h5");
  auto client = stub();

  std::vector<v1::FileChunk> chunks;
  ASSERT_TRUE(download_status(*client, "job-000001", 64 * 1024, &chunks).ok());
  ASSERT_EQ(chunks.size(), 4u);  // 3 x 64 KiB and the rest
  std::string received;
  for (const auto& c : chunks) {
    EXPECT_EQ(c.offset(), received.size());
    EXPECT_EQ(c.total_bytes(), bytes.size());
    received += c.data();
  }
  EXPECT_EQ(received, bytes);

  const grpc::Status too_big = download_status(*client, "job-000001", 5u << 20);
  EXPECT_EQ(too_big.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  v1::ErrorDetails details;
  ASSERT_TRUE(details.ParseFromString(too_big.error_details()));
  ASSERT_EQ(details.field_violations_size(), 1);
  EXPECT_EQ(details.field_violations(0).field(), "chunk_bytes");

  std::ofstream(dir.path / "empty.h5", std::ios::binary).flush();
  backend_.set_result_file(dir.path / "empty.h5");
  chunks.clear();
  EXPECT_TRUE(download_status(*client, "job-000001", 0, &chunks).ok());
  EXPECT_TRUE(chunks.empty());
}

}  // namespace
}  // namespace sonodem::test_support
