#include "service/token_table.hpp"

#include <fmt/format.h>
#include <openssl/crypto.h>
#include <openssl/evp.h>

#include <cctype>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

namespace sonodem::service {
namespace {

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool valid_user(std::string_view user) {
  if (user.empty() || user.size() > 64) return false;
  for (char c : user) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.' && c != '@') return false;
  }
  return true;
}

}  // namespace

Sha256 sha256(std::string_view bytes) {
  Sha256 out{};
  unsigned int size = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), out.data(), &size, EVP_sha256(), nullptr) != 1 || size != out.size()) {
    throw std::runtime_error("SHA-256 failed (OpenSSL EVP_Digest)");
  }
  return out;
}

std::string to_hex(const Sha256& digest) {
  std::string out;
  out.reserve(2 * digest.size());
  for (unsigned char b : digest) out += fmt::format("{:02x}", b);
  return out;
}

TokenTable TokenTable::load(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("--auth-tokens {}: cannot read the file", path.string()));
  std::ostringstream text;
  text << in.rdbuf();
  return parse(text.str(), path.string());
}

TokenTable TokenTable::parse(std::string_view text, const std::string& source) {
  TokenTable table;
  std::set<std::string> users;
  std::istringstream lines{std::string(text)};
  std::string line;
  int number = 0;
  while (std::getline(lines, line)) {
    ++number;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream words(line);
    std::vector<std::string> w;
    for (std::string word; words >> word;) w.push_back(word);
    if (w.empty()) continue;
    const auto fail = [&](const std::string& why) {
      return std::runtime_error(fmt::format("--auth-tokens {} line {}: {} (expected: sha256:<64 hex digits> <user> [admin])",
                                            source, number, why));
    };
    if (w.size() < 2 || w.size() > 3) throw fail(fmt::format("{} words", w.size()));
    constexpr std::string_view kPrefix = "sha256:";
    if (w[0].rfind(kPrefix, 0) != 0 || w[0].size() != kPrefix.size() + 64) {
      throw fail("the first word is not sha256: and 64 hex digits (the file holds hashes, never tokens)");
    }
    Entry entry{};
    for (std::size_t i = 0; i < 32; ++i) {
      const int hi = hex_value(w[0][kPrefix.size() + 2 * i]);
      const int lo = hex_value(w[0][kPrefix.size() + 2 * i + 1]);
      if (hi < 0 || lo < 0) throw fail("the hash has a character that is not a hex digit");
      entry.hash[i] = static_cast<unsigned char>(hi * 16 + lo);
    }
    if (!valid_user(w[1])) throw fail(fmt::format("user '{}' is not 1..64 of [A-Za-z0-9_.@-]", w[1]));
    if (!users.insert(w[1]).second) throw fail(fmt::format("user '{}' appears twice", w[1]));
    entry.caller.user = w[1];
    if (w.size() == 3) {
      if (w[2] != "admin") throw fail(fmt::format("role '{}': the only role is admin", w[2]));
      entry.caller.admin = true;
    }
    table.entries_.push_back(std::move(entry));
  }
  if (table.entries_.empty()) {
    throw std::runtime_error(fmt::format("--auth-tokens {}: no users (nobody could use the server)", source));
  }
  return table;
}

std::optional<Caller> TokenTable::find(std::string_view token) const {
  const Sha256 digest = sha256(token);
  const Entry* match = nullptr;
  // Every entry is compared, whether or not one matched already.
  for (const auto& e : entries_) {
    if (CRYPTO_memcmp(e.hash.data(), digest.data(), digest.size()) == 0) match = &e;
  }
  if (!match) return std::nullopt;
  return match->caller;
}

std::optional<std::string_view> bearer_token(std::string_view authorization) {
  constexpr std::string_view kScheme = "bearer ";
  if (authorization.size() <= kScheme.size()) return std::nullopt;
  for (std::size_t i = 0; i < kScheme.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(authorization[i])) != kScheme[i]) return std::nullopt;
  }
  std::string_view token = authorization.substr(kScheme.size());
  while (!token.empty() && token.front() == ' ') token.remove_prefix(1);
  while (!token.empty() && token.back() == ' ') token.remove_suffix(1);
  if (token.empty()) return std::nullopt;
  return token;
}

}  // namespace sonodem::service
