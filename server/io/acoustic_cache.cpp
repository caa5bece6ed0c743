#include "io/acoustic_cache.hpp"

#include <fmt/format.h>
#include <hdf5.h>
#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <hdf5_hl.h>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdio>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <atomic>
#include <stdexcept>
#include <thread>
#include <vector>

#include "io/hdf5_handles.hpp"

namespace sonodem::io {
namespace {

namespace fs = std::filesystem;
using hdf5::Handle;

// ------------------------------------------------------------ the key

v1::Scene acoustic_part(const v1::Scene& validated) {
  v1::Scene s = validated;
  s.clear_name();
  s.clear_description();
  s.clear_particles();
  s.clear_pulse();
  s.clear_sweep();
  s.mutable_clusters()->clear_packing();
  s.mutable_clusters()->clear_particle_count();
  s.mutable_clusters()->clear_seed();
  if (!validated.has_clusters()) s.clear_clusters();
  auto* effects = s.mutable_effects();
  effects->clear_normal_contact();
  effects->clear_tangential_contact();
  effects->clear_fluid_forces();
  s.mutable_numerics()->clear_dem();
  s.mutable_outputs()->clear_dem_sample_interval_s();
  s.mutable_outputs()->clear_snapshot_times_s();
  return s;
}

// ------------------------------------------------------------ HDF5 helpers

struct Context {
  std::string what;
  void check(herr_t status, const std::string& step) const {
    if (status < 0) throw std::runtime_error(fmt::format("{}: {}: {}", what, step, hdf5::hdf5_error_detail()));
  }
  Handle check(hid_t id, Handle::Closer closer, const std::string& step) const {
    if (id < 0) throw std::runtime_error(fmt::format("{}: {}: {}", what, step, hdf5::hdf5_error_detail()));
    return Handle(id, closer);
  }
};

void write_bytes(const Context& ctx, hid_t loc, const std::string& name, const std::string& bytes) {
  const hsize_t n = bytes.size();
  ctx.check(H5LTmake_dataset(loc, name.c_str(), 1, &n, H5T_NATIVE_UCHAR, bytes.data()), "writing " + name);
}

void write_doubles(const Context& ctx, hid_t loc, const std::string& name, const std::vector<double>& v) {
  const hsize_t n = v.size();
  ctx.check(H5LTmake_dataset_double(loc, name.c_str(), 1, &n, v.data()), "writing " + name);
}

void write_int64s(const Context& ctx, hid_t loc, const std::string& name, const std::vector<std::int64_t>& v) {
  const hsize_t n = v.size();
  ctx.check(H5LTmake_dataset(loc, name.c_str(), 1, &n, H5T_NATIVE_INT64, v.data()), "writing " + name);
}

hsize_t length_of(const Context& ctx, hid_t loc, const std::string& name) {
  int rank = 0;
  ctx.check(H5LTget_dataset_ndims(loc, name.c_str(), &rank), "reading " + name);
  if (rank != 1) throw std::runtime_error(fmt::format("{}: {} is not one-dimensional", ctx.what, name));
  hsize_t n = 0;
  ctx.check(H5LTget_dataset_info(loc, name.c_str(), &n, nullptr, nullptr), "reading " + name);
  return n;
}

std::string read_bytes(const Context& ctx, hid_t loc, const std::string& name) {
  std::string out(length_of(ctx, loc, name), '\0');
  if (!out.empty()) ctx.check(H5LTread_dataset(loc, name.c_str(), H5T_NATIVE_UCHAR, out.data()), "reading " + name);
  return out;
}

std::vector<double> read_doubles(const Context& ctx, hid_t loc, const std::string& name) {
  std::vector<double> out(length_of(ctx, loc, name));
  if (!out.empty()) ctx.check(H5LTread_dataset_double(loc, name.c_str(), out.data()), "reading " + name);
  return out;
}

std::vector<std::int64_t> read_int64s(const Context& ctx, hid_t loc, const std::string& name) {
  std::vector<std::int64_t> out(length_of(ctx, loc, name));
  if (!out.empty()) ctx.check(H5LTread_dataset(loc, name.c_str(), H5T_NATIVE_INT64, out.data()), "reading " + name);
  return out;
}

Handle make_group(const Context& ctx, hid_t loc, const std::string& name) {
  return ctx.check(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                   "creating group " + name);
}

Handle open_group(const Context& ctx, hid_t loc, const std::string& name) {
  return ctx.check(H5Gopen2(loc, name.c_str(), H5P_DEFAULT), H5Gclose, "opening group " + name);
}

// A list of strings as one byte dataset: each entry followed by '\0'.
std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) {
    out += s;
    out.push_back('\0');
  }
  return out;
}

std::vector<std::string> split(const std::string& joined) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (std::size_t k = 0; k < joined.size(); ++k) {
    if (joined[k] == '\0') {
      out.push_back(joined.substr(start, k - start));
      start = k + 1;
    }
  }
  return out;
}

constexpr const char* kTraceNames[] = {"time", "wall_velocity", "wall_acceleration", "velocity_r", "velocity_z"};
constexpr int kTraceColumns = sizeof(kTraceNames) / sizeof(kTraceNames[0]);

void write_record(const fs::path& path, const std::string& key, const AcousticStageRecord& r) {
  const Context ctx{"acoustic cache " + path.string()};
  Handle file = ctx.check(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose, "creating");
  const hid_t root = file.get();
  write_bytes(ctx, root, "version", kAcousticStageVersion);
  write_bytes(ctx, root, "key", key);

  Handle series = make_group(ctx, root, "series");
  for (std::size_t k = 0; k < r.series.size(); ++k) {
    const auto& s = r.series[k];
    Handle g = make_group(ctx, series.get(), std::to_string(k));
    write_bytes(ctx, g.get(), "names", join({s.group, s.name, s.unit}));
    write_doubles(ctx, g.get(), "time", s.time_s);
    write_doubles(ctx, g.get(), "value", s.value);
  }
  Handle fields = make_group(ctx, root, "fields");
  for (std::size_t k = 0; k < r.fields.size(); ++k) {
    const auto& f = r.fields[k];
    Handle g = make_group(ctx, fields.get(), std::to_string(k));
    write_bytes(ctx, g.get(), "names", join({f.name, f.unit}));
    write_int64s(ctx, g.get(), "shape", {static_cast<std::int64_t>(f.rows), static_cast<std::int64_t>(f.columns)});
    write_int64s(ctx, g.get(), "step", f.step);
    write_doubles(ctx, g.get(), "time", f.time_s);
    write_doubles(ctx, g.get(), "value", f.values);
  }
  write_doubles(ctx, root, "field_grid_r_m", r.field_grid_r_m);
  write_doubles(ctx, root, "field_grid_z_m", r.field_grid_z_m);

  Handle traces = make_group(ctx, root, "traces");
  const std::vector<std::vector<double>>* columns[] = {&r.trace_time_s, &r.trace_wall_velocity_m_s,
                                                       &r.trace_wall_acceleration_m_s2, &r.trace_velocity_r_m_s,
                                                       &r.trace_velocity_z_m_s};
  static_assert(sizeof(columns) / sizeof(columns[0]) == kTraceColumns);
  for (int c = 0; c < kTraceColumns; ++c) {
    Handle g = make_group(ctx, traces.get(), kTraceNames[c]);
    for (std::size_t p = 0; p < columns[c]->size(); ++p) write_doubles(ctx, g.get(), std::to_string(p), (*columns[c])[p]);
  }

  Handle report = make_group(ctx, root, "report");
  write_bytes(ctx, report.get(), "warnings", join(r.warnings));
  std::vector<std::string> names;
  std::vector<double> values;
  for (const auto& [name, value] : r.summary) {
    names.push_back(name);
    values.push_back(value);
  }
  write_bytes(ctx, report.get(), "summary_names", join(names));
  write_doubles(ctx, report.get(), "summary_values", values);
  write_doubles(ctx, report.get(), "times", {r.sim_time_reached_s, r.wall_time_s});
  if (!file.reset()) throw std::runtime_error(ctx.what + ": closing: " + hdf5::hdf5_error_detail());
}

// Counts the numbered members 0, 1, ... of a group.
std::size_t numbered_members(hid_t group) {
  std::size_t n = 0;
  while (H5Lexists(group, std::to_string(n).c_str(), H5P_DEFAULT) > 0) ++n;
  return n;
}

// The stored record, or nullopt when the file holds another key.
std::optional<AcousticStageRecord> read_record(const fs::path& path, const std::string& key) {
  const Context ctx{"acoustic cache " + path.string()};
  Handle file = ctx.check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "opening");
  const hid_t root = file.get();
  if (read_bytes(ctx, root, "version") != kAcousticStageVersion || read_bytes(ctx, root, "key") != key)
    return std::nullopt;
  AcousticStageRecord r;
  Handle series = open_group(ctx, root, "series");
  for (std::size_t k = 0, n = numbered_members(series.get()); k < n; ++k) {
    Handle g = open_group(ctx, series.get(), std::to_string(k));
    const auto names = split(read_bytes(ctx, g.get(), "names"));
    if (names.size() != 3) throw std::runtime_error(ctx.what + ": malformed series names");
    r.series.push_back({names[0], names[1], names[2], read_doubles(ctx, g.get(), "time"),
                        read_doubles(ctx, g.get(), "value")});
  }
  Handle fields = open_group(ctx, root, "fields");
  for (std::size_t k = 0, n = numbered_members(fields.get()); k < n; ++k) {
    Handle g = open_group(ctx, fields.get(), std::to_string(k));
    const auto names = split(read_bytes(ctx, g.get(), "names"));
    const auto shape = read_int64s(ctx, g.get(), "shape");
    if (names.size() != 2 || shape.size() != 2) throw std::runtime_error(ctx.what + ": malformed field");
    RecordedField f;
    f.name = names[0];
    f.unit = names[1];
    f.rows = static_cast<std::size_t>(shape[0]);
    f.columns = static_cast<std::size_t>(shape[1]);
    f.step = read_int64s(ctx, g.get(), "step");
    f.time_s = read_doubles(ctx, g.get(), "time");
    f.values = read_doubles(ctx, g.get(), "value");
    if (f.values.size() != f.step.size() * f.rows * f.columns) throw std::runtime_error(ctx.what + ": field size");
    r.fields.push_back(std::move(f));
  }
  r.field_grid_r_m = read_doubles(ctx, root, "field_grid_r_m");
  r.field_grid_z_m = read_doubles(ctx, root, "field_grid_z_m");
  Handle traces = open_group(ctx, root, "traces");
  std::vector<std::vector<double>>* columns[] = {&r.trace_time_s, &r.trace_wall_velocity_m_s,
                                                 &r.trace_wall_acceleration_m_s2, &r.trace_velocity_r_m_s,
                                                 &r.trace_velocity_z_m_s};
  static_assert(sizeof(columns) / sizeof(columns[0]) == kTraceColumns);
  for (int c = 0; c < kTraceColumns; ++c) {
    Handle g = open_group(ctx, traces.get(), kTraceNames[c]);
    for (std::size_t p = 0, n = numbered_members(g.get()); p < n; ++p)
      columns[c]->push_back(read_doubles(ctx, g.get(), std::to_string(p)));
  }
  // Every column holds one series per trace point, each one value per
  // sample: a record that does not is damaged (the DEM would refuse it
  // later with a less helpful message).
  for (int c = 1; c < kTraceColumns; ++c) {
    bool same = columns[c]->size() == r.trace_time_s.size();
    for (std::size_t p = 0; same && p < r.trace_time_s.size(); ++p) same = (*columns[c])[p].size() == r.trace_time_s[p].size();
    if (!same) throw std::runtime_error(ctx.what + ": malformed traces/" + kTraceNames[c]);
  }
  Handle report = open_group(ctx, root, "report");
  r.warnings = split(read_bytes(ctx, report.get(), "warnings"));
  const auto names = split(read_bytes(ctx, report.get(), "summary_names"));
  const auto values = read_doubles(ctx, report.get(), "summary_values");
  if (names.size() != values.size()) throw std::runtime_error(ctx.what + ": malformed summary");
  for (std::size_t k = 0; k < names.size(); ++k) r.summary[names[k]] = values[k];
  const auto times = read_doubles(ctx, report.get(), "times");
  if (times.size() != 2) throw std::runtime_error(ctx.what + ": malformed times");
  r.sim_time_reached_s = times[0];
  r.wall_time_s = times[1];
  return r;
}

}  // namespace

std::string acoustic_stage_key(const v1::Scene& validated) {
  std::string bytes;
  google::protobuf::io::StringOutputStream stream(&bytes);
  {
    google::protobuf::io::CodedOutputStream out(&stream);
    out.SetSerializationDeterministic(true);  // map order etc. fixed: equal scenes, equal bytes
    acoustic_part(validated).SerializeToCodedStream(&out);
  }
  return std::string(kAcousticStageVersion) + '\n' + bytes;
}

std::string acoustic_stage_key_hash(const std::string& key) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const unsigned char c : key) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  return fmt::format("{:016x}", h);
}

AcousticCacheDirectory::AcousticCacheDirectory(fs::path directory, std::uintmax_t byte_budget)
    : directory_(std::move(directory)), byte_budget_(byte_budget) {
  fs::create_directories(directory_);
}

fs::path AcousticCacheDirectory::path_of(const std::string& key) const {
  return directory_ / (acoustic_stage_key_hash(key) + ".h5");
}

std::optional<AcousticStageRecord> AcousticCacheDirectory::load(const std::string& key,
                                                                const StopRequested& stop_requested) {
  // The reservation is an exclusive flock on <hash>.lock, held from a miss
  // until store() or release(). flock locks belong to an open file
  // description, so they exclude other threads of this process (each opens
  // its own) as well as other processes: jobs run in child processes of the
  // server, and two of them with the same acoustic inputs still compute the
  // stage once. The lock dies with its holder, so a crashed job never
  // leaves a key reserved. Waiting polls (non-blocking attempts 20 ms
  // apart) so a stop request is seen within that time.
  const fs::path lock_path = directory_ / (acoustic_stage_key_hash(key) + ".lock");
  int fd = -1;
  while (true) {
    if (stop_requested && stop_requested()) throw RunStopped();
    fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) {
      throw std::runtime_error(fmt::format("acoustic cache: cannot open the lock file {}: {}",
                                           lock_path.filename().string(), std::strerror(errno)));
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) break;
    const int error = errno;
    ::close(fd);
    if (error != EWOULDBLOCK && error != EINTR) {
      throw std::runtime_error(fmt::format("acoustic cache: cannot lock {}: {}", lock_path.filename().string(),
                                           std::strerror(error)));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const fs::path path = path_of(key);
  std::error_code ec;
  if (fs::exists(path, ec)) {
    try {
      hdf5::QuietHdf5Errors quiet;
      if (auto record = read_record(path, key)) {
        fs::last_write_time(path, fs::file_time_type::clock::now(), ec);  // recently used
        ::flock(fd, LOCK_UN);
        ::close(fd);
        return record;
      }
    } catch (const std::exception&) {
      fs::remove(path, ec);  // unreadable (a disk fault, a foreign file): recompute
    }
  }
  std::lock_guard lock(mutex_);
  computing_[key] = fd;
  return std::nullopt;
}

void AcousticCacheDirectory::store(const std::string& key, const AcousticStageRecord& record) {
  static std::atomic<std::uint64_t> counter{0};
  const fs::path path = path_of(key);
  const fs::path temporary =
      path.string() + fmt::format(".tmp-{}-{}", ::getpid(), counter.fetch_add(1, std::memory_order_relaxed));
  std::error_code ec;
  try {
    {
      hdf5::QuietHdf5Errors quiet;
      write_record(temporary, key, record);
    }
    fs::rename(temporary, path);
  } catch (const std::exception& e) {
    // A record that cannot be kept (disk full, permissions) costs the next
    // job a recomputation; it must not fail this one.
    fs::remove(temporary, ec);
    release(key);
    std::fprintf(stderr, "sonodem: acoustic cache: not stored: %s\n", e.what());
    return;
  }
  release(key);
  trim_to_budget();
}

void AcousticCacheDirectory::release(const std::string& key) {
  std::lock_guard lock(mutex_);
  const auto it = computing_.find(key);
  if (it == computing_.end()) return;
  ::flock(it->second, LOCK_UN);
  ::close(it->second);
  computing_.erase(it);
}

AcousticCacheDirectory::~AcousticCacheDirectory() {
  for (const auto& [key, fd] : computing_) ::close(fd);  // closing drops the lock
}

void AcousticCacheDirectory::trim_to_budget() {
  std::lock_guard lock(mutex_);
  struct Entry {
    fs::path path;
    fs::file_time_type used;
    std::uintmax_t bytes;
  };
  std::vector<Entry> entries;
  std::uintmax_t total = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(directory_, ec)) {
    if (e.path().extension() != ".h5") continue;
    const auto bytes = e.file_size(ec);
    if (ec) continue;
    entries.push_back({e.path(), e.last_write_time(ec), bytes});
    total += bytes;
  }
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) { return a.used < b.used; });
  // The newest record stays even when it alone is over the budget.
  for (std::size_t k = 0; total > byte_budget_ && k + 1 < entries.size(); ++k) {
    if (fs::remove(entries[k].path, ec)) total -= entries[k].bytes;
  }
}

}  // namespace sonodem::io
