// Why Hdf5ResultReader serialises the calls on one file (issue 11, item 1):
// HDF5 shares one dataset object among all the identifiers a process opens
// on it, even through separate H5Fopen calls, and H5Drefresh on one of them
// (the reader's way to see a live writer's appends in SWMR mode) leaves
// every identifier open at that moment reading chunk 0's samples for the
// chunks after it. Shown here on HDF5 itself, without threads; then the
// reader, from many threads on a file that opens in SWMR mode (a killed
// writer's), reads every sample right. And a damaged file fails at once
// with ResultFileDamaged, naming the file by its display name only.
#include "io/hdf5_result_reader.hpp"
#include "io/hdf5_result_writer.hpp"

#include <hdf5.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "support/temp_dir.hpp"

namespace sonodem::io {
namespace {

constexpr std::uint64_t kSamples = 12001;  // three of the writer's 4096-sample chunks

double time_of(std::uint64_t i) { return static_cast<double>(i) * 1e-8; }
double value_of(std::uint64_t i) { return 1.0 + static_cast<double>(i); }

// As a running job writes: a batch of samples per flush (the chunk index
// grows over many flushes, as in every real result file).
void append_in_flushed_batches(Hdf5ResultWriter& w, SeriesId id) {
  for (std::uint64_t begin = 0; begin < kSamples; begin += 1000) {
    std::vector<double> t, v;
    for (std::uint64_t i = begin; i < std::min(begin + 1000, kSamples); ++i) {
      t.push_back(time_of(i));
      v.push_back(value_of(i));
    }
    w.append(id, t, v);
    w.flush();
  }
}

// A result file whose writer was killed after its last flush: it keeps the
// SWMR-write mark, so a reader opens it in SWMR read mode and refreshes.
void write_killed(const std::string& path) {
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    try {
      Hdf5ResultWriter w(path, "{}", 1e9);
      const SeriesId id = w.declare_series("bubble", "radius", "m");
      w.begin();
      append_in_flushed_batches(w, id);
      ::raise(SIGKILL);  // with the file open: w's destructor would close it
    } catch (...) {
      ::_exit(3);
    }
    ::_exit(4);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "writer exited " << WEXITSTATUS(status);
  // The file still carries the writer's SWMR mark: it opens only in SWMR
  // read mode, where the reader refreshes.
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t plain = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (plain >= 0) H5Fclose(plain);
  ASSERT_LT(plain, 0) << "the killed writer's file opens without SWMR";
}

void write_finished(const std::string& path) {
  Hdf5ResultWriter w(path, "{}", 1e9);
  const SeriesId id = w.declare_series("bubble", "radius", "m");
  w.begin();
  append_in_flushed_batches(w, id);
  w.finish(RunReport{}, "");
}

// The first sample of the dataset that is not time_of(i), or -1.
long long first_wrong(hid_t dset) {
  std::vector<double> out(kSamples, -1.0);
  if (H5Dread(dset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) return -2;
  for (std::uint64_t i = 0; i < kSamples; ++i)
    if (out[i] != time_of(i)) return static_cast<long long>(i);
  return -1;
}

TEST(Hdf5ReaderSharing, RefreshWithASecondIdentifierOpenReadsChunkZeroAgain) {
  test_support::TempDir dir;
  const std::string path = dir / "killed.h5";
  write_killed(path);
  const char* time = "/observables/bubble/radius/time";
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  // Two files opened separately, as two readers do: HDF5 shares them.
  const hid_t f1 = H5Fopen(path.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, H5P_DEFAULT);
  const hid_t f2 = H5Fopen(path.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, H5P_DEFAULT);
  ASSERT_GE(f1, 0);
  ASSERT_GE(f2, 0);
  {
    // One identifier alone refreshes and reads right.
    const hid_t a = H5Dopen2(f1, time, H5P_DEFAULT);
    ASSERT_GE(H5Drefresh(a), 0);
    EXPECT_EQ(first_wrong(a), -1);
    H5Dclose(a);
  }
  const hid_t a = H5Dopen2(f1, time, H5P_DEFAULT);
  const hid_t b = H5Dopen2(f2, time, H5P_DEFAULT);
  EXPECT_EQ(first_wrong(b), -1);
  ASSERT_GE(H5Drefresh(a), 0);
  // Both now read chunk 0 (time 0, 1e-8, ...) again at sample 4096: this
  // is what HDF5 1.10 does, and what the reader's per-file lock prevents.
  // If a later HDF5 reads right here, the lock is no longer needed for it.
  EXPECT_EQ(first_wrong(a), 4096);
  EXPECT_EQ(first_wrong(b), 4096);
  H5Dclose(a);
  H5Dclose(b);
  {
    // Once no identifier is open, a new one reads right again.
    const hid_t c = H5Dopen2(f1, time, H5P_DEFAULT);
    EXPECT_EQ(first_wrong(c), -1);
    H5Dclose(c);
  }
  H5Fclose(f1);
  H5Fclose(f2);
}

// Readers on 8 threads, each its own, on a file read in SWMR mode (so
// every read_series refreshes): without the per-file lock most of these
// reads returned chunk 0's samples from 4096 on.
TEST(Hdf5ReaderSharing, ManyReadersOnManyThreadsReadEverySampleOfAKilledWritersFile) {
  test_support::TempDir dir;
  const std::string path = dir / "killed.h5";
  write_killed(path);
  std::vector<double> expected_time, expected_value;
  for (std::uint64_t i = 0; i < kSamples; ++i) {
    expected_time.push_back(time_of(i));
    expected_value.push_back(value_of(i));
  }
  std::atomic<int> wrong{0};
  std::atomic<int> ready{8};
  std::vector<std::thread> threads;
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&] {
      ready.fetch_sub(1);
      while (ready.load() > 0) std::this_thread::yield();
      for (int round = 0; round < 30; ++round) {
        try {
          Hdf5ResultReader reader(path);
          const SeriesData s = reader.read_series("bubble/radius");
          if (s.time_s != expected_time || s.value != expected_value) wrong.fetch_add(1);
        } catch (const std::exception&) {
          wrong.fetch_add(1);
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(wrong.load(), 0) << "of 240 reads";
}

// Superblock v3 bytes after the signature, covered by its checksum.
void damage_superblock(const std::string& path) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(12);
  const std::string garbage(16, '\x5a');
  f.write(garbage.data(), static_cast<std::streamsize>(garbage.size()));
  ASSERT_TRUE(f.good());
}

TEST(Hdf5ReaderSharing, DamagedFileFailsAtOnceNamingOnlyItsDisplayName) {
  test_support::TempDir dir;
  const std::string path = dir / "job-000007.h5";
  write_finished(path);
  EXPECT_EQ(Hdf5ResultReader(path, "job-000007.h5").read_series("bubble/radius").total_samples, kSamples);
  damage_superblock(path);
  try {
    Hdf5ResultReader reader(path, "job-000007.h5");
    FAIL() << "a damaged superblock opened";
  } catch (const ResultFileDamaged& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("job-000007.h5"), std::string::npos) << message;
    EXPECT_NE(message.find("damaged"), std::string::npos) << message;
    EXPECT_EQ(message.find(dir.path.string()), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace sonodem::io
