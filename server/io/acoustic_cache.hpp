// The acoustic stage's outputs kept between jobs (issue 5, "Reuse"): an
// HDF5 file per distinct acoustic input, in a directory, named by a hash of
// that input.
//
// The key is the part of the validated scene the acoustic stage depends on
// (acoustic_stage_key): everything particle-side (particles, cluster
// packing and size, pulse, DEM numerics and contact laws, fluid forces,
// particle snapshots, the sweep) is cleared from a copy of the scene with
// every default explicit, and what is left is serialized deterministically.
// The cluster grid (or centres) stays: it fixes the points the stage traces.
// A version tag in front makes records of an older solver miss instead of
// being replayed.
//
// Each file stores its full key, and load() compares it: a hash collision
// is a miss, never a wrong replay. Files are written to a temporary name and
// renamed, so a crash leaves no half record under a real name; a file that
// cannot be read is deleted and counts as a miss. The directory is kept
// under a byte budget, least recently used first.
#pragma once

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <map>
#include <string>

#include "acoustic_stage/acoustic_stage_record.hpp"
#include "sonodem/v1/scene.pb.h"

namespace sonodem::io {

// Bump when the acoustic stage's results change for the same inputs.
// 3: the traces carry the bubble integrator's step-mean wall acceleration
// (traces/wall_acceleration) and the stage writes cluster_NNNN/pulse_acceleration.
inline constexpr const char* kAcousticStageVersion = "sonodem-acoustic-3";

// The key of a validated scene (every default explicit, see
// scene_codec.hpp's PreparedScene::validated).
std::string acoustic_stage_key(const v1::Scene& validated);
// 16 hex digits (FNV-1a, 64 bit) of a key: the record's file name.
std::string acoustic_stage_key_hash(const std::string& key);

class AcousticCacheDirectory final : public AcousticStageCache {
 public:
  explicit AcousticCacheDirectory(std::filesystem::path directory,
                                  std::uintmax_t byte_budget = std::uintmax_t{4} << 30);
  ~AcousticCacheDirectory() override;
  AcousticCacheDirectory(const AcousticCacheDirectory&) = delete;
  AcousticCacheDirectory& operator=(const AcousticCacheDirectory&) = delete;

  // Reservations are flock()s on a lock file beside each record, so they
  // hold across processes (every job runs in its own) as well as threads.
  std::optional<AcousticStageRecord> load(const std::string& key,
                                          const StopRequested& stop_requested = {}) override;
  // Never throws for I/O: a record that cannot be written is reported on
  // stderr and the key released (the next job recomputes).
  void store(const std::string& key, const AcousticStageRecord& record) override;
  void release(const std::string& key) override;

  const std::filesystem::path& directory() const { return directory_; }
  std::filesystem::path path_of(const std::string& key) const;

 private:
  void trim_to_budget();

  std::filesystem::path directory_;
  std::uintmax_t byte_budget_;
  std::mutex mutex_;
  std::map<std::string, int> computing_;  // keys reserved by a load() miss: their locked fd
};

}  // namespace sonodem::io
