#include "service/error_hygiene.hpp"

#include <algorithm>
#include <cctype>
#include <mutex>
#include <vector>

namespace sonodem::service {
namespace {

constexpr std::string_view kTruncated = "... (truncated)";

struct PrivatePaths {
  std::mutex mutex;
  std::vector<std::string> prefixes;  // longest first, each without a trailing '/'
};

PrivatePaths& private_paths() {
  static PrivatePaths paths;
  return paths;
}

// Replaces `what` where it is a whole path (not followed by more of a
// file name: "/data" in "/data2" stays).
void replace_paths(std::string& text, std::string_view what, std::string_view with) {
  if (what.empty()) return;
  std::size_t at = text.find(what);
  while (at != std::string::npos) {
    const std::size_t end = at + what.size();
    const bool whole = what.back() == '/' || end == text.size() ||
                       !(std::isalnum(static_cast<unsigned char>(text[end])) || text[end] == '_' ||
                         text[end] == '-' || text[end] == '.');
    if (whole) {
      text.replace(at, what.size(), with);
      at = text.find(what, at + with.size());
    } else {
      at = text.find(what, end);
    }
  }
}

}  // namespace

void set_private_data_dir(const std::filesystem::path& data_dir) {
  std::vector<std::string> prefixes;  // empty data_dir: nothing to hide
  const auto add = [&](std::filesystem::path p) {
    std::string s = p.lexically_normal().string();
    while (s.size() > 1 && s.back() == '/') s.pop_back();
    if (s.empty() || s == "." || s == "/") return;
    prefixes.push_back(s);
  };
  // Absolute spellings only: a relative one ("data") would match inside
  // ordinary words. The server makes its data dir absolute at startup, so
  // the paths it builds are absolute too.
  if (!data_dir.empty()) {
    std::error_code ec;
    add(std::filesystem::absolute(data_dir, ec));
    if (const auto canonical = std::filesystem::weakly_canonical(data_dir, ec); !ec) add(canonical);
  }
  std::sort(prefixes.begin(), prefixes.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  prefixes.erase(std::unique(prefixes.begin(), prefixes.end()), prefixes.end());
  auto& paths = private_paths();
  std::lock_guard lock(paths.mutex);
  paths.prefixes = std::move(prefixes);
}

std::string public_message(std::string_view message) {
  std::string out(message);
  {
    auto& paths = private_paths();
    std::lock_guard lock(paths.mutex);
    // "DIR/results/x.h5" becomes "results/x.h5"; DIR alone "the data directory".
    for (const auto& p : paths.prefixes) replace_paths(out, p + "/", "");
    for (const auto& p : paths.prefixes) replace_paths(out, p, "the data directory");
  }
  if (out.size() > kMaxErrorMessageBytes) {
    std::size_t cut = kMaxErrorMessageBytes - kTruncated.size();
    // Not inside a UTF-8 sequence: protobuf strings must stay valid UTF-8.
    while (cut > 0 && (static_cast<unsigned char>(out[cut]) & 0xC0) == 0x80) --cut;
    out.resize(cut);
    out += kTruncated;
  }
  return out;
}

void make_public(v1::Job& job) {
  if (job.has_error()) job.mutable_error()->set_message(public_message(job.error().message()));
  if (job.has_sweep_summary()) {
    for (auto& row : *job.mutable_sweep_summary()->mutable_rows()) row.set_error(public_message(row.error()));
  }
}

}  // namespace sonodem::service
