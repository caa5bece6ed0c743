#include "remote_commands.hpp"

#include <fmt/format.h>

#include <atomic>
#include <map>
#include <thread>

#include "interrupt.hpp"
#include "job_format.hpp"
#include "local_commands.hpp"
#include "progress_bar.hpp"
#include "remote_client.hpp"
#include "sweep_cli.hpp"

namespace sonodem::cli {
namespace {

int exit_code_for(const v1::Job& job) { return job.state() == v1::SUCCEEDED ? kExitOk : kExitJobFailed; }

v1::Job get_job(RemoteClient& client, const std::string& job_id) {
  v1::GetJobRequest request;
  request.set_job_id(job_id);
  v1::Job job;
  auto ctx = client.unary_context();
  client.check(client.stub().GetJob(ctx.get(), request, &job), fmt::format("status {}", job_id));
  return job;
}

// Follows a job to its end. With `show_progress` a bar on stderr (terminal
// only) and, with -o json, one JSON event per line on stdout. Ctrl-C stops
// watching; the job keeps running on the server.
int follow(const GlobalOptions& g, RemoteClient& client, const std::string& job_id, bool show_progress) {
  install_interrupt_handler();
  grpc::ClientContext ctx;
  client.authorize(ctx);
  v1::WatchJobRequest request;
  request.set_job_id(job_id);
  std::atomic<bool> finished{false};
  // Read() blocks; this thread turns Ctrl-C into a cancel of our stream
  // only (never of the job).
  std::thread interrupter([&] {
    while (!finished.load()) {
      if (interrupted()) {
        ctx.TryCancel();
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });
  auto reader = client.stub().WatchJob(&ctx, request);
  ProgressBar bar;
  v1::JobEvent event;
  v1::Job last;
  bool any = false;
  while (reader->Read(&event)) {
    last = event.job();
    any = true;
    if (show_progress && g.json) fmt::print("{}\n", to_json(event, false));
    if (show_progress && !g.json) bar.update(last.progress().fraction(), fmt::format("{} {}", v1::JobState_Name(last.state()), progress_label(last.progress())));
    std::fflush(stdout);
  }
  const grpc::Status status = reader->Finish();
  finished.store(true);
  interrupter.join();
  bar.done();
  if (interrupted()) {
    fmt::print(stderr, "stopped watching; {} keeps running (sonodem status {})\n", job_id, job_id);
    return kExitInterrupted;
  }
  client.check(status, fmt::format("watch {}", job_id));
  if (!any) throw CliError(kExitServerError, fmt::format("watch {}: the stream ended with no event", job_id));
  // The final event has no scene; fetch the whole job for the summary.
  const v1::Job final_job = get_job(client, job_id);
  if (!g.json) fmt::print("{}\n", job_text(final_job));
  else if (!show_progress) fmt::print("{}\n", to_json(final_job));
  return exit_code_for(final_job);
}

}  // namespace

int cmd_submit(const GlobalOptions& g, const SubmitOptions& o) {
  RemoteClient client(g);
  v1::SubmitJobRequest request;
  *request.mutable_scene() = load_scene(o.file);
  request.set_request_id(o.request_id);
  *request.mutable_sweep() = parse_sweep_flags(o.sweeps);
  v1::SubmitJobResponse response;
  auto ctx = client.unary_context();
  client.check(client.stub().SubmitJob(ctx.get(), request, &response), fmt::format("submit {}", o.file));
  const std::string& id = response.job().id();
  if (!o.wait && !o.watch) {
    if (g.json) {
      v1::Job brief = response.job();
      brief.clear_scene();
      fmt::print("{}\n", to_json(brief));
    } else {
      fmt::print("{}\n", id);
      const std::string children =
          response.job().child_job_ids_size() > 0
              ? fmt::format(", a sweep of {} jobs {} .. {}", response.job().child_job_ids_size(),
                            response.job().child_job_ids(0),
                            response.job().child_job_ids(response.job().child_job_ids_size() - 1))
              : "";
      fmt::print(stderr, "submitted {}{}{} (sonodem watch {})\n", id, children,
                 response.deduplicated() ? " (already submitted with this request id)" : "", id);
    }
    return kExitOk;
  }
  if (!g.json) fmt::print(stderr, "submitted {}\n", id);
  return follow(g, client, id, o.watch);
}

int cmd_status(const GlobalOptions& g, const std::string& job_id) {
  RemoteClient client(g);
  const v1::Job job = get_job(client, job_id);
  fmt::print("{}\n", g.json ? to_json(job) : job_text(job));
  return kExitOk;
}

int cmd_list(const GlobalOptions& g, const std::vector<std::string>& states, int limit) {
  RemoteClient client(g);
  v1::ListJobsRequest request;
  for (const auto& s : states) {
    v1::JobState state;
    std::string upper;
    for (char c : s) upper += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    if (!v1::JobState_Parse(upper, &state) || state == v1::JOB_STATE_UNSPECIFIED) {
      throw CliError(kExitUsage, fmt::format("--state {}: valid are queued, running, cancelling, "
                                             "succeeded, failed, cancelled", s));
    }
    request.add_states(state);
  }
  v1::ListJobsResponse all;
  // Pages until `limit` jobs (0 = all) are collected.
  while (true) {
    request.set_page_size(limit > 0 ? std::min(1000, limit - all.jobs_size()) : 1000);
    v1::ListJobsResponse page;
    auto ctx = client.unary_context();
    client.check(client.stub().ListJobs(ctx.get(), request, &page), "list");
    for (auto& j : *page.mutable_jobs()) *all.add_jobs() = std::move(j);
    if (page.next_page_token().empty() || (limit > 0 && all.jobs_size() >= limit)) break;
    request.set_page_token(page.next_page_token());
  }
  if (g.json) {
    fmt::print("{}\n", to_json(all));
    return kExitOk;
  }
  // A sweep's children are listed under their parent (in sweep order) when
  // the parent is on the list too; otherwise where they fall, with the
  // parent's id in the SWEEP column either way.
  std::map<std::string, const v1::Job*> by_id;
  for (const auto& j : all.jobs()) by_id[j.id()] = &j;
  fmt::print("{}\n", job_row_header());
  for (const auto& j : all.jobs()) {
    if (!j.parent_job_id().empty() && by_id.count(j.parent_job_id())) continue;
    fmt::print("{}\n", job_row(j));
    for (const auto& child : j.child_job_ids()) {
      if (auto it = by_id.find(child); it != by_id.end()) fmt::print("{}\n", job_row(*it->second, true));
    }
  }
  return kExitOk;
}

int cmd_watch(const GlobalOptions& g, const std::string& job_id) {
  RemoteClient client(g);
  return follow(g, client, job_id, true);
}

int cmd_cancel(const GlobalOptions& g, const std::string& job_id) {
  RemoteClient client(g);
  v1::CancelJobRequest request;
  request.set_job_id(job_id);
  v1::Job job;
  auto ctx = client.unary_context();
  client.check(client.stub().CancelJob(ctx.get(), request, &job), fmt::format("cancel {}", job_id));
  if (g.json) {
    job.clear_scene();
    fmt::print("{}\n", to_json(job));
  } else {
    fmt::print("{} {}\n", job.id(), v1::JobState_Name(job.state()));
  }
  return kExitOk;
}

int cmd_results(const GlobalOptions& g, const std::string& job_id, const std::string& series,
                const std::string& format) {
  RemoteClient client(g);
  const bool json = format == "json" || (format.empty() && g.json);
  if (series.empty()) {
    v1::ListResultsRequest request;
    request.set_job_id(job_id);
    v1::ListResultsResponse response;
    auto ctx = client.unary_context();
    client.check(client.stub().ListResults(ctx.get(), request, &response), fmt::format("results {}", job_id));
    if (json) {
      fmt::print("{}\n", to_json(response));
      return kExitOk;
    }
    fmt::print("series ({}):\n", response.series_size());
    for (const auto& s : response.series()) fmt::print("  {}\n", s);
    fmt::print("datasets:\n");
    for (const auto& d : response.datasets()) {
      std::string shape;
      for (auto n : d.shape()) shape += (shape.empty() ? "" : "x") + std::to_string(n);
      fmt::print("  {:<50} {:<8} [{}] {}\n", d.path(), d.dtype(), shape, d.unit());
    }
    return kExitOk;
  }
  v1::ReadSeriesRequest request;
  request.set_job_id(job_id);
  request.set_name(series);
  v1::Series data;
  auto ctx = client.unary_context();
  client.check(client.stub().ReadSeries(ctx.get(), request, &data), fmt::format("results {} --series {}", job_id, series));
  if (json) {
    fmt::print("{}\n", to_json(data, false));
    return kExitOk;
  }
  // CSV (the default for a series): header with the unit, then one row per
  // sample, full precision.
  fmt::print("time_s,{}{}\n", data.name(), data.unit().empty() ? "" : " [" + data.unit() + "]");
  for (int i = 0; i < data.value_size(); ++i) fmt::print("{},{}\n", data.time_s(i), data.value(i));
  return kExitOk;
}

int cmd_download(const GlobalOptions& g, const std::string& job_id, const std::string& out_path) {
  RemoteClient client(g);
  download_results(client, job_id, out_path);
  if (!g.json) fmt::print(stderr, "{} -> {}\n", job_id, out_path);
  else fmt::print("{{\"job_id\": \"{}\", \"path\": \"{}\"}}\n", job_id, out_path);
  return kExitOk;
}

}  // namespace sonodem::cli
