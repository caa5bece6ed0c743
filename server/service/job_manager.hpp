// The core of the server: accepts jobs into the SQLite store, runs them on
// a fixed pool of worker threads, cancels them cooperatively, tells its
// subscribers about every change, and serves their result files. Knows
// nothing of gRPC (simulation_service.cpp is the thin adapter, which sees it
// as a JobBackend).
//
// Sweeps: a submission with a sweep is stored as a parent job and its
// children in one transaction; the children are ordinary queued jobs for
// the workers, and the store derives the parent's state from theirs.
//
// Durability: every state change is written to the store before anyone is
// told about it. A crash (kill -9) loses at most the progress samples of
// the last second; at the next start, jobs that were running go back to the
// queue (up to max_attempts starts, then FAILED with the reason).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/run_control.hpp"
#include "plan/job_limits.hpp"
#include "io/acoustic_cache.hpp"
#include "service/job_backend.hpp"
#include "service/job_executor.hpp"
#include "service/job_subscriptions.hpp"
#include "service/scene_cache.hpp"
#include "service/service_error.hpp"
#include "service/store_health.hpp"
#include "service/subscription.hpp"
#include "sonodem/v1/job_service.pb.h"
#include "store/data_dir_lock.hpp"
#include "store/job_store.hpp"

namespace sonodem::service {

struct ManagerOptions {
  std::filesystem::path data_dir;
  int workers = 2;
  int max_queued = 1000;        // QUEUED jobs beyond this: RESOURCE_EXHAUSTED
  int max_attempts = 3;         // worker starts per job before a crash loop is FAILED
  // Per-user quotas (0: none). Queued: a submit over it is RESOURCE_EXHAUSTED.
  // Running: a user's further jobs wait in the queue while others' run.
  int max_queued_per_user = 0;
  int max_running_per_user = 0;
  std::size_t samples_kept = 512;  // progress samples kept per job for watchers
  int threads_per_job = 1;         // threads one job's independent particle systems may use
  // Acoustic-stage records kept in data_dir/acoustic-cache for reuse by
  // later jobs with the same acoustic inputs; 0 switches reuse off.
  std::uintmax_t acoustic_cache_bytes = std::uintmax_t{4} << 30;
  // The jobs' parsed canonical scenes kept in memory (service/scene_cache.hpp),
  // so reading a job never parses its stored JSON again.
  std::size_t scene_cache_bytes = std::size_t{64} << 20;
  // Containment: each job runs as `<job_executable> __run-job` in its own
  // process (service/child_process_executor.hpp) under these limits; the
  // server passes its own executable. Empty: jobs run on the worker
  // threads, without isolation (an embedded manager).
  std::filesystem::path job_executable;
  std::uint64_t job_memory_limit_bytes = 0;  // RLIMIT_AS of a job's process; 0: none
  double job_wall_limit_s = 0;               // a job running longer is stopped and FAILED; 0: none
  // A job is claimed only while the data dir has at least this much free
  // space, and below it submits are refused (RESOURCE_EXHAUSTED with the
  // numbers): a job started on a nearly full disk would only fail. 0: no
  // check.
  std::uintmax_t min_free_disk_bytes = std::uintmax_t{1} << 30;
  // Admission's per-job limits (plan/job_limits.hpp): a scene whose cost
  // estimate passes one is refused at SubmitJob (validate_only too) with
  // RESOURCE_EXHAUSTED naming the limit and its option. The output cap is
  // also held while the job writes (either executor). Infinite (the
  // default here) = none; sonodem-server sets memory and hours to the
  // same values as job_memory_limit_bytes and job_wall_limit_s.
  JobLimits job_limits;
};

class JobManager final : public JobBackend {
 public:
  explicit JobManager(ManagerOptions options);
  ~JobManager() override;  // stops workers (as drain with zero timeout)
  JobManager(const JobManager&) = delete;
  JobManager& operator=(const JobManager&) = delete;

  // Checks the store (quick_check), removes files of killed attempts,
  // recovers jobs a crash left running, then starts the workers. A store
  // that fails its check, or a recovery that cannot be written (a full
  // disk), leaves the server up read-only (see StoreHealth).
  void start();

  // Told whether the server can do its work (health); at once and at every
  // change.
  void set_health_listener(StoreHealth::Listener listener) { health_.set_listener(std::move(listener)); }
  bool serving() const { return health_.serving(); }

  // Throws ServiceError on every failure below.
  // Every job belongs to the caller that submitted it (a sweep's children
  // to the sweep's); a caller sees only their own (an admin everyone's).
  v1::SubmitJobResponse submit(const Caller& caller, const v1::SubmitJobRequest& request) override;
  v1::Job get(const Caller& caller, const std::string& job_id) override;
  v1::ListJobsResponse list(const Caller& caller, const v1::ListJobsRequest& request) override;
  v1::Job cancel(const Caller& caller, const std::string& job_id) override;

  // Calls `callback` with the job's event now (the samples after
  // since_revision) before returning, then at every revision change with
  // the samples since the previous call: from the thread that made the
  // change, one call at a time, in revision order, without the manager's
  // lock held. NOT_FOUND for an unknown job. Destroying the handle
  // unsubscribes; it may outlive the manager.
  std::unique_ptr<Subscription> subscribe(const Caller& caller, const std::string& job_id,
                                          std::int64_t since_revision, JobEventCallback callback) override;

  // The result file of an ended job (FAILED_PRECONDITION before it ends,
  // NOT_FOUND if the job wrote none).
  std::filesystem::path result_path(const Caller& caller, const std::string& job_id) override;

  // Graceful stop (SIGTERM): refuse new jobs, stop claiming, give running
  // jobs up to `timeout` to finish, then stop them and put them back in the
  // queue (their attempt is not counted), and join the workers.
  void drain(std::chrono::milliseconds timeout);
  bool draining() const;

  std::size_t running_count();

  // The parsed scenes behind GetJob and the workers (for tests: its
  // parses() count the stored scenes this manager had to parse).
  const SceneCache& scene_cache() const { return scene_cache_; }

 private:
  // A job a worker is running (or just finished), held in memory for watchers.
  struct LiveJob {
    v1::Job job;                       // without the scene
    std::deque<v1::Progress> samples;  // newest last, at most samples_kept
    std::shared_ptr<RunControl> control;
    bool stopped_for_drain = false;
    std::chrono::steady_clock::time_point last_persist{};
  };

  v1::SubmitJobResponse submit_sweep(const Caller& caller, const v1::SubmitJobRequest& request);
  void check_user_quota(const Caller& caller, std::int64_t adding);
  void check_request_id(const std::string& request_id);
  void check_job_limits_or_throw(const CostEstimate& estimate, const std::string& what) const;
  v1::Job cancel_sweep(const store::JobRecord& record);
  // A sweep parent's children, table and progress, onto `job`.
  void fill_sweep(v1::Job& job, const store::JobRecord& record, bool with_table);
  // Tells the workers running these jobs to stop (they are CANCELLING in
  // the store already).
  void stop_running(const std::vector<std::string>& ids);
  void worker_loop(int index);
  void run_job(const store::JobRecord& record);

  // ---- store and disk (see StoreHealth) ----
  // The id floor and the high-water hook, the write listener.
  void guard_store();
  // Raises the store's id floor if the start could not (a full disk).
  void raise_id_floor_if_pending();
  void check_store_at_start();
  void drop_leftover_attempts();
  // The start's recovery; false (and read-only) when it could not be written.
  bool recover_interrupted();
  // Below min_free_disk_bytes: the reason (and kDiskLow set), else "".
  std::string disk_low_reason();
  // Throws ServiceError when the server cannot take a job now (read-only).
  void refuse_if_read_only();
  // Before a claim: space, pending recovery, writes working again.
  bool ready_to_claim();
  // DATA_DIR/store-reserve: 1 MiB kept back so that on a full disk the end
  // of a running job can still be stored (the space is released for it).
  // Made again once there is room.
  void ensure_store_reserve();
  bool release_store_reserve(const std::string& job_id);  // false: none left
  // Whether a job's failure is the disk being full, and the message then.
  std::optional<std::string> disk_full_failure(const std::string& error);
  void on_progress(const std::string& job_id, const ProgressSample& sample);
  // The record as the API's message; the live state wins while running.
  // With live_state false: the record exactly as stored (SubmitJob's reply
  // is the QUEUED job the call created, even if a worker claimed it since).
  v1::Job to_job(const store::JobRecord& record, bool with_scene, bool live_state = true);
  // The job now, with the progress samples after since_revision.
  v1::JobEvent current_event(const std::string& job_id, std::int64_t since_revision);
  v1::JobEvent make_event_locked(const v1::Job& job, const std::deque<v1::Progress>* samples,
                                 std::int64_t since_revision);
  store::JobRecord must_get(const std::string& job_id);
  store::JobRecord must_get(const Caller& caller, const std::string& job_id);  // NOT_FOUND if not the caller's
  void finish_live(const std::string& job_id, const store::JobRecord& final_record);
  // Tells the job's subscribers about a change; never with mutex_ held.
  void publish(const std::string& job_id);
  // The job and, for a sweep child, its parent (whose state and revision
  // follow the child's in the store).
  void publish_change(const store::JobRecord& record);

  ManagerOptions options_;
  store::DataDirLock data_dir_lock_;  // before store_: taken before the store is opened
  store::JobStore store_;
  StoreHealth health_;
  std::int64_t reserved_seq_ = 0;     // the id high-water mark on disk (under the store's lock)
  std::mutex reserve_mutex_;           // the store reserve's file
  std::atomic<std::int64_t> pending_id_floor_{0};  // > 0: ids up to it are not yet barred in the store
  SceneCache scene_cache_;
  std::unique_ptr<io::AcousticCacheDirectory> acoustic_cache_;  // null: reuse off
  std::unique_ptr<JobExecutor> executor_;
  mutable std::mutex mutex_;
  std::condition_variable work_;       // a job was queued, or stop (workers)
  std::map<std::string, LiveJob> live_;
  std::deque<std::string> recently_finished_;
  std::uint64_t work_epoch_ = 0;       // bumped on every submit: wakes a worker
  bool draining_ = false;
  bool stop_workers_ = false;
  std::vector<std::thread> workers_;
  std::shared_ptr<JobSubscriptions> subscriptions_ = JobSubscriptions::create();
};

}  // namespace sonodem::service
