// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "server/pocketd_flags.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace pocketing::server {
namespace {

TEST(PocketdFlagsTest, DefaultsWithNoArguments) {
  absl::StatusOr<PocketdFlags> f = ParsePocketdFlags({});
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_EQ(f->server.listen, "127.0.0.1:50051");
  EXPECT_EQ(f->server.workers, 0u);
  EXPECT_EQ(f->server.queue_capacity, kDefaultQueueCapacity);
  EXPECT_EQ(f->server.limits.max_grid_nodes, kDefaultMaxGridNodes);
  EXPECT_EQ(f->grace, std::chrono::seconds(30));
  EXPECT_EQ(f->log_level, "info");
  EXPECT_EQ(f->retain_march_mib, 512u);
  EXPECT_FALSE(f->help);
}

TEST(PocketdFlagsTest, EveryFlagBothSpellings) {
  absl::StatusOr<PocketdFlags> f = ParsePocketdFlags(
      {"--listen=0.0.0.0:0", "--workers", "3", "--queue=7", "--max-grid-nodes", "1000000",
       "--max-segments=500", "--max-request-bytes=65536", "--grace=2.5", "--stall-timeout", "4",
       "--log-level=debug", "--port-file", "/tmp/p", "--retain-march-memory", "0"});
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_EQ(f->server.listen, "0.0.0.0:0");
  EXPECT_EQ(f->server.workers, 3u);
  EXPECT_EQ(f->server.queue_capacity, 7u);
  EXPECT_EQ(f->server.limits.max_grid_nodes, 1000000u);
  EXPECT_EQ(f->server.limits.request.max_segments, 500u);
  EXPECT_EQ(f->server.max_request_bytes, 65536u);
  EXPECT_EQ(f->grace, std::chrono::milliseconds(2500));
  EXPECT_EQ(f->server.stall_timeout, std::chrono::seconds(4));
  EXPECT_EQ(f->log_level, "debug");
  EXPECT_EQ(f->port_file, "/tmp/p");
  EXPECT_EQ(f->retain_march_mib, 0u);
}

TEST(PocketdFlagsTest, ErrorsNameTheFlag) {
  const std::vector<std::vector<std::string>> bad = {{"--workers=-1"},
                                                     {"--workers=many"},
                                                     {"--queue"},
                                                     {"--grace=-3"},
                                                     {"--log-level=verbose"},
                                                     {"--max-grid-nodes=0"},
                                                     {"--listen=noport"},
                                                     {"--frobnicate=1"},
                                                     {"positional"},
                                                     {"--stall-timeout=0"},
                                                     {"--max-request-bytes=12"},
                                                     {"--retain-march-memory=-1"},
                                                     {"--retain-march-memory=99999999"}};
  for (const auto& args : bad) {
    absl::StatusOr<PocketdFlags> f = ParsePocketdFlags(args);
    ASSERT_FALSE(f.ok()) << args[0];
    EXPECT_EQ(f.status().code(), absl::StatusCode::kInvalidArgument);
    const std::string name = args[0].substr(0, args[0].find('='));
    EXPECT_NE(f.status().message().find(name), std::string::npos) << f.status();
  }
}

TEST(PocketdFlagsTest, HelpDocumentsEveryFlag) {
  absl::StatusOr<PocketdFlags> f = ParsePocketdFlags({"--help"});
  ASSERT_TRUE(f.ok());
  EXPECT_TRUE(f->help);
  const std::string usage = PocketdUsage();
  for (const char* flag : {"--listen", "--workers", "--queue", "--max-grid-nodes", "--max-segments",
                           "--max-request-bytes", "--grace", "--stall-timeout", "--log-level",
                           "--port-file", "--retain-march-memory", "--help"}) {
    EXPECT_NE(usage.find(flag), std::string::npos) << flag;
  }
}

}  // namespace
}  // namespace pocketing::server
