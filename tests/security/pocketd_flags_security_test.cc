// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// pocketd's security and logging flags: --auth-health (a boolean flag that
// never takes the next argument) and --log-format, and their errors.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "server/pocketd_flags.h"

namespace pocketing::server {
namespace {

TEST(PocketdSecurityFlagsTest, AuthHealthIsABooleanFlag) {
  absl::StatusOr<PocketdFlags> f =
      ParsePocketdFlags({"--auth-health", "--auth-tokens", "tokens", "--log-format=json"});
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_TRUE(f->server.auth_health);
  EXPECT_EQ(f->server.auth_tokens_file, "tokens");
  EXPECT_EQ(f->log_format, "json");

  f = ParsePocketdFlags({"--auth-health=false"});
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_FALSE(f->server.auth_health);
  f = ParsePocketdFlags({"--auth-health=true"});
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_TRUE(f->server.auth_health);
  // The last flag of the line.
  f = ParsePocketdFlags({"--auth-health"});
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_TRUE(f->server.auth_health);

  f = ParsePocketdFlags({});
  ASSERT_TRUE(f.ok());
  EXPECT_FALSE(f->server.auth_health);
  EXPECT_EQ(f->log_format, "text");
}

TEST(PocketdSecurityFlagsTest, BadValuesNameTheFlag) {
  for (const auto& [args, flag] : std::vector<std::pair<std::vector<std::string>, std::string>>{
           {{"--auth-health=yes"}, "--auth-health=yes"},
           {{"--log-format=xml"}, "--log-format=xml"},
           {{"--log-format="}, "--log-format="},
           {{"--log-format"}, "--log-format needs a value"},
       }) {
    absl::StatusOr<PocketdFlags> f = ParsePocketdFlags(args);
    ASSERT_FALSE(f.ok()) << args[0];
    EXPECT_EQ(f.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(f.status().message().find(flag), absl::string_view::npos) << f.status();
  }
}

TEST(PocketdSecurityFlagsTest, UsageDocumentsTheFlags) {
  const std::string usage = PocketdUsage();
  EXPECT_NE(usage.find("--auth-health=true|false"), std::string::npos);
  EXPECT_NE(usage.find("--log-format=text|json"), std::string::npos);
}

}  // namespace
}  // namespace pocketing::server
