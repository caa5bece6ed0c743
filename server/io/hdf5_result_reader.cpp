#include "io/hdf5_result_reader.hpp"
#include "io/hdf5_handles.hpp"

#include <hdf5.h>
#include <sys/stat.h>

#include <algorithm>
#include <initializer_list>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace sonodem::io {
namespace {

using hdf5::Handle;
using hdf5::QuietHdf5Errors;
using hdf5::hdf5_error_detail;

constexpr const char* kObservables = "/observables";
constexpr const char* kParticles = "/particles";
constexpr const char* kFields = "/fields";

// The file's path as HDF5 saw it replaced by its display name: HDF5's own
// messages (a failed open) quote the path, and the server must not show
// its data directory.
std::string scrubbed(std::string text, const std::string& real_path, const std::string& name) {
  if (real_path.empty() || real_path == name) return text;
  for (std::size_t at = text.find(real_path); at != std::string::npos; at = text.find(real_path, at + name.size()))
    text.replace(at, real_path.size(), name);
  return text;
}

// Error helpers bound to the file, for messages. path is the display name.
struct Ctx {
  std::string path;
  std::string real_path;

  // An HDF5 call failed on a file that opened: its metadata is damaged or
  // truncated (a sound file fails no read, and retries are capped, so it
  // would not pass on a second try either).
  [[noreturn]] void fail(const std::string& what) const {
    const std::string detail = scrubbed(hdf5_error_detail(), real_path, path);
    throw ResultFileDamaged(
        fmt::format("result file {} is damaged: {} failed: {}", path, what, detail));
  }
  Handle make(hid_t id, Handle::Closer closer, const std::string& what) const {
    if (id < 0) fail(what);
    return Handle(id, closer);
  }
  void check(herr_t status, const std::string& what) const {
    if (status < 0) fail(what);
  }
  bool exists(hid_t loc, const std::string& link) const {
    const htri_t r = H5Lexists(loc, link.c_str(), H5P_DEFAULT);
    if (r < 0) fail("looking up " + link);
    return r > 0;
  }
  // H5Lexists on "/a/b/c" fails rather than answering false when "/a/b" is
  // missing, so each component is checked in turn.
  bool path_exists(hid_t file, const std::string& absolute) const {
    std::string prefix;
    std::size_t pos = 1;
    while (pos <= absolute.size()) {
      const std::size_t next = std::min(absolute.find('/', pos), absolute.size());
      prefix = absolute.substr(0, next);
      if (!exists(file, prefix)) return false;
      pos = next + 1;
    }
    return true;
  }
};

// Reads a string dataset or attribute (scalar or 1-D, variable- or
// fixed-length) into a vector; a scalar gives one element.
enum class Source { dataset, attribute };

std::vector<std::string> read_strings(const Ctx& ctx, hid_t id, Source source,
                                      const std::string& what) {
  const bool ds = source == Source::dataset;
  Handle file_type = ctx.make(ds ? H5Dget_type(id) : H5Aget_type(id), H5Tclose,
                              "getting the type of " + what);
  if (H5Tget_class(file_type.get()) != H5T_STRING)
    throw ResultFileError(fmt::format("result file {}: {} is not a string", ctx.path, what));
  Handle space = ctx.make(ds ? H5Dget_space(id) : H5Aget_space(id), H5Sclose,
                          "getting the dataspace of " + what);
  const hssize_t count = H5Sget_simple_extent_npoints(space.get());
  if (count < 0) ctx.fail("counting " + what);
  std::vector<std::string> out;
  if (count == 0) return out;  // also the null dataspace

  const htri_t is_variable = H5Tis_variable_str(file_type.get());
  if (is_variable < 0) ctx.fail("inspecting the type of " + what);
  Handle mem_type = ctx.make(H5Tcopy(H5T_C_S1), H5Tclose, "creating string type");
  ctx.check(H5Tset_cset(mem_type.get(), H5Tget_cset(file_type.get())), "setting charset");
  auto read = [&](void* buf) {
    const herr_t r = ds ? H5Dread(id, mem_type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf)
                        : H5Aread(id, mem_type.get(), buf);
    ctx.check(r, "reading " + what);
  };

  if (is_variable > 0) {
    ctx.check(H5Tset_size(mem_type.get(), H5T_VARIABLE), "setting string size");
    std::vector<char*> buf(static_cast<std::size_t>(count), nullptr);
    read(buf.data());
    for (const char* s : buf) out.emplace_back(s != nullptr ? s : "");
    H5Dvlen_reclaim(mem_type.get(), space.get(), H5P_DEFAULT, buf.data());
  } else {
    const std::size_t size = H5Tget_size(file_type.get());
    ctx.check(H5Tset_size(mem_type.get(), size), "setting string size");
    ctx.check(H5Tset_strpad(mem_type.get(), H5T_STR_NULLPAD), "setting string padding");
    std::vector<char> buf(size * static_cast<std::size_t>(count), '\0');
    read(buf.data());
    for (hssize_t i = 0; i < count; ++i) {
      std::string s(buf.data() + static_cast<std::size_t>(i) * size, size);
      s.resize(std::min(s.find('\0'), s.size()));
      if (H5Tget_strpad(file_type.get()) == H5T_STR_SPACEPAD)
        s.erase(s.find_last_not_of(' ') + 1);
      out.push_back(std::move(s));
    }
  }
  return out;
}

// The "unit" attribute of an object, or empty.
std::string unit_of(const Ctx& ctx, hid_t object, const std::string& what) {
  const htri_t has = H5Aexists(object, "unit");
  if (has < 0) ctx.fail("looking up the unit of " + what);
  if (has == 0) return {};
  Handle attr = ctx.make(H5Aopen(object, "unit", H5P_DEFAULT), H5Aclose,
                         "opening the unit of " + what);
  auto texts = read_strings(ctx, attr.get(), Source::attribute, "the unit of " + what);
  return texts.empty() ? std::string() : texts.front();
}

std::string dtype_name(hid_t type) {
  const std::size_t bits = H5Tget_size(type) * 8;
  switch (H5Tget_class(type)) {
    case H5T_FLOAT:
      return fmt::format("float{}", bits);
    case H5T_INTEGER:
      return fmt::format("{}int{}", H5Tget_sign(type) == H5T_SGN_NONE ? "u" : "", bits);
    case H5T_STRING:
      return "string";
    case H5T_COMPOUND:
      return "compound";
    case H5T_ENUM:
      return "enum";
    case H5T_ARRAY:
      return "array";
    case H5T_VLEN:
      return "vlen";
    default:
      return "other";
  }
}

std::vector<std::string> child_names(const Ctx& ctx, hid_t group, const std::string& what) {
  std::vector<std::string> names;
  hsize_t idx = 0;
  const herr_t r = H5Literate(
      group, H5_INDEX_NAME, H5_ITER_INC, &idx,
      [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->emplace_back(name);
        return 0;
      },
      &names);
  ctx.check(r, "listing " + what);
  return names;
}

bool is_dataset(hid_t loc, const std::string& name) {
  const htri_t has = H5Lexists(loc, name.c_str(), H5P_DEFAULT);
  if (has <= 0) return false;
  const hid_t obj = H5Oopen(loc, name.c_str(), H5P_DEFAULT);
  if (obj < 0) return false;
  const bool ds = H5Iget_type(obj) == H5I_DATASET;
  H5Oclose(obj);
  return ds;
}

std::uint64_t extent_of(const Ctx& ctx, hid_t dset, const std::string& what) {
  Handle space = ctx.make(H5Dget_space(dset), H5Sclose, "getting the dataspace of " + what);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank != 1)
    throw ResultFileError(fmt::format("result file {}: {} is not 1-D", ctx.path, what));
  hsize_t dims[1] = {0};
  ctx.check(H5Sget_simple_extent_dims(space.get(), dims, nullptr), "getting the size of " + what);
  return dims[0];
}

std::vector<double> read_window(const Ctx& ctx, hid_t dset, std::uint64_t offset,
                                std::uint64_t count, const std::string& what) {
  std::vector<double> out(count);
  if (count == 0) return out;
  Handle file_space = ctx.make(H5Dget_space(dset), H5Sclose, "getting the dataspace of " + what);
  const hsize_t start[1] = {offset};
  const hsize_t n[1] = {count};
  ctx.check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, n, nullptr),
            "selecting samples of " + what);
  Handle mem_space = ctx.make(H5Screate_simple(1, n, nullptr), H5Sclose, "creating dataspace");
  ctx.check(H5Dread(dset, H5T_NATIVE_DOUBLE, mem_space.get(), file_space.get(), H5P_DEFAULT,
                    out.data()),
            "reading " + what);
  return out;
}

// One attribute as text: strings as they are (arrays newline-joined),
// numbers in the shortest form that reads back to the same value (arrays
// comma-joined).
std::string attribute_text(const Ctx& ctx, hid_t attr, const std::string& what) {
  Handle type = ctx.make(H5Aget_type(attr), H5Tclose, "getting the type of " + what);
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls == H5T_STRING) {
    std::string joined;
    const auto texts = read_strings(ctx, attr, Source::attribute, what);
    for (std::size_t i = 0; i < texts.size(); ++i) joined += (i ? "\n" : "") + texts[i];
    return joined;
  }
  Handle space = ctx.make(H5Aget_space(attr), H5Sclose, "getting the dataspace of " + what);
  const hssize_t count = H5Sget_simple_extent_npoints(space.get());
  if (count < 0) ctx.fail("counting " + what);
  const auto n = static_cast<std::size_t>(count);
  if (cls == H5T_FLOAT) {
    std::vector<double> v(n);
    if (n > 0) ctx.check(H5Aread(attr, H5T_NATIVE_DOUBLE, v.data()), "reading " + what);
    return fmt::format("{}", fmt::join(v, ","));
  }
  if (cls == H5T_INTEGER) {
    if (H5Tget_sign(type.get()) == H5T_SGN_NONE) {
      std::vector<unsigned long long> v(n);
      if (n > 0) ctx.check(H5Aread(attr, H5T_NATIVE_ULLONG, v.data()), "reading " + what);
      return fmt::format("{}", fmt::join(v, ","));
    }
    std::vector<long long> v(n);
    if (n > 0) ctx.check(H5Aread(attr, H5T_NATIVE_LLONG, v.data()), "reading " + what);
    return fmt::format("{}", fmt::join(v, ","));
  }
  return fmt::format("<{}>", dtype_name(type.get()));
}

// "<root>/<group>/<name>" for every group/name under root (a group of
// groups) whose children include all the given datasets, sorted.
std::vector<std::string> leaf_names(const Ctx& ctx, hid_t file, const char* root,
                                    std::initializer_list<const char*> datasets, bool one_level = false) {
  std::vector<std::string> names;
  if (!ctx.exists(file, root)) return names;
  Handle root_handle = ctx.make(H5Oopen(file, root, H5P_DEFAULT), H5Oclose,
                                std::string("opening ") + root);
  if (H5Iget_type(root_handle.get()) != H5I_GROUP) return names;
  for (const auto& group : child_names(ctx, root_handle.get(), root)) {
    const std::string group_path = std::string(root) + "/" + group;
    if (one_level) {
      // /fields/<name>/{step,time,value}: the names sit right under the root.
      bool complete = true;
      for (const char* d : datasets) complete = complete && is_dataset(file, group_path + "/" + d);
      if (complete) names.push_back(group);
      continue;
    }
    const hid_t group_handle = H5Oopen(file, group_path.c_str(), H5P_DEFAULT);
    if (group_handle < 0) continue;
    Handle owned(group_handle, H5Oclose);
    if (H5Iget_type(group_handle) != H5I_GROUP) continue;
    for (const auto& name : child_names(ctx, group_handle, group_path)) {
      const std::string path = group_path + "/" + name;
      bool complete = true;
      for (const char* d : datasets) complete = complete && is_dataset(file, path + "/" + d);
      if (complete) names.push_back(group + "/" + name);
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::vector<hsize_t> shape_of(const Ctx& ctx, hid_t dset, const std::string& what) {
  Handle space = ctx.make(H5Dget_space(dset), H5Sclose, "getting the dataspace of " + what);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) ctx.fail("getting the rank of " + what);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0)
    ctx.check(H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr),
              "getting the shape of " + what);
  return dims;
}

std::string normalize_name(std::string name, const char* root) {
  const std::string prefix = std::string(root) + "/";
  if (name.starts_with(prefix)) name.erase(0, prefix.size());
  while (name.starts_with('/')) name.erase(0, 1);
  while (name.ends_with('/')) name.pop_back();
  return name;
}

std::string normalize_series_name(std::string name) {
  return normalize_name(std::move(name), kObservables);
}

// Metadata reads in SWMR read mode (a file a writer has or had open). A
// live writer's half-written update passes on a re-read a moment later;
// 10 tries cover that. The default is 100, and HDF5 sleeps between tries,
// twice as long each time from 1 ns (1.10.8 for the superblock, later
// versions for all metadata): on a damaged superblock the 33rd sleep alone
// is 4 s, the 100 tries never end, and the sleeps hold HDF5's global lock.
// 10 tries sleep about 1 us in all.
constexpr unsigned kSwmrReadAttempts = 10;

Handle file_access(const Ctx& ctx, unsigned swmr_read_attempts) {
  Handle fapl = ctx.make(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "creating file access plist");
  // As the writer: use flock where there is one, do not fail where there
  // is none.
  ctx.check(H5Pset_file_locking(fapl.get(), true, true), "setting file locking");
  if (swmr_read_attempts > 0)
    ctx.check(H5Pset_metadata_read_attempts(fapl.get(), swmr_read_attempts), "capping metadata read attempts");
  return fapl;
}

// One lock per file for every reader of it in this process, by device and
// inode as HDF5 itself tells files apart: HDF5 shares one open file, and
// one object per dataset, among all the identifiers a process opens on the
// same file, and H5Drefresh (needed in SWMR mode to see a live writer's
// appends) evicts and reloads that dataset's metadata while other
// identifiers are open on it. Every identifier open on the dataset then
// (the refreshed one too) reads chunk 0's samples for each chunk after it
// (index 4096 on), with no error: issue 11's wrong ReadSeries replies, 8
// threads reading one finished file each through its own reader (then
// always in SWMR mode, so always refreshing). Finished files now open
// without SWMR and are never refreshed; a killed writer's file still is. HDF5's global lock does not help: it is held per call, and
// the identifiers stay open across calls. Holding this lock across each
// public call (recursive: read_series lists the series first) keeps one
// call at a time on a file's identifiers; HDF5 runs one call at a time
// anyway, so little is lost.
std::shared_ptr<std::recursive_mutex> lock_of_file(const std::filesystem::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return std::make_shared<std::recursive_mutex>();
  using Key = std::pair<dev_t, ino_t>;
  static std::mutex& registry_mutex = *new std::mutex;  // never destroyed: readers may outlive statics
  static auto& registry = *new std::map<Key, std::weak_ptr<std::recursive_mutex>>;
  const std::lock_guard guard(registry_mutex);
  std::erase_if(registry, [](const auto& entry) { return entry.second.expired(); });
  std::weak_ptr<std::recursive_mutex>& slot = registry[Key{st.st_dev, st.st_ino}];
  std::shared_ptr<std::recursive_mutex> lock = slot.lock();
  if (!lock) {
    lock = std::make_shared<std::recursive_mutex>();
    slot = lock;
  }
  return lock;
}

}  // namespace

Hdf5ResultReader::Hdf5ResultReader(const std::filesystem::path& path, std::string display_name)
    : file_(H5I_INVALID_HID),
      path_(path.string()),
      name_(display_name.empty() ? path.string() : std::move(display_name)) {
  QuietHdf5Errors quiet;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw ResultFileError(fmt::format("result file {} does not exist", name_));
  file_lock_ = lock_of_file(path);
  const std::lock_guard lock(*file_lock_);
  if (H5Fis_hdf5(path.c_str()) <= 0)
    throw ResultFileDamaged(fmt::format("result file {} is damaged or not an HDF5 file", name_));

  // A file its writer closed (every ended job's, unless the server was
  // killed during the run) opens plainly: no SWMR, so no metadata read is
  // ever retried. SWMR read mode retries a read whose checksum fails (see
  // kSwmrReadAttempts): opening every file so, a damaged one stalled every
  // HDF5 call in the process, the running jobs' writers included, and
  // SIGTERM's drain with them (issue 11).
  const Ctx ctx{name_, path_};
  Handle plain = file_access(ctx, 0);
  hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, plain.get());
  if (file < 0) {
    // Refused: the superblock says a writer has the file open (a live
    // one, or one killed before finish()), or the file is damaged. SWMR
    // read opens the first; its few retries are for a live writer's
    // half-written metadata and cost microseconds on a damaged file.
    const std::string plain_detail = scrubbed(hdf5_error_detail(), path_, name_);
    Handle swmr = file_access(ctx, kSwmrReadAttempts);
    file = H5Fopen(path.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, swmr.get());
    if (file < 0) {
      const std::string swmr_detail = scrubbed(hdf5_error_detail(), path_, name_);
      throw ResultFileDamaged(fmt::format(
          "cannot open result file {}: it is damaged or was never made crash-safe: {}{} (if the writer "
          "was killed before its run began, `h5clear -s` clears its open-for-write mark)",
          name_, plain_detail, swmr_detail == plain_detail ? "" : "; in SWMR read mode: " + swmr_detail));
    }
    swmr_ = true;
  }
  file_ = file;
  try {
    if (!ctx.exists(file, "/h5md"))
      throw ResultFileError(fmt::format("{} is not a result file (no /h5md)", name_));
  } catch (...) {
    H5Fclose(file);
    throw;
  }
}

Hdf5ResultReader::~Hdf5ResultReader() {
  QuietHdf5Errors quiet;
  const std::lock_guard lock(*file_lock_);
  if (file_ >= 0) H5Fclose(file_);
}

std::vector<DatasetSummary> Hdf5ResultReader::datasets() const {
  const std::lock_guard lock(*file_lock_);  // see lock_of_file
  QuietHdf5Errors quiet;
  const Ctx ctx{name_, path_};
  std::vector<std::string> paths;
  const herr_t r = H5Lvisit(
      file_, H5_INDEX_NAME, H5_ITER_INC,
      [](hid_t group, const char* name, const H5L_info_t* info, void* data) -> herr_t {
        // Soft and external links would name a dataset twice or leave the file.
        if (info->type == H5L_TYPE_HARD && is_dataset(group, name))
          static_cast<std::vector<std::string>*>(data)->push_back(std::string("/") + name);
        return 0;
      },
      &paths);
  ctx.check(r, "walking the file");
  std::sort(paths.begin(), paths.end());

  std::vector<DatasetSummary> out;
  for (const auto& p : paths) {
    Handle dset = ctx.make(H5Dopen2(file_, p.c_str(), H5P_DEFAULT), H5Dclose, "opening " + p);
    Handle type = ctx.make(H5Dget_type(dset.get()), H5Tclose, "getting the type of " + p);
    Handle space = ctx.make(H5Dget_space(dset.get()), H5Sclose, "getting the dataspace of " + p);
    DatasetSummary summary;
    summary.path = p;
    const int rank = H5Sget_simple_extent_ndims(space.get());
    if (rank < 0) ctx.fail("getting the rank of " + p);
    std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
    if (rank > 0) ctx.check(H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr),
                            "getting the shape of " + p);
    summary.shape.assign(dims.begin(), dims.end());
    summary.dtype = dtype_name(type.get());
    summary.unit = unit_of(ctx, dset.get(), p);
    out.push_back(std::move(summary));
  }
  return out;
}

std::vector<std::string> Hdf5ResultReader::series_names() const {
  const std::lock_guard lock(*file_lock_);  // see lock_of_file
  QuietHdf5Errors quiet;
  const Ctx ctx{name_, path_};
  return leaf_names(ctx, file_, kObservables, {"time", "value"});
}

SeriesData Hdf5ResultReader::read_series(const std::string& name, std::uint64_t offset,
                                         std::uint64_t limit) const {
  const std::lock_guard lock(*file_lock_);  // see lock_of_file
  const std::string short_name = normalize_series_name(name);
  const auto valid = series_names();
  if (!std::binary_search(valid.begin(), valid.end(), short_name)) {
    throw ResultFileError(fmt::format(
        "no series '{}' in result file {}; valid series: {}", name, name_,
        valid.empty() ? std::string("(none)") : fmt::format("{}", fmt::join(valid, ", "))));
  }
  QuietHdf5Errors quiet;
  const Ctx ctx{name_, path_};
  const std::string base = std::string(kObservables) + "/" + short_name;
  Handle time = ctx.make(H5Dopen2(file_, (base + "/time").c_str(), H5P_DEFAULT), H5Dclose,
                         "opening " + base + "/time");
  Handle value = ctx.make(H5Dopen2(file_, (base + "/value").c_str(), H5P_DEFAULT), H5Dclose,
                          "opening " + base + "/value");
  if (swmr_) {
    // A live writer may have extended the series since the file was
    // opened. Safe only because no other identifier of these datasets is
    // open in this process now (file_lock_, see lock_of_file).
    ctx.check(H5Drefresh(time.get()), "refreshing " + base + "/time");
    ctx.check(H5Drefresh(value.get()), "refreshing " + base + "/value");
  }

  SeriesData out;
  out.name = short_name;
  out.unit = unit_of(ctx, value.get(), base + "/value");
  // The writer extends time before value; while it runs (or after it was
  // killed between the two) only complete pairs count.
  out.total_samples = std::min(extent_of(ctx, time.get(), base + "/time"),
                               extent_of(ctx, value.get(), base + "/value"));
  const std::uint64_t start = std::min(offset, out.total_samples);
  const std::uint64_t available = out.total_samples - start;
  const std::uint64_t count = limit == 0 ? available : std::min(limit, available);
  out.time_s = read_window(ctx, time.get(), start, count, base + "/time");
  out.value = read_window(ctx, value.get(), start, count, base + "/value");
  return out;
}

std::vector<std::string> Hdf5ResultReader::frame_names() const { return frame_names_under(kParticles); }

std::vector<std::string> Hdf5ResultReader::field_names() const { return frame_names_under(kFields); }

std::vector<std::string> Hdf5ResultReader::frame_names_under(const char* root) const {
  const std::lock_guard lock(*file_lock_);  // see lock_of_file
  QuietHdf5Errors quiet;
  const Ctx ctx{name_, path_};
  return leaf_names(ctx, file_, root, {"step", "time", "value"}, std::string(root) == kFields);
}

FrameData Hdf5ResultReader::read_frames(const std::string& name, std::uint64_t offset, std::uint64_t limit) const {
  return read_frames_under(kParticles, name, offset, limit);
}

FrameData Hdf5ResultReader::read_field(const std::string& name, std::uint64_t offset, std::uint64_t limit) const {
  return read_frames_under(kFields, name, offset, limit);
}

FrameData Hdf5ResultReader::read_frames_under(const char* root, const std::string& name, std::uint64_t offset,
                                              std::uint64_t limit) const {
  const std::lock_guard lock(*file_lock_);  // see lock_of_file
  const std::string short_name = normalize_name(name, root);
  const auto valid = frame_names_under(root);
  if (!std::binary_search(valid.begin(), valid.end(), short_name)) {
    throw ResultFileError(fmt::format(
        "no frames '{}' in result file {}; valid frames: {}", name, name_,
        valid.empty() ? std::string("(none)") : fmt::format("{}", fmt::join(valid, ", "))));
  }
  QuietHdf5Errors quiet;
  const Ctx ctx{name_, path_};
  const std::string base = std::string(root) + "/" + short_name;
  auto open = [&](const char* leaf) {
    const std::string p = base + "/" + leaf;
    return ctx.make(H5Dopen2(file_, p.c_str(), H5P_DEFAULT), H5Dclose, "opening " + p);
  };
  Handle step = open("step");
  Handle time = open("time");
  Handle value = open("value");
  if (swmr_) {
    // A live writer may have appended frames since the file was opened
    // (safe under file_lock_, as in read_series).
    ctx.check(H5Drefresh(step.get()), "refreshing " + base + "/step");
    ctx.check(H5Drefresh(time.get()), "refreshing " + base + "/time");
    ctx.check(H5Drefresh(value.get()), "refreshing " + base + "/value");
  }

  FrameData out;
  out.name = short_name;
  out.unit = unit_of(ctx, value.get(), base + "/value");
  {
    Handle type = ctx.make(H5Dget_type(value.get()), H5Tclose, "getting the type of " + base);
    out.dtype = dtype_name(type.get());
    const H5T_class_t cls = H5Tget_class(type.get());
    if (cls != H5T_FLOAT && cls != H5T_INTEGER)
      throw ResultFileError(fmt::format("result file {}: {}/value is not numeric ({})", ctx.path,
                                        base, out.dtype));
  }
  // [frames, particles, components]; [frames, particles] is a scalar per
  // particle (H5MD allows both).
  const auto dims = shape_of(ctx, value.get(), base + "/value");
  if (dims.size() != 2 && dims.size() != 3)
    throw ResultFileError(fmt::format("result file {}: {}/value has rank {}, not 2 or 3",
                                      ctx.path, base, dims.size()));
  out.particles = dims[1];
  out.components = dims.size() == 3 ? dims[2] : 1;
  // The writer writes value, then time, then step; only frames complete in
  // all three count (a writer killed between them left a shorter one).
  out.total_frames = std::min({extent_of(ctx, step.get(), base + "/step"),
                               extent_of(ctx, time.get(), base + "/time"),
                               static_cast<std::uint64_t>(dims[0])});
  const std::uint64_t start = std::min(offset, out.total_frames);
  const std::uint64_t available = out.total_frames - start;
  const std::uint64_t count = limit == 0 ? available : std::min(limit, available);
  out.times = read_window(ctx, time.get(), start, count, base + "/time");
  out.steps.assign(count, 0);
  if (count > 0) {
    Handle file_space =
        ctx.make(H5Dget_space(step.get()), H5Sclose, "getting the dataspace of " + base + "/step");
    const hsize_t s[1] = {start};
    const hsize_t n[1] = {count};
    ctx.check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, s, nullptr, n, nullptr),
              "selecting frames of " + base + "/step");
    Handle mem_space = ctx.make(H5Screate_simple(1, n, nullptr), H5Sclose, "creating dataspace");
    ctx.check(H5Dread(step.get(), H5T_NATIVE_INT64, mem_space.get(), file_space.get(),
                      H5P_DEFAULT, out.steps.data()),
              "reading " + base + "/step");
  }
  const std::uint64_t per_frame = out.particles * out.components;
  out.values.assign(count * per_frame, 0.0);
  if (count > 0 && per_frame > 0) {
    Handle file_space = ctx.make(H5Dget_space(value.get()), H5Sclose,
                                 "getting the dataspace of " + base + "/value");
    std::vector<hsize_t> s(dims.size(), 0), n(dims.begin(), dims.end());
    s[0] = start;
    n[0] = count;
    ctx.check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, s.data(), nullptr, n.data(),
                                  nullptr),
              "selecting frames of " + base + "/value");
    const hsize_t total[1] = {count * per_frame};
    Handle mem_space =
        ctx.make(H5Screate_simple(1, total, nullptr), H5Sclose, "creating dataspace");
    // HDF5 converts int32 (and any other numeric type) to double.
    ctx.check(H5Dread(value.get(), H5T_NATIVE_DOUBLE, mem_space.get(), file_space.get(),
                      H5P_DEFAULT, out.values.data()),
              "reading " + base + "/value");
  }
  return out;
}

std::string Hdf5ResultReader::scene_json() const {
  const std::lock_guard lock(*file_lock_);  // see lock_of_file
  QuietHdf5Errors quiet;
  const Ctx ctx{name_, path_};
  if (!ctx.path_exists(file_, "/parameters/scene"))
    throw ResultFileError(fmt::format("result file {} has no /parameters/scene", ctx.path));
  Handle dset = ctx.make(H5Dopen2(file_, "/parameters/scene", H5P_DEFAULT), H5Dclose,
                         "opening /parameters/scene");
  const auto texts = read_strings(ctx, dset.get(), Source::dataset, "/parameters/scene");
  return texts.empty() ? std::string() : texts.front();
}

std::vector<std::string> Hdf5ResultReader::effects() const {
  const std::lock_guard lock(*file_lock_);  // see lock_of_file
  QuietHdf5Errors quiet;
  const Ctx ctx{name_, path_};
  // Absent in a file whose writer died before begin(): no effects recorded.
  if (!ctx.path_exists(file_, "/parameters/effects")) return {};
  Handle dset = ctx.make(H5Dopen2(file_, "/parameters/effects", H5P_DEFAULT), H5Dclose,
                         "opening /parameters/effects");
  return read_strings(ctx, dset.get(), Source::dataset, "/parameters/effects");
}

std::map<std::string, std::string> Hdf5ResultReader::run_info() const {
  const std::lock_guard lock(*file_lock_);  // see lock_of_file
  QuietHdf5Errors quiet;
  const Ctx ctx{name_, path_};
  std::map<std::string, std::string> info;
  if (!ctx.path_exists(file_, "/parameters/run")) return info;
  Handle run = ctx.make(H5Oopen(file_, "/parameters/run", H5P_DEFAULT), H5Oclose,
                        "opening /parameters/run");
  std::vector<std::string> names;
  hsize_t idx = 0;
  ctx.check(H5Aiterate2(
                run.get(), H5_INDEX_NAME, H5_ITER_INC, &idx,
                [](hid_t, const char* attr_name, const H5A_info_t*, void* data) -> herr_t {
                  static_cast<std::vector<std::string>*>(data)->emplace_back(attr_name);
                  return 0;
                },
                &names),
            "listing the attributes of /parameters/run");
  for (const auto& n : names) {
    const std::string what = "/parameters/run attribute " + n;
    Handle attr = ctx.make(H5Aopen(run.get(), n.c_str(), H5P_DEFAULT), H5Aclose, "opening " + what);
    info[n] = attribute_text(ctx, attr.get(), what);
  }
  return info;
}

}  // namespace sonodem::io

namespace sonodem::io {

std::pair<std::vector<double>, std::vector<double>> Hdf5ResultReader::field_grid() const {
  const std::lock_guard lock(*file_lock_);  // see lock_of_file
  QuietHdf5Errors quiet;
  const Ctx ctx{name_, path_};
  std::pair<std::vector<double>, std::vector<double>> out;
  if (!ctx.exists(file_, "/fields/grid/r_m") || !ctx.exists(file_, "/fields/grid/z_m")) return out;
  for (auto [path, dst] : {std::pair{"/fields/grid/r_m", &out.first}, std::pair{"/fields/grid/z_m", &out.second}}) {
    Handle dset = ctx.make(H5Dopen2(file_, path, H5P_DEFAULT), H5Dclose, std::string("opening ") + path);
    *dst = read_window(ctx, dset.get(), 0, extent_of(ctx, dset.get(), path), path);
  }
  return out;
}

}  // namespace sonodem::io
