#include "service/job_manager.hpp"

#include <fmt/format.h>
#include <google/protobuf/util/time_util.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <fstream>
#include <cstring>

#include "io/attempt_file.hpp"
#include "io/cost_estimate_codec.hpp"
#include "io/job_execution.hpp"
#include "io/job_runner_protocol.hpp"
#include "io/job_trace.hpp"
#include "io/scene_codec.hpp"
#include "io/sweep.hpp"
#include "plan/cost_estimate.hpp"
#include "plan/expected_error.hpp"
#include "service/child_process_executor.hpp"
#include "service/in_process_executor.hpp"
#include "store/id_high_water.hpp"

namespace sonodem::service {
namespace {

using Clock = std::chrono::steady_clock;
using store::JobState;

// Progress reaches SQLite at most this often; watchers get every sample.
constexpr auto kProgressPersistInterval = std::chrono::seconds(1);
constexpr std::size_t kRecentlyFinishedKept = 64;
constexpr int kDefaultPageSize = 50;
constexpr int kMaxPageSize = 1000;

std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

void set_time(google::protobuf::Timestamp* ts, std::int64_t ms) {
  *ts = google::protobuf::util::TimeUtil::MillisecondsToTimestamp(ms);
}

std::string error_blob(ErrorCode code, const std::string& message,
                       std::optional<double> sim_time_s = std::nullopt) {
  v1::ErrorStatus e;
  e.set_code(static_cast<int>(code));
  e.set_message(message);
  if (sim_time_s) e.set_sim_time_s(*sim_time_s);
  return e.SerializeAsString();
}

// The run's report, kept in the store as a partial Job message.
std::string report_blob(const RunReport& report) {
  v1::Job partial;
  for (const auto& e : report.effects) partial.add_effects(e);
  for (const auto& w : report.warnings) partial.add_warnings(w);
  for (const auto& [k, v] : report.stage_wall_time_s) (*partial.mutable_stage_wall_time_s())[k] = v;
  for (const auto& [k, v] : report.summary) (*partial.mutable_summary())[k] = v;
  return partial.SerializeAsString();
}

bool is_terminal(v1::JobState s) {
  return s == v1::SUCCEEDED || s == v1::FAILED || s == v1::CANCELLED;
}

}  // namespace

JobManager::JobManager(ManagerOptions options)
    : options_(std::move(options)),
      data_dir_lock_(options_.data_dir),
      store_((std::filesystem::create_directories(options_.data_dir), options_.data_dir / "jobs.sqlite")),
      scene_cache_(options_.scene_cache_bytes) {
  guard_store();
  if (options_.acoustic_cache_bytes > 0) {
    acoustic_cache_ = std::make_unique<io::AcousticCacheDirectory>(options_.data_dir / "acoustic-cache",
                                                                   options_.acoustic_cache_bytes);
  }
  if (!options_.job_executable.empty()) {
    executor_ = std::make_unique<ChildProcessExecutor>(
        options_.job_executable, ChildProcessLimits{options_.job_memory_limit_bytes, options_.job_wall_limit_s,
                           // The kernel's backstop, with room: a job uses at most its threads' time.
                           options_.job_wall_limit_s * std::max(1, options_.threads_per_job) * 1.25 + 60.0},
        options_.threads_per_job, acoustic_cache_ ? acoustic_cache_->directory() : std::filesystem::path{},
        options_.acoustic_cache_bytes);
  } else {
    executor_ = std::make_unique<InProcessExecutor>(acoustic_cache_.get());
  }
}

JobManager::~JobManager() { drain(std::chrono::milliseconds(0)); }

void JobManager::start() {
  check_store_at_start();
  drop_leftover_attempts();
  ensure_store_reserve();
  if (!health_.holds(StoreHealth::Condition::kStoreDamaged)) recover_interrupted();
  std::lock_guard lock(mutex_);
  for (int i = 0; i < options_.workers; ++i) workers_.emplace_back([this, i] { worker_loop(i); });
}

bool JobManager::draining() const {
  std::lock_guard lock(mutex_);
  return draining_;
}

std::size_t JobManager::running_count() {
  std::lock_guard lock(mutex_);
  return std::count_if(live_.begin(), live_.end(),
                       [](const auto& kv) { return !is_terminal(kv.second.job.state()); });
}

// ---- requests ----------------------------------------------------------

void JobManager::check_request_id(const std::string& request_id) {
  if (request_id.size() > 256) {
    throw ServiceError(ErrorCode::kInvalidArgument,
                       fmt::format("request_id is {} characters long; at most 256", request_id.size()),
                       {{"request_id", request_id.substr(0, 32) + "...", "<= 256 characters", ""}});
  }
}

// Admission's per-job limits (ManagerOptions::job_limits), before anything
// is stored: a job the server could never hold is refused, not queued.
void JobManager::check_job_limits_or_throw(const CostEstimate& estimate, const std::string& what) const {
  const FieldViolations over = check_job_limits(estimate, options_.job_limits);
  if (over.empty()) return;
  throw ServiceError(ErrorCode::kResourceExhausted,
                     fmt::format("{}the job is over this server's per-job limits:\n{}", what, io::describe(over)),
                     over);
}

// Per-user quota of queued jobs (sweep parents occupy no place of their
// own: their children do). Checked before an insert; like the global
// --max-queue, two submits at once may both pass (the store takes each
// insert alone), so a user can go over by the number of concurrent submits.
void JobManager::check_user_quota(const Caller& caller, std::int64_t adding) {
  if (options_.max_queued_per_user <= 0) return;
  const auto queued = store_.count({JobState::kQueued}, caller.user, /*runnable_only=*/true);
  if (queued + adding > options_.max_queued_per_user) {
    throw ServiceError(ErrorCode::kResourceExhausted,
                       fmt::format("user '{}' has {} queued jobs and this adds {}: over the quota of {} "
                                   "queued jobs per user (--max-queued-per-user); try again when some "
                                   "have started",
                                   caller.user, queued, adding, options_.max_queued_per_user));
  }
}

v1::SubmitJobResponse JobManager::submit(const Caller& caller, const v1::SubmitJobRequest& original) {
  if (draining()) throw ServiceError(ErrorCode::kUnavailable, "the server is shutting down");
  // A pulse from another job's results becomes the table it names first,
  // so the stored scene never depends on that job again.
  v1::SubmitJobRequest request = original;
  const io::JobResultLocator locate = [this, &caller](const std::string& job_id,
                                                      std::string& why) -> std::optional<std::filesystem::path> {
    const auto record = store_.get(job_id);
    if (!record || !caller.may_see(record->owner)) {  // another user's results are not there for this one
      why = "no such job";
      return std::nullopt;
    }
    if (record->state != JobState::kSucceeded || record->result_file.empty()) {
      why = fmt::format("{} has not succeeded", job_id);
      return std::nullopt;
    }
    return options_.data_dir / record->result_file;
  };
  if (const auto problem = io::resolve_job_trace(*request.mutable_scene(), locate, /*allow_result_file=*/false)) {
    throw ServiceError(ErrorCode::kInvalidArgument, fmt::format("invalid scene: {}", io::describe({*problem})),
                       {*problem});
  }
  if (io::has_sweep(request.scene(), request.sweep())) return submit_sweep(caller, request);
  // Admission: the one validation of this scene. What is stored is its
  // canonical form (every default explicit), and the parsed copy goes to
  // the scene cache, so neither GetJob nor the worker parses or prepares
  // it again.
  io::PreparedScene prepared = io::prepare(request.scene());
  if (!prepared.violations.empty()) {
    throw ServiceError(ErrorCode::kInvalidArgument,
                       fmt::format("invalid scene: {} problem(s):\n{}", prepared.violations.size(),
                                   io::describe(prepared.violations)),
                       prepared.violations);
  }
  const CostEstimate estimate = estimate_cost(prepared.resolved, options_.threads_per_job);
  check_job_limits_or_throw(estimate, "");
  v1::SubmitJobResponse response;
  *response.mutable_validated_scene() = prepared.validated;
  *response.mutable_cost_estimate() = io::to_proto(estimate, expected_errors(prepared.resolved));
  if (request.validate_only()) return response;

  check_request_id(request.request_id());
  auto existing = request.request_id().empty() ? std::nullopt
                                                : store_.find_by_request_id(request.request_id(), caller.user);
  if (!existing) {
    refuse_if_read_only();
    check_user_quota(caller, 1);
    if (store_.count({JobState::kQueued}) >= options_.max_queued) {
      throw ServiceError(ErrorCode::kResourceExhausted,
                         fmt::format("the queue is full ({} jobs waiting); try again later",
                                     options_.max_queued));
    }
    // Cached before the row exists, so no worker can claim it uncached.
    scene_cache_.put(prepared.canonical_json, prepared.validated);
    auto inserted = store_.insert_queued({request.scene().name(), request.request_id(),
                                          prepared.canonical_json, now_ms(), caller.user});
    if (inserted.inserted) {
      {
        std::lock_guard lock(mutex_);
        ++work_epoch_;
      }
      work_.notify_one();
      *response.mutable_job() = to_job(inserted.job, true, /*live_state=*/false);
      return response;
    }
    existing = inserted.job;  // lost a race with the same request_id
  }
  if (existing->scene_json != prepared.canonical_json) {
    throw ServiceError(ErrorCode::kAlreadyExists,
                       fmt::format("request_id '{}' was used for job {} with a different scene",
                                   request.request_id(), existing->id));
  }
  scene_cache_.put(prepared.canonical_json, prepared.validated);  // the same text: the same scene
  response.set_deduplicated(true);
  *response.mutable_job() = to_job(*existing, true);
  return response;
}

// A sweep: the parent (the base scene with its sweep, which runs nothing)
// and one child per combination, stored in one transaction.
v1::SubmitJobResponse JobManager::submit_sweep(const Caller& caller, const v1::SubmitJobRequest& request) {
  const io::SweepPlan plan = io::plan_sweep(request.scene(), request.sweep(), "request.sweep");
  if (!plan.violations.empty()) {
    throw ServiceError(ErrorCode::kInvalidArgument,
                       fmt::format("invalid sweep: {} problem(s):\n{}", plan.violations.size(),
                                   io::describe(plan.violations)),
                       plan.violations);
  }
  const v1::Scene parent_scene = io::scene_with_sweep(plan);
  const std::string parent_json = io::scene_to_json(parent_scene, /*pretty=*/false);
  v1::SubmitJobResponse response;
  *response.mutable_validated_scene() = parent_scene;
  for (std::size_t i = 0; i < plan.children.size(); ++i) {
    const auto& child = plan.children[i];
    const CostEstimate estimate = estimate_cost(child.prepared.resolved, options_.threads_per_job);
    check_job_limits_or_throw(estimate, fmt::format("sweep child {}: ", i + 1));
    io::accumulate(*response.mutable_cost_estimate(), io::to_proto(estimate, expected_errors(child.prepared.resolved)));
  }
  if (request.validate_only()) return response;

  check_request_id(request.request_id());
  auto existing = request.request_id().empty() ? std::nullopt
                                                : store_.find_by_request_id(request.request_id(), caller.user);
  if (!existing) {
    refuse_if_read_only();
    check_user_quota(caller, static_cast<std::int64_t>(plan.children.size()));
    const auto queued = store_.count({JobState::kQueued});
    if (queued + static_cast<std::int64_t>(plan.children.size()) > options_.max_queued) {
      throw ServiceError(ErrorCode::kResourceExhausted,
                         fmt::format("the queue cannot take a sweep of {} jobs ({} of {} places taken); try "
                                     "again later",
                                     plan.children.size(), queued, options_.max_queued));
    }
    const std::int64_t now = now_ms();
    std::vector<store::NewSweepChild> children;
    children.reserve(plan.children.size());
    for (const auto& child : plan.children) {
      v1::Job point;  // the child's swept values, kept as a partial Job like the report
      for (const auto& v : child.point) *point.add_sweep_point() = v;
      children.push_back({{request.scene().name(), "", child.prepared.canonical_json, now, caller.user},
                          point.SerializeAsString()});
    }
    // Cached before the rows exist, so no worker can claim a child uncached.
    scene_cache_.put(parent_json, parent_scene);
    for (const auto& child : plan.children) scene_cache_.put(child.prepared.canonical_json, child.prepared.validated);
    auto inserted = store_.insert_sweep({request.scene().name(), request.request_id(), parent_json, now, caller.user},
                                        children);
    if (inserted.inserted) {
      {
        std::lock_guard lock(mutex_);
        ++work_epoch_;
      }
      work_.notify_all();  // one child per idle worker
      *response.mutable_job() = to_job(inserted.parent, true);
      return response;
    }
    existing = inserted.parent;  // lost a race with the same request_id
  }
  if (existing->scene_json != parent_json) {
    throw ServiceError(ErrorCode::kAlreadyExists,
                       fmt::format("request_id '{}' was used for job {} with a different scene or sweep",
                                   request.request_id(), existing->id));
  }
  scene_cache_.put(parent_json, parent_scene);
  response.set_deduplicated(true);
  *response.mutable_job() = to_job(*existing, true);
  return response;
}

store::JobRecord JobManager::must_get(const std::string& job_id) {
  auto record = store_.get(job_id);
  if (!record) throw ServiceError(ErrorCode::kNotFound, fmt::format("no job '{}'", job_id));
  return *record;
}

// Another user's job reads exactly like a missing one: NOT_FOUND with the
// same message, so a caller learns nothing of other users' jobs.
store::JobRecord JobManager::must_get(const Caller& caller, const std::string& job_id) {
  auto record = store_.get(job_id);
  if (!record || !caller.may_see(record->owner)) {
    throw ServiceError(ErrorCode::kNotFound, fmt::format("no job '{}'", job_id));
  }
  return *record;
}

v1::Job JobManager::get(const Caller& caller, const std::string& job_id) {
  return to_job(must_get(caller, job_id), true);
}

v1::ListJobsResponse JobManager::list(const Caller& caller, const v1::ListJobsRequest& request) {
  int page_size = request.page_size() == 0 ? kDefaultPageSize : request.page_size();
  if (page_size < 0 || page_size > kMaxPageSize) {
    throw ServiceError(ErrorCode::kInvalidArgument,
                       fmt::format("page_size = {}: valid [1, {}]", page_size, kMaxPageSize),
                       {{"page_size", std::to_string(page_size), fmt::format("[1, {}]", kMaxPageSize), ""}});
  }
  std::int64_t before_seq = 0;
  if (!request.page_token().empty()) {
    const auto& t = request.page_token();
    auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), before_seq);
    if (ec != std::errc() || ptr != t.data() + t.size() || before_seq <= 0) {
      throw ServiceError(ErrorCode::kInvalidArgument, fmt::format("page_token '{}' is not one this server gave", t),
                         {{"page_token", t, "a next_page_token from ListJobs", ""}});
    }
  }
  std::vector<JobState> states;
  for (int s : request.states()) {
    if (s < v1::QUEUED || s > v1::CANCELLED) {
      throw ServiceError(ErrorCode::kInvalidArgument, fmt::format("unknown job state {}", s),
                         {{"states", std::to_string(s), "QUEUED .. CANCELLED", ""}});
    }
    states.push_back(static_cast<JobState>(s));
  }
  // One row more than asked tells whether another page follows.
  auto rows = store_.list(states, before_seq, page_size + 1,
                          caller.admin ? std::nullopt : std::optional<std::string>(caller.user));
  v1::ListJobsResponse response;
  const bool more = static_cast<int>(rows.size()) > page_size;
  if (more) rows.resize(page_size);
  for (const auto& r : rows) *response.add_jobs() = to_job(r, false);
  if (more) response.set_next_page_token(std::to_string(rows.back().seq));
  return response;
}

v1::Job JobManager::cancel(const Caller& caller, const std::string& job_id) {
  // Retried because a worker may claim or finish the job between our read
  // and our compare-and-set.
  for (int attempt = 0; attempt < 8; ++attempt) {
    const auto record = must_get(caller, job_id);
    if (record.is_sweep) return cancel_sweep(record);
    switch (record.state) {
      case JobState::kQueued: {
        store::TransitionFields f;
        f.end_time_ms = now_ms();
        f.error_blob = error_blob(ErrorCode::kCancelled, "cancelled before it started");
        if (auto r = store_.transition(job_id, {JobState::kQueued}, JobState::kCancelled, f)) {
          publish_change(*r);
          return to_job(*r, true);
        }
        continue;
      }
      case JobState::kRunning: {
        auto r = store_.transition(job_id, {JobState::kRunning}, JobState::kCancelling);
        if (!r) continue;
        {
          std::lock_guard lock(mutex_);
          if (auto it = live_.find(job_id); it != live_.end()) {
            it->second.job.set_state(v1::CANCELLING);
            it->second.job.set_revision(std::max(it->second.job.revision() + 1, r->revision));
            if (it->second.control) it->second.control->request_stop();
          }
        }
        publish_change(*r);
        return to_job(*r, true);
      }
      case JobState::kCancelling:
      case JobState::kCancelled:
        return to_job(record, true);
      case JobState::kSucceeded:
      case JobState::kFailed:
        throw ServiceError(ErrorCode::kFailedPrecondition,
                           fmt::format("job {} has already ended ({}); nothing to cancel", job_id,
                                       v1::JobState_Name(static_cast<v1::JobState>(record.state))));
    }
  }
  throw ServiceError(ErrorCode::kAborted, fmt::format("job {} kept changing state; try again", job_id));
}

// Cancelling a sweep cancels every child that has not ended, in one store
// transaction; running children are then told to stop, and the parent is
// CANCELLED once the last of them has.
v1::Job JobManager::cancel_sweep(const store::JobRecord& record) {
  if (record.state == JobState::kSucceeded || record.state == JobState::kFailed) {
    throw ServiceError(ErrorCode::kFailedPrecondition,
                       fmt::format("sweep {} has already ended ({}); nothing to cancel", record.id,
                                   v1::JobState_Name(static_cast<v1::JobState>(record.state))));
  }
  auto result = store_.cancel_sweep(
      record.id, now_ms(),
      error_blob(ErrorCode::kCancelled, fmt::format("cancelled with its sweep {} before it started", record.id)),
      error_blob(ErrorCode::kCancelled, "cancelled (with every child that had not ended)"));
  if (!result) throw ServiceError(ErrorCode::kNotFound, fmt::format("no job '{}'", record.id));
  stop_running(result->stopping);
  v1::Job parent = to_job(result->parent, true);
  // Every child that had not ended changed: queued ones are CANCELLED,
  // running ones CANCELLING.
  for (const auto& child : parent.child_job_ids()) publish(child);
  publish(parent.id());
  return parent;
}

void JobManager::stop_running(const std::vector<std::string>& ids) {
  std::lock_guard lock(mutex_);
  for (const auto& id : ids) {
    auto it = live_.find(id);
    if (it == live_.end()) continue;  // not started yet: run_job sees CANCELLING in the store
    it->second.job.set_state(v1::CANCELLING);
    it->second.job.set_revision(it->second.job.revision() + 1);
    if (it->second.control) it->second.control->request_stop();
  }
}

// ---- watching ----------------------------------------------------------

v1::JobEvent JobManager::make_event_locked(const v1::Job& job, const std::deque<v1::Progress>* samples,
                                           std::int64_t since_revision) {
  v1::JobEvent event;
  *event.mutable_job() = job;
  event.mutable_job()->clear_scene();
  if (samples) {
    for (const auto& s : *samples) {
      if (s.revision() > since_revision) *event.add_samples() = s;
    }
  }
  return event;
}

v1::JobEvent JobManager::current_event(const std::string& job_id, std::int64_t since_revision) {
  {
    std::lock_guard lock(mutex_);
    if (auto it = live_.find(job_id); it != live_.end()) {
      return make_event_locked(it->second.job, &it->second.samples, since_revision);
    }
  }
  const v1::Job job = to_job(must_get(job_id), false);
  std::lock_guard lock(mutex_);
  return make_event_locked(job, nullptr, since_revision);
}

std::unique_ptr<Subscription> JobManager::subscribe(const Caller& caller, const std::string& job_id,
                                                    std::int64_t since_revision, JobEventCallback callback) {
  must_get(caller, job_id);  // NOT_FOUND for another user's job, before anything is sent
  return subscriptions_->subscribe(job_id, since_revision, std::move(callback),
                                   [this, &job_id](std::int64_t since) { return current_event(job_id, since); });
}

void JobManager::publish(const std::string& job_id) {
  subscriptions_->publish(job_id, [this, &job_id](std::int64_t since) { return current_event(job_id, since); });
}

void JobManager::publish_change(const store::JobRecord& record) {
  publish(record.id);
  if (!record.parent_job_id.empty()) publish(record.parent_job_id);
}

// ---- results -----------------------------------------------------------

std::filesystem::path JobManager::result_path(const Caller& caller, const std::string& job_id) {
  const auto record = must_get(caller, job_id);
  if (record.is_sweep) {
    std::string ids;
    for (const auto& c : store_.children(job_id)) ids += (ids.empty() ? "" : ", ") + c.id;
    throw ServiceError(ErrorCode::kNotFound,
                       fmt::format("job {} is a sweep and has no result file of its own; its children "
                                   "have theirs: {}",
                                   job_id, ids));
  }
  if (!store::is_terminal(record.state)) {
    throw ServiceError(ErrorCode::kFailedPrecondition,
                       fmt::format("job {} is {}; results can be read once it has ended (watch it "
                                   "for live values)",
                                   job_id, v1::JobState_Name(static_cast<v1::JobState>(record.state))));
  }
  auto path = options_.data_dir / record.result_file;
  if (record.result_file.empty() || !std::filesystem::exists(path)) {
    throw ServiceError(ErrorCode::kNotFound, fmt::format("job {} produced no result file", job_id));
  }
  return path;
}

// ---- workers -----------------------------------------------------------

void JobManager::worker_loop(int /*index*/) {
  while (true) {
    {
      std::unique_lock lock(mutex_);
      if (stop_workers_ || draining_) return;
    }
    std::optional<store::JobRecord> claimed;
    try {
      if (ready_to_claim()) claimed = store_.claim_next(now_ms(), options_.max_running_per_user);
    } catch (const std::exception& e) {
      fmt::print(stderr, "sonodem-server: claim failed: {}\n", e.what());
    }
    if (!claimed) {
      std::unique_lock lock(mutex_);
      // Polls too, so jobs queued by another process on the same store run.
      const std::uint64_t epoch = work_epoch_;
      work_.wait_for(lock, std::chrono::seconds(1),
                     [&] { return stop_workers_ || draining_ || work_epoch_ != epoch; });
      continue;
    }
    try {
      run_job(*claimed);
    } catch (const std::exception& e) {
      // The last line of defence (run_job handles the store's failures
      // itself): the worker and the server go on; the store still has the
      // job RUNNING, so the next start's recovery runs it again.
      fmt::print(stderr, "sonodem-server: {} left unfinished: {}\n", claimed->id, e.what());
      std::lock_guard lock(mutex_);
      live_.erase(claimed->id);
    }
  }
}

void JobManager::run_job(const store::JobRecord& record) {
  auto control = std::make_shared<RunControl>();
  control->progress_interval_s = 0.1;
  control->threads = options_.threads_per_job;
  const std::string id = record.id;
  {
    LiveJob live;
    live.job = to_job(record, false);  // locks mutex_ itself
    live.control = control;
    std::lock_guard lock(mutex_);
    // A drain that began between the claim and here saw no live job to
    // stop, and maybe nothing running to wait for: without this the job
    // would run to its end while the drain joins this worker (a SIGTERM
    // just after a claim then took as long as the job). It is stopped at
    // once and re-queued, like every job a drain stops.
    if (draining_) {
      live.stopped_for_drain = true;
      control->request_stop();
    }
    live_[id] = std::move(live);
  }
  // A cancel between the claim and the line above (a sweep's cancel, say)
  // found no live job to stop: the store has it CANCELLING.
  std::optional<store::JobRecord> now;
  try {
    now = store_.get(id);
  } catch (const store::StoreError& e) {
    fmt::print(stderr, "sonodem-server: {}: cancel check failed: {}\n", id, e.what());
  }
  if (now && now->state == JobState::kCancelling) {
    std::lock_guard lock(mutex_);
    live_[id].job.set_state(v1::CANCELLING);
    control->request_stop();
  }
  publish_change(record);  // claimed: RUNNING, and a sweep parent follows
  control->on_progress = [this, id](const ProgressSample& s) { on_progress(id, s); };

  // The stored scene is the canonical one admission validated: it is read
  // back from the scene cache (parsed once from the row), never prepared
  // from the request again. A row that does not decode, or decodes to a
  // scene that is not runnable (changed outside the server), fails this job
  // alone with DATA_LOSS before any process starts. The job's process then
  // restores the scene once more to run it (restore_prepared: a
  // millisecond, against a run's seconds; a plain Scene cannot cross the
  // pipe).
  bool unreadable_row = false;
  const auto attempt_file = io::attempt_path(options_.data_dir / record.result_file, record.attempts);
  io::JobOutcome outcome = [&] {
    const SceneCache::Entry stored = scene_cache_.get(record.scene_json);
    if (!stored.scene) {
      unreadable_row = true;
      return io::JobOutcome::failed(fmt::format(
          "the stored scene of {} could not be decoded (the job store row is damaged or was changed "
          "outside the server), so it was not run: {}",
          id, stored.error));
    }
    const io::PreparedScene prepared = io::restore_prepared(*stored.scene);
    if (!prepared.violations.empty()) {
      unreadable_row = true;
      return io::JobOutcome::failed(fmt::format("the stored scene of {} is not a runnable scene: {}", id,
                                                io::describe(prepared.violations)));
    }
    return executor_->run({id, stored.scene.get(), attempt_file,
                           options_.job_limits.output_bytes},
                          *control);
  }();
  // The attempt's file becomes the result file once the attempt has ended
  // (io/attempt_file.hpp); a drained attempt runs again from the start, and
  // one that ran out of disk left a file no reader should be given.
  bool disk_full = false;
  if (outcome.ending == io::JobOutcome::Ending::kError) {
    if (auto why = disk_full_failure(outcome.error)) {
      outcome = io::JobOutcome::failed(*why);
      disk_full = true;
    }
  }
  bool drained = false;
  if (outcome.ending == io::JobOutcome::Ending::kCancelled) {
    std::lock_guard lock(mutex_);
    drained = live_[id].stopped_for_drain;
  }
  if (drained || disk_full) {
    io::drop_attempt(attempt_file);
  } else if (std::filesystem::exists(attempt_file)) {
    try {
      io::publish_attempt(attempt_file, options_.data_dir / record.result_file);
    } catch (const std::exception& e) {
      io::drop_attempt(attempt_file);
      const auto why = disk_full_failure(e.what());
      disk_full = why.has_value();
      outcome = io::JobOutcome::failed(
          why ? *why : fmt::format("the result file could not be put in place: {}", e.what()));
    }
  }

  store::TransitionFields end;
  JobState final_state = JobState::kSucceeded;
  bool requeue = false;
  switch (outcome.ending) {
    case io::JobOutcome::Ending::kSucceeded:
      end.report_blob = report_blob(outcome.report);
      break;
    case io::JobOutcome::Ending::kCancelled: {
      end.report_blob = report_blob(outcome.report);
      std::lock_guard lock(mutex_);
      requeue = live_[id].stopped_for_drain;
      final_state = requeue ? JobState::kQueued : JobState::kCancelled;
      if (!requeue) {
        end.error_blob = error_blob(ErrorCode::kCancelled, "cancelled while running", outcome.report.sim_time_reached_s);
      }
      break;
    }
    case io::JobOutcome::Ending::kSolverFailed:
      final_state = JobState::kFailed;
      end.error_blob = error_blob(ErrorCode::kAborted, outcome.error, outcome.error_sim_time_s);
      // What ran until the failure (effects, warnings, the stages' summaries)
      // stays on the job, as it does in the result file.
      end.report_blob = report_blob(outcome.report);
      break;
    case io::JobOutcome::Ending::kError:
      final_state = JobState::kFailed;
      end.error_blob = error_blob(disk_full             ? ErrorCode::kResourceExhausted
                                  : unreadable_row      ? ErrorCode::kDataLoss
                                  : outcome.over_limit ? ErrorCode::kResourceExhausted
                                                       : ErrorCode::kInternal,
                                  outcome.error);
      // What ran until a limit stopped it stays on the job.
      if (outcome.over_limit) end.report_blob = report_blob(outcome.report);
      break;
  }

  // The outcome reaches the store before anyone is told. While the store
  // cannot be written (a full disk) the worker waits and tries again, the
  // job staying RUNNING; a stop gives up, and as the store still has the
  // job RUNNING the next start's recovery runs it again.
  std::optional<store::JobRecord> final_record;
  for (bool logged = false;;) {
    try {
      final_record = [&]() -> std::optional<store::JobRecord> {
        // Persist the last progress first, so the store's revision is at least
        // what watchers saw; the transition then moves past it.
        {
          std::int64_t revision;
          std::string progress;
          {
            std::lock_guard lock(mutex_);
            revision = live_[id].job.revision();
            progress = live_[id].job.progress().SerializeAsString();
          }
          store_.update_progress(id, revision, progress);
        }
        if (requeue) {
          end.attempts = std::max(0, record.attempts - 1);  // a drain is not the job's fault
        } else {
          end.end_time_ms = now_ms();
        }
        std::optional<store::JobRecord> stored;
        if (requeue) {
          // Back to the queue only if nobody asked to cancel it meanwhile (a
          // CANCELLING job must not run again); that cancel then stands.
          stored = store_.transition(id, {JobState::kRunning}, JobState::kQueued, end);
          if (!stored) {
            store::TransitionFields cancelled;
            cancelled.report_blob = end.report_blob;
            cancelled.end_time_ms = now_ms();
            cancelled.error_blob = error_blob(ErrorCode::kCancelled, "cancelled while running");
            stored = store_.transition(id, {JobState::kCancelling}, JobState::kCancelled, cancelled);
          }
        } else {
          stored = store_.transition(id, {JobState::kRunning, JobState::kCancelling}, final_state, end);
        }
        if (!stored) stored = store_.get(id);
        return stored;
      }();
      break;
    } catch (const store::StoreError& e) {
      // A full disk: the space kept back for this moment lets the end be
      // stored at once, instead of the job waiting for someone to free space.
      if (e.kind() == store::StoreError::Kind::kDiskFull && release_store_reserve(id)) continue;
      if (!logged) fmt::print(stderr, "sonodem-server: {} ended but its end cannot be stored yet: {}\n", id, e.what());
      logged = true;
      std::unique_lock lock(mutex_);
      if (stop_workers_) {
        live_.erase(id);
        return;
      }
      work_.wait_for(lock, std::chrono::seconds(1), [&] { return stop_workers_; });
    }
  }
  finish_live(id, *final_record);
}

void JobManager::finish_live(const std::string& id, const store::JobRecord& final_record) {
  v1::Job job = to_job(final_record, false);
  {
    std::lock_guard lock(mutex_);
    auto& live = live_[id];
    live.job = job;
    live.control.reset();
    recently_finished_.push_back(id);
    // Finished jobs stay in memory a while so watchers get their last samples.
    while (recently_finished_.size() > kRecentlyFinishedKept) {
      live_.erase(recently_finished_.front());
      recently_finished_.pop_front();
    }
  }
  publish_change(final_record);
}

void JobManager::on_progress(const std::string& id, const ProgressSample& s) {
  std::optional<std::pair<std::int64_t, std::string>> persist;
  {
    std::lock_guard lock(mutex_);
    auto it = live_.find(id);
    if (it == live_.end()) return;
    LiveJob& live = it->second;
    v1::Progress p = io::progress_to_proto(s);
    live.job.set_revision(live.job.revision() + 1);
    p.set_revision(live.job.revision());
    *live.job.mutable_progress() = p;
    live.samples.push_back(std::move(p));
    while (live.samples.size() > options_.samples_kept) live.samples.pop_front();
    const auto now = Clock::now();
    if (now - live.last_persist >= kProgressPersistInterval) {
      live.last_persist = now;
      persist.emplace(live.job.revision(), live.job.progress().SerializeAsString());
    }
  }
  publish(id);
  if (persist) {
    try {
      store_.update_progress(id, persist->first, persist->second);
    } catch (const std::exception& e) {
      fmt::print(stderr, "sonodem-server: progress of {} not saved: {}\n", id, e.what());
    }
  }
}

// ---- shutdown ----------------------------------------------------------

void JobManager::drain(std::chrono::milliseconds timeout) {
  {
    std::lock_guard lock(mutex_);
    if (workers_.empty() && stop_workers_) return;
    draining_ = true;
  }
  work_.notify_all();
  const auto deadline = Clock::now() + timeout;
  while (running_count() > 0 && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  {
    std::lock_guard lock(mutex_);
    for (auto& [id, live] : live_) {
      if (live.control && !is_terminal(live.job.state())) {
        live.stopped_for_drain = live.job.state() == v1::RUNNING;
        live.control->request_stop();
      }
    }
    stop_workers_ = true;
  }
  work_.notify_all();
  for (auto& t : workers_) {
    if (t.joinable()) t.join();
  }
  workers_.clear();
}

// ---- conversion --------------------------------------------------------

void JobManager::fill_sweep(v1::Job& job, const store::JobRecord& r, bool with_table) {
  // The sweep is part of the parent's stored scene (from the scene cache:
  // a parent is read at every change of any of its children).
  if (with_table && job.has_scene()) {
    *job.mutable_sweep() = job.scene().sweep();
  } else if (const auto stored = scene_cache_.get(r.scene_json); stored.scene) {
    *job.mutable_sweep() = stored.scene->sweep();
  }
  const auto children = store_.children(r.id);
  std::vector<v1::SweepRow> rows;
  double done = 0;
  int ended = 0, running = 0, queued = 0, cancelled = 0;
  std::vector<const v1::ErrorStatus*> failures;
  std::vector<v1::Job> child_jobs;
  child_jobs.reserve(children.size());
  for (const auto& c : children) {
    job.add_child_job_ids(c.id);
    child_jobs.push_back(to_job(c, false));  // with the live state of running children
    const v1::Job& child = child_jobs.back();
    // The share of the sweep's work done: a child that succeeded counts
    // whole, any other the fraction it reached (0 if cancelled unstarted).
    done += child.state() == v1::SUCCEEDED ? 1.0 : child.progress().fraction();
    if (is_terminal(child.state())) ++ended;
    if (child.state() == v1::RUNNING || child.state() == v1::CANCELLING) ++running;
    if (child.state() == v1::QUEUED) ++queued;
    if (child.state() == v1::CANCELLED) ++cancelled;
    if (child.state() == v1::FAILED) failures.push_back(&child.error());
    if (!with_table) continue;
    v1::SweepRow row;
    row.set_job_id(child.id());
    row.set_state(child.state());
    for (const auto& v : child.sweep_point()) row.add_values(v.value());
    *row.mutable_summary() = child.summary();
    row.set_error(child.error().message());
    row.set_result_file(child.result_file());
    rows.push_back(std::move(row));
  }
  const auto n = static_cast<double>(children.size());
  v1::Progress progress;
  progress.set_fraction(children.empty() ? 1.0 : done / n);
  progress.set_stage("sweep");
  progress.set_revision(r.revision);
  auto& obs = *progress.mutable_observables();
  obs["children"] = n;
  obs["children_ended"] = ended;
  obs["children_running"] = running;
  obs["children_queued"] = queued;
  *job.mutable_progress() = std::move(progress);
  if (with_table) *job.mutable_sweep_summary() = io::make_sweep_summary(job.sweep(), std::move(rows));

  // The parent's error says which children made it fail (or end cancelled).
  if (r.error_blob.empty() && r.state == JobState::kFailed && !failures.empty()) {
    std::string which;
    for (std::size_t k = 0; k < children.size(); ++k) {
      if (child_jobs[k].state() != v1::FAILED) continue;
      which += fmt::format("{}{} ({}): {}", which.empty() ? "" : "; ", child_jobs[k].id(),
                           io::sweep_point_label(child_jobs[k].sweep_point()), child_jobs[k].error().message());
    }
    job.mutable_error()->set_code(failures.front()->code());
    job.mutable_error()->set_message(fmt::format("{} of {} children failed: {}", failures.size(), children.size(), which));
  } else if (r.error_blob.empty() && r.state == JobState::kCancelled) {
    job.mutable_error()->set_code(static_cast<int>(ErrorCode::kCancelled));
    job.mutable_error()->set_message(fmt::format("{} of {} children were cancelled", cancelled, children.size()));
  }
}

v1::Job JobManager::to_job(const store::JobRecord& r, bool with_scene, bool live_state) {
  v1::Job job;
  job.set_id(r.id);
  job.set_state(static_cast<v1::JobState>(r.state));
  job.set_revision(r.revision);
  job.set_request_id(r.request_id);
  job.set_name(r.name);
  job.set_attempts(r.attempts);
  job.set_result_file(r.result_file);
  if (r.create_time_ms) set_time(job.mutable_create_time(), r.create_time_ms);
  if (r.start_time_ms) set_time(job.mutable_start_time(), r.start_time_ms);
  if (r.end_time_ms) set_time(job.mutable_end_time(), r.end_time_ms);
  if (!r.progress_blob.empty()) job.mutable_progress()->ParseFromString(r.progress_blob);
  if (!r.error_blob.empty()) job.mutable_error()->ParseFromString(r.error_blob);
  if (!r.report_blob.empty()) {
    v1::Job partial;
    if (partial.ParseFromString(r.report_blob)) {
      *job.mutable_effects() = partial.effects();
      *job.mutable_warnings() = partial.warnings();
      *job.mutable_stage_wall_time_s() = partial.stage_wall_time_s();
      *job.mutable_summary() = partial.summary();
    }
  }
  if (with_scene) {
    // The parsed canonical scene, not a parse per call. A row whose scene
    // does not decode leaves the scene out rather than failing the whole
    // call (a worker fails such a job with the reason).
    if (const auto stored = scene_cache_.get(r.scene_json); stored.scene) *job.mutable_scene() = *stored.scene;
  }
  if (!r.parent_job_id.empty()) {
    job.set_parent_job_id(r.parent_job_id);
    v1::Job point;
    if (!r.sweep_point_blob.empty() && point.ParseFromString(r.sweep_point_blob)) {
      *job.mutable_sweep_point() = point.sweep_point();
    }
  }
  if (r.is_sweep) {
    fill_sweep(job, r, with_scene);
    return job;  // never in live_: no worker runs a parent
  }
  if (!live_state) return job;
  // While a worker runs it, memory is ahead of the store (progress).
  std::lock_guard lock(mutex_);
  if (auto it = live_.find(r.id); it != live_.end() && it->second.job.revision() > r.revision) {
    job.set_revision(it->second.job.revision());
    *job.mutable_progress() = it->second.job.progress();
    job.set_state(it->second.job.state());
  }
  return job;
}

// ---- store and disk ----------------------------------------------------

void JobManager::guard_store() {
  // Ids continue above every id this data dir has seen: the high-water file
  // (kept outside jobs.sqlite, which may be deleted) and the result files.
  const std::int64_t floor = std::max(store::read_id_high_water(options_.data_dir),
                                      store::highest_result_file_seq(options_.data_dir));
  reserved_seq_ = std::max(floor, store_.highest_seq());
  if (floor > store_.highest_seq()) pending_id_floor_ = floor;
  raise_id_floor_if_pending();
  // Called inside every insert, before its commit: a new id is recorded
  // outside the database before any client sees it. Under the store's lock.
  store_.set_id_reservation([this](std::int64_t seq) {
    if (seq <= pending_id_floor_) {
      throw store::StoreError(fmt::format("job ids up to job-{:06d} were used before this job store was "
                                          "created, and the store could not yet be told so",
                                          pending_id_floor_.load()),
                              store::StoreError::Kind::kUnwritable);
    }
    // A rolled-back insert hands its seq out again: recorded already.
    if (seq <= reserved_seq_) return;
    store::write_id_high_water(options_.data_dir, seq);
    reserved_seq_ = seq;
  });
  store_.set_write_listener([this](const std::string& error) {
    health_.set(StoreHealth::Condition::kStoreWrites,
                error.empty() ? std::string() : fmt::format("the job store cannot be written: {}", error));
  });
}

void JobManager::raise_id_floor_if_pending() {
  const std::int64_t floor = pending_id_floor_;
  if (floor == 0) return;
  try {
    store_.raise_id_floor(floor);
    pending_id_floor_ = 0;
    fmt::print(stderr, "sonodem-server: job ids continue after job-{:06d} (the job store is newer than its jobs)\n",
               floor);
  } catch (const store::StoreError& e) {
    // A read-only start (a full disk): inserts are refused until it works.
    fmt::print(stderr, "sonodem-server: could not raise the job id floor yet: {}\n", e.what());
  }
}

void JobManager::check_store_at_start() {
  std::string result;
  try {
    result = store_.quick_check();
  } catch (const store::StoreError& e) {
    result = e.what();
  }
  if (result == "ok") return;
  const std::string reason = fmt::format(
      "the job store {} failed its check (PRAGMA quick_check): {}; serving reads only, no job is started "
      "or taken (restore or remove the file)",
      (options_.data_dir / "jobs.sqlite").string(), result.substr(0, 500));
  fmt::print(stderr, "sonodem-server: {}\n", reason);
  health_.set(StoreHealth::Condition::kStoreDamaged, reason);
}

void JobManager::drop_leftover_attempts() {
  // The data dir lock is ours: no attempt is running, so every .partial was
  // left by a killed one. Its job runs again; the file would only fill the disk.
  for (const auto& path : io::leftover_attempts(options_.data_dir)) {
    std::error_code ec;
    if (std::filesystem::remove(path, ec)) {
      fmt::print(stderr, "sonodem-server: removed {} (left by an interrupted attempt)\n", path.filename().string());
    }
  }
}

bool JobManager::recover_interrupted() {
  store::RecoveryReport report;
  try {
    report = store_.recover_interrupted(
        options_.max_attempts, now_ms(),
        error_blob(ErrorCode::kAborted,
                   fmt::format("the server stopped while this job ran, {} times (max_attempts); "
                               "not started again",
                               options_.max_attempts)),
        error_blob(ErrorCode::kCancelled, "cancelled (the server stopped while cancelling)"));
  } catch (const store::StoreError& e) {
    const bool first = !health_.holds(StoreHealth::Condition::kRecoveryPending);
    health_.set(StoreHealth::Condition::kRecoveryPending,
                fmt::format("read-only: the recovery of interrupted jobs could not be written ({}); no job is "
                            "taken or started until it can",
                            e.what()));
    if (first) fmt::print(stderr, "sonodem-server: {}\n", health_.reason(StoreHealth::Condition::kRecoveryPending));
    return false;
  }
  if (health_.holds(StoreHealth::Condition::kRecoveryPending)) {
    fmt::print(stderr, "sonodem-server: recovery written; taking jobs again\n");
    health_.set(StoreHealth::Condition::kRecoveryPending, "");
  }
  for (const auto& id : report.requeued) fmt::print(stderr, "sonodem-server: re-queued interrupted {}\n", id);
  for (const auto& id : report.failed) fmt::print(stderr, "sonodem-server: {} failed: attempts exhausted\n", id);
  // The server listens already, so a watcher may be following one of these.
  for (const auto* ids : {&report.requeued, &report.failed, &report.cancelled}) {
    for (const auto& id : *ids) {
      try {
        if (const auto record = store_.get(id)) publish_change(*record);
      } catch (const store::StoreError& e) {
        fmt::print(stderr, "sonodem-server: {}: {}\n", id, e.what());
      }
    }
  }
  return true;
}

std::string JobManager::disk_low_reason() {
  if (options_.min_free_disk_bytes == 0) return {};
  const std::uintmax_t free = io::free_bytes(options_.data_dir);
  std::string reason;
  if (free < options_.min_free_disk_bytes) {
    reason = fmt::format("disk full: the data dir {} has {:.1f} MiB free, less than --min-free-disk-gib {:g} "
                         "({:.1f} MiB); no job is taken or started until there is space",
                         options_.data_dir.string(), static_cast<double>(free) / 1048576.0,
                         static_cast<double>(options_.min_free_disk_bytes) / 1073741824.0,
                         static_cast<double>(options_.min_free_disk_bytes) / 1048576.0);
  }
  const bool was_low = health_.holds(StoreHealth::Condition::kDiskLow);
  if (reason.empty() != !was_low) {
    fmt::print(stderr, "sonodem-server: {}\n", reason.empty() ? std::string("disk space is back") : reason);
  }
  health_.set(StoreHealth::Condition::kDiskLow, reason);
  return reason;
}

void JobManager::refuse_if_read_only() {
  raise_id_floor_if_pending();
  if (const auto damaged = health_.reason(StoreHealth::Condition::kStoreDamaged); !damaged.empty()) {
    throw ServiceError(ErrorCode::kUnavailable, damaged);
  }
  if (const auto pending = health_.reason(StoreHealth::Condition::kRecoveryPending); !pending.empty()) {
    throw ServiceError(ErrorCode::kUnavailable, pending);
  }
  if (const auto low = disk_low_reason(); !low.empty()) throw ServiceError(ErrorCode::kResourceExhausted, low);
}

bool JobManager::ready_to_claim() {
  if (health_.holds(StoreHealth::Condition::kStoreDamaged)) return false;
  if (!disk_low_reason().empty()) return false;
  ensure_store_reserve();
  if (health_.holds(StoreHealth::Condition::kRecoveryPending) && !recover_interrupted()) return false;
  if (health_.holds(StoreHealth::Condition::kStoreWrites)) {
    // A claim that finds nothing queued writes nothing, so it would not
    // tell; a small real write does (and clears the condition).
    try {
      store_.probe_write();
    } catch (const store::StoreError&) {
      return false;
    }
  }
  return true;
}

namespace {
constexpr const char* kStoreReserveName = "store-reserve";
constexpr std::size_t kStoreReserveBytes = std::size_t{1} << 20;
}  // namespace

void JobManager::ensure_store_reserve() {
  std::lock_guard lock(reserve_mutex_);  // every idle worker calls this
  const auto path = options_.data_dir / kStoreReserveName;
  std::error_code ec;
  if (std::filesystem::exists(path, ec)) return;
  // Only out of real headroom: the reserve must never be what fills a disk.
  if (io::free_bytes(options_.data_dir) < options_.min_free_disk_bytes + 4 * kStoreReserveBytes) return;
  {
    // Written, not a sparse file or fallocate: the blocks must really be
    // taken, so that removing the file really gives them back.
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    const std::string block(64 << 10, '\0');
    for (std::size_t n = 0; out && n < kStoreReserveBytes; n += block.size()) out.write(block.data(), block.size());
    if (out.flush()) return;
  }
  std::filesystem::remove(path, ec);
}

bool JobManager::release_store_reserve(const std::string& job_id) {
  std::lock_guard lock(reserve_mutex_);
  std::error_code ec;
  if (!std::filesystem::remove(options_.data_dir / kStoreReserveName, ec)) return false;
  fmt::print(stderr, "sonodem-server: disk full: released the store's reserve ({} KiB) to store the end of {}\n",
             kStoreReserveBytes >> 10, job_id);
  return true;
}

std::optional<std::string> JobManager::disk_full_failure(const std::string& error) {
  // HDF5 reports ENOSPC inside its error stack text; a full disk after the
  // fact says the same when the text does not.
  const bool says_so = error.find(std::strerror(ENOSPC)) != std::string::npos;
  const std::uintmax_t free = io::free_bytes(options_.data_dir);
  if (!says_so && free >= std::max<std::uintmax_t>(options_.min_free_disk_bytes, 1)) return std::nullopt;
  return fmt::format("disk full: the result file could not be written ({:.1f} MiB free in {}): {}",
                     static_cast<double>(free) / 1048576.0, options_.data_dir.string(), error);
}

}  // namespace sonodem::service
