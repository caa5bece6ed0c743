// The tokens file (service/token_table.hpp) and the error messages a
// client may see (service/error_hygiene.hpp), without a server.
#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>
#include <string>

#include "service/error_hygiene.hpp"
#include "service/token_table.hpp"

namespace sonodem::service {
namespace {

std::string hash_of(const std::string& token) { return "sha256:" + to_hex(sha256(token)); }

TEST(TokenTable, Sha256MatchesTheStandardVector) {
  // FIPS 180-2, appendix B.1.
  EXPECT_EQ(to_hex(sha256("abc")), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(TokenTable, FindsUsersByTokenAndKnowsAdmins) {
  const auto table = TokenTable::parse("# users\n" + hash_of("a-token") + " alice\n\n" + hash_of("r-token") +
                                           "  root admin   # the operator\n",
                                       "test");
  EXPECT_EQ(table.size(), 2u);
  ASSERT_TRUE(table.find("a-token"));
  EXPECT_EQ(table.find("a-token")->user, "alice");
  EXPECT_FALSE(table.find("a-token")->admin);
  EXPECT_TRUE(table.find("r-token")->admin);
  EXPECT_FALSE(table.find("a-tokeN"));
  EXPECT_FALSE(table.find(""));
  // The hash itself is not a token.
  EXPECT_FALSE(table.find(hash_of("a-token")));
}

TEST(TokenTable, RefusesBadLinesNamingTheLine) {
  const auto message = [](const std::string& text) {
    try {
      TokenTable::parse(text, "tokens.txt");
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message("\nplain-token alice\n").find("tokens.txt line 2"), std::string::npos);
  EXPECT_NE(message(hash_of("x") + "\n").find("1 words"), std::string::npos);
  EXPECT_NE(message(hash_of("x") + " alice owner\n").find("role 'owner'"), std::string::npos);
  EXPECT_NE(message(hash_of("x") + " alice\n" + hash_of("y") + " alice\n").find("twice"), std::string::npos);
  EXPECT_NE(message(hash_of("x") + " al/ice\n").find("user 'al/ice'"), std::string::npos);
  EXPECT_NE(message("sha256:" + std::string(64, 'g') + " alice\n").find("hex digit"), std::string::npos);
  EXPECT_NE(message("# nobody\n").find("no users"), std::string::npos);
}

TEST(TokenTable, BearerTokenReadsOnlyTheBearerScheme) {
  EXPECT_EQ(bearer_token("Bearer abc").value_or("-"), "abc");
  EXPECT_EQ(bearer_token("bearer  abc ").value_or("-"), "abc");
  EXPECT_FALSE(bearer_token("Basic abc"));
  EXPECT_FALSE(bearer_token("Bearer "));
  EXPECT_FALSE(bearer_token("abc"));
}

TEST(ErrorHygiene, CutsTheDataDirAndCapsTheLength) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "sonodem-hygiene-data";
  set_private_data_dir(dir);
  const std::string abs = std::filesystem::weakly_canonical(dir).string();
  EXPECT_EQ(public_message("cannot open " + abs + "/results/job-000001.h5: gone"),
            "cannot open results/job-000001.h5: gone");
  EXPECT_EQ(public_message("no space in " + abs), "no space in the data directory");
  // Only the whole directory name: a sibling with a longer name stays.
  EXPECT_EQ(public_message(abs + "2/x"), abs + "2/x");
  const std::string capped = public_message(std::string(5000, 'x'));
  EXPECT_EQ(capped.size(), kMaxErrorMessageBytes);
  EXPECT_EQ(capped.substr(capped.size() - 15), "... (truncated)");
  // A cut never splits a UTF-8 character (protobuf strings must stay UTF-8).
  std::string umlauts;
  while (umlauts.size() < 5000) umlauts += "\xc3\xa4";  // ä
  const std::string cut = public_message(umlauts);
  EXPECT_LE(cut.size(), kMaxErrorMessageBytes);
  EXPECT_EQ((cut.size() - 15) % 2, 0u);
  set_private_data_dir({});
}

}  // namespace
}  // namespace sonodem::service
