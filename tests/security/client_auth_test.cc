// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// The token file parser, bearer parsing, constant-time comparison, the token
// store and the per-client job counts (server/client_auth.h), without gRPC.

#include "server/client_auth.h"

#include <gtest/gtest.h>

#include <random>
#include <string>

#include "absl/strings/str_cat.h"

namespace pocketing::server {
namespace {

constexpr char kToken[] = "0123456789abcdef0123";

TEST(ParseTokenFileTest, ReadsTokensNamesLimitsAndComments) {
  absl::StatusOr<std::vector<TokenEntry>> entries = ParseTokenFile(
      "# clients\n\n0123456789abcdef0123 cam-frontend max_running=2 max_queued=3\r\n"
      "  abcdefghijklmnopqrstu\tfreecad   # trailing comment\n");
  ASSERT_TRUE(entries.ok()) << entries.status();
  ASSERT_EQ(entries->size(), 2u);
  EXPECT_EQ((*entries)[0].token, kToken);
  EXPECT_EQ((*entries)[0].client.name, "cam-frontend");
  EXPECT_EQ((*entries)[0].client.limits.max_running, 2u);
  EXPECT_EQ((*entries)[0].client.limits.max_queued, 3u);
  EXPECT_EQ((*entries)[1].client.name, "freecad");
  EXPECT_EQ((*entries)[1].client.limits.max_running, 0u);
}

TEST(ParseTokenFileTest, RefusesBadLinesNamingTheLineNeverTheToken) {
  struct Case {
    const char* text;
    const char* want;
  };
  for (const Case& c : {
           Case{"", "holds no token"},
           Case{"# only a comment\n", "holds no token"},
           Case{"0123456789abcdef0123\n", "line 1: expected TOKEN NAME"},
           Case{"short name\n", "line 1: the token must be"},
           Case{"\n0123456789abcdef0123 bad/name\n", "line 2: the client name"},
           Case{"0123456789abcdef0123 a max_running=x\n", "max_running must be an integer"},
           Case{"0123456789abcdef0123 a max_queued=-1\n", "max_queued must be an integer"},
           Case{"0123456789abcdef0123 a max_running=99999999999\n", "max_running must be"},
           Case{"0123456789abcdef0123 a colour=red\n", "unknown option"},
           Case{"0123456789abcdef0123 a max_running\n", "unknown option"},
           Case{"0123456789abcdef0123 a\n0123456789abcdef0123 b\n",
                "line 2: the token of client b"},
           Case{"0123456789abcdef\x01\x02 a\n", "line 1: the token must be"},
       }) {
    SCOPED_TRACE(c.text);
    absl::StatusOr<std::vector<TokenEntry>> entries = ParseTokenFile(c.text);
    ASSERT_FALSE(entries.ok());
    EXPECT_EQ(entries.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(entries.status().message().find(c.want), absl::string_view::npos) << entries.status();
    EXPECT_EQ(entries.status().message().find("0123456789abcdef"), absl::string_view::npos)
        << "the message quotes a token: " << entries.status();
  }
}

TEST(ParseTokenFileTest, MissingFileIsNamed) {
  absl::StatusOr<std::vector<TokenEntry>> entries = LoadTokenFile("/nonexistent/tokens");
  ASSERT_FALSE(entries.ok());
  EXPECT_NE(entries.status().message().find("/nonexistent/tokens"), absl::string_view::npos);
}

TEST(ParseBearerTest, TakesTheBearerSchemeOnly) {
  EXPECT_EQ(ParseBearer("Bearer abc").value_or("?"), "abc");
  EXPECT_EQ(ParseBearer("bearer  abc ").value_or("?"), "abc");
  EXPECT_FALSE(ParseBearer("Basic abc").has_value());
  EXPECT_FALSE(ParseBearer("Bearer ").has_value());
  EXPECT_FALSE(ParseBearer("Bearer").has_value());
  EXPECT_FALSE(ParseBearer("").has_value());
  EXPECT_FALSE(ParseBearer("abc").has_value());
}

TEST(ConstantTimeEqualsTest, ComparesWholeStrings) {
  EXPECT_TRUE(ConstantTimeEquals("", ""));
  EXPECT_TRUE(ConstantTimeEquals("abc", "abc"));
  EXPECT_FALSE(ConstantTimeEquals("abc", "abd"));
  EXPECT_FALSE(ConstantTimeEquals("abc", "ab"));
  EXPECT_FALSE(ConstantTimeEquals("ab", "abc"));
  EXPECT_FALSE(ConstantTimeEquals("", "a"));
  EXPECT_FALSE(ConstantTimeEquals(std::string("a\0b", 3), std::string("a\0c", 3)));
}

TEST(TokenStoreTest, LooksUpAndReplaces) {
  TokenStore store;
  EXPECT_FALSE(store.Lookup(kToken).has_value());
  store.Replace(*ParseTokenFile(absl::StrCat(kToken, " alice max_running=1\n")));
  std::optional<ClientIdentity> alice = store.Lookup(kToken);
  ASSERT_TRUE(alice.has_value());
  EXPECT_EQ(alice->name, "alice");
  EXPECT_EQ(alice->limits.max_running, 1u);
  EXPECT_FALSE(store.Lookup("0123456789abcdef012").has_value());
  EXPECT_FALSE(store.Lookup("0123456789abcdef01234").has_value());
  store.Replace(*ParseTokenFile("zyxwvutsrqponmlkjihg bob\n"));
  EXPECT_FALSE(store.Lookup(kToken).has_value());
  EXPECT_EQ(store.size(), 1u);
}

TEST(ClientLimiterTest, CountsEachClientAgainstItsOwnLimit) {
  ClientLimiter limiter;
  ClientIdentity alice{"alice", {1, 1}};
  ClientIdentity bob{"bob", {}};
  uint32_t in_server = 0;
  EXPECT_TRUE(limiter.TryAdmit(alice, &in_server));
  EXPECT_TRUE(limiter.TryAdmit(alice, &in_server));
  EXPECT_FALSE(limiter.TryAdmit(alice, &in_server));
  EXPECT_EQ(in_server, 2u);
  for (int i = 0; i < 100; ++i) EXPECT_TRUE(limiter.TryAdmit(bob, &in_server));
  limiter.Release("alice");
  EXPECT_EQ(limiter.in_server("alice"), 1u);
  EXPECT_TRUE(limiter.TryAdmit(alice, &in_server));
  limiter.Release("alice");
  limiter.Release("alice");
  limiter.Release("alice");  // one too many: ignored
  EXPECT_EQ(limiter.in_server("alice"), 0u);
  EXPECT_EQ(limiter.in_server("bob"), 100u);
}

// A cheap deterministic fuzz in every test run (tests/fuzz/token_fuzzer.cc is
// the libFuzzer target): random byte edits of a valid file never crash the
// parser, and no error message quotes the token.
TEST(ParseTokenFileTest, RandomEditsNeverCrashNorQuoteTheToken) {
  const std::string seed = absl::StrCat("# c\n", kToken, " alice max_running=2 max_queued=1\n");
  std::mt19937 random(25);
  for (int n = 0; n < 20000; ++n) {
    std::string text = seed;
    const int edits = 1 + static_cast<int>(random() % 4);
    for (int e = 0; e < edits; ++e) {
      const size_t at = random() % (text.size() + 1);
      switch (random() % 3) {
        case 0:
          text.insert(at, 1, static_cast<char>(random() % 256));
          break;
        case 1:
          if (at < text.size()) text.erase(at, 1);
          break;
        default:
          if (at < text.size()) text[at] = static_cast<char>(random() % 256);
      }
    }
    absl::StatusOr<std::vector<TokenEntry>> entries = ParseTokenFile(text);
    if (!entries.ok()) {
      ASSERT_EQ(entries.status().message().find(kToken), absl::string_view::npos)
          << entries.status();
    }
    (void)ParseBearer(text);
  }
}

}  // namespace
}  // namespace pocketing::server
