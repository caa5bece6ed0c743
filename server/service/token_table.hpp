// Bearer-token authentication: the users of a server started with
// --auth-tokens FILE. The file maps SHA-256 hashes of tokens to user
// names, one user a line, so neither the file nor the server's memory
// holds a usable token:
//
//   # comment
//   sha256:<64 hex digits of sha256(token)> <user> [admin]
//
// A request's "authorization: Bearer <token>" is hashed and compared with
// every entry in constant time (CRYPTO_memcmp, no early exit), so the
// timing tells nothing about which bytes of which hash matched.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "service/caller.hpp"

namespace sonodem::service {

using Sha256 = std::array<unsigned char, 32>;

// OpenSSL's EVP SHA-256 (the libcrypto gRPC itself links).
Sha256 sha256(std::string_view bytes);
std::string to_hex(const Sha256& digest);

class TokenTable {
 public:
  struct Entry {
    Sha256 hash;
    Caller caller;
  };

  // Parses the file; std::runtime_error naming the line and what is wrong
  // with it (a bad hash, a missing user, an unknown role, a user twice).
  static TokenTable load(const std::filesystem::path& path);
  static TokenTable parse(std::string_view text, const std::string& source);

  // The caller of a token; nullopt for an unknown one.
  std::optional<Caller> find(std::string_view token) const;
  std::size_t size() const { return entries_.size(); }

 private:
  std::vector<Entry> entries_;
};

// The token of an "authorization" metadata value "Bearer <token>" (the
// scheme case-insensitive, as HTTP has it); nullopt for any other form.
std::optional<std::string_view> bearer_token(std::string_view authorization);

}  // namespace sonodem::service
