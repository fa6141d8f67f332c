// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// Every hostile request of the table (bad_input_cases.h) against ONE
// in-process pocketd with the limits it ships with, in sequence, then a good
// job that must still come out exactly as core computes it.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "server/pocketing_server.h"
#include "server/rpc_status.h"
#include "tests/reliability/bad_input_cases.h"
#include "tests/reliability/raw_stream.h"
#include "tests/server/server_test_util.h"
#include "tests/testing/fixtures.h"

namespace pocketing::server {
namespace {

using testing::BadInputCase;
using testing::StreamResult;

// CheckOutcome checks one case's stream against the table.
void CheckOutcome(const BadInputCase& c, const StreamResult& got) {
  ASSERT_EQ(got.status.error_code(), c.code) << got.status.error_message();
  const std::optional<google::rpc::BadRequest> bad = FindBadRequest(got.status);
  const std::optional<google::rpc::ErrorInfo> info = FindErrorInfo(got.status);
  if (c.code != grpc::StatusCode::OK) {
    // A refused request streams nothing, not even an accepted event.
    EXPECT_TRUE(got.events.empty()) << got.events.size() << " events";
    EXPECT_FALSE(got.status.error_message().empty());
  }
  switch (c.code) {
    case grpc::StatusCode::INVALID_ARGUMENT: {
      if (c.detail.empty()) {
        // The request is not a message at all: no field to name.
        EXPECT_FALSE(bad.has_value());
        EXPECT_NE(got.status.error_message().find("not a valid"), std::string::npos)
            << got.status.error_message();
        break;
      }
      ASSERT_TRUE(bad.has_value()) << "no google.rpc.BadRequest: " << got.status.error_message();
      bool named = false;
      std::string fields;
      for (const auto& v : bad->field_violations()) {
        named |= v.field() == c.detail;
        fields += v.field() + " (" + v.description() + "); ";
        EXPECT_FALSE(v.field().empty());
        EXPECT_FALSE(v.description().empty());
      }
      EXPECT_TRUE(named) << "want " << c.detail << ", got " << fields;
      break;
    }
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      if (c.detail.empty()) {
        EXPECT_FALSE(info.has_value()) << info->reason();
      } else {
        ASSERT_TRUE(info.has_value()) << got.status.error_message();
        EXPECT_EQ(info->reason(), c.detail);
      }
      break;
    case grpc::StatusCode::OK: {
      ASSERT_GE(got.events.size(), 2u);
      EXPECT_TRUE(got.events.front().has_accepted());
      ASSERT_TRUE(got.events.back().has_summary());
      const v1::JobSummary& summary = got.events.back().summary();
      const int levels = static_cast<int>(got.events.size()) - 2;
      EXPECT_EQ(summary.level_count(), static_cast<uint32_t>(levels));
      for (size_t k = 1; k + 1 < got.events.size(); ++k) {
        EXPECT_TRUE(got.events[k].has_level()) << "event " << k;
      }
      if (c.levels >= 0) {
        EXPECT_EQ(levels, c.levels);
      } else {
        EXPECT_GE(levels, 1);
      }
      if (!c.detail.empty()) {
        bool warned = false;
        for (const std::string& w : summary.warnings()) {
          warned |= w.find(c.detail) != std::string::npos;
        }
        EXPECT_TRUE(warned) << "no warning mentions \"" << c.detail << "\"";
      }
      break;
    }
    default:
      EXPECT_FALSE(bad.has_value());
      break;
  }
}

TEST(BadInputTest, EveryCaseGetsItsStatusAndTheServerStillAnswersAGoodJob) {
  // The shipped limits (16 MiB requests, 10^5 segment pieces, 4096^2 grid
  // nodes), on 127.0.0.1:0.
  ServerOptions options;
  options.listen = "127.0.0.1:0";
  options.workers = 2;
  options.queue_capacity = 4;
  std::unique_ptr<PocketingServer> server = testing::StartTestServer(options);
  ASSERT_NE(server, nullptr);
  const std::shared_ptr<grpc::Channel> channel = testing::Channel(server->address());

  const std::vector<BadInputCase> cases = testing::BadInputCases();
  ASSERT_GE(cases.size(), 40u);
  std::set<std::string> names;
  uint64_t invalid = 0, too_large = 0, completed = 0;
  for (const BadInputCase& c : cases) {
    SCOPED_TRACE(c.name);
    EXPECT_TRUE(names.insert(c.name).second) << "duplicate case name";
    const std::string bytes = c.bytes();
    const StreamResult got = testing::RawStream(channel, bytes, std::chrono::seconds(120));
    std::printf("%-40s %10zu bytes  %-18s %6.3f s  %s\n", c.name.c_str(), bytes.size(),
                got.status.ok() ? "OK" : std::to_string(got.status.error_code()).c_str(),
                got.total_seconds, got.status.error_message().substr(0, 100).c_str());
    CheckOutcome(c, got);
    // What the service itself saw (gRPC refuses oversized requests before
    // the service is called).
    if (c.code == grpc::StatusCode::INVALID_ARGUMENT) ++invalid;
    if (c.code == grpc::StatusCode::RESOURCE_EXHAUSTED && !c.detail.empty()) ++too_large;
    if (c.code == grpc::StatusCode::OK) ++completed;
  }
  const ServiceStats stats = server->service().stats();
  EXPECT_EQ(stats.rejected_invalid, invalid);
  EXPECT_EQ(stats.rejected_too_large, too_large);
  EXPECT_EQ(stats.completed, completed);
  EXPECT_EQ(stats.accepted, completed);
  EXPECT_EQ(stats.failed, 0u);

  // The server still answers a good job, exactly as core computes it.
  auto stub = v1::PocketingService::NewStub(channel);
  v1::GenerateToolpathRequest request = testing::ValidBaseRequest();
  request.set_label("after the storm");
  const StreamResult good = testing::RunStream(*stub, request, std::chrono::seconds(60));
  Pocket pocket;
  pocket.boundary = pocketing::testing::RectangleLoop(0, 0, 40, 30);
  pocket.islands.push_back(pocketing::testing::CircleLoop({20, 15}, 3));
  pocket.islands.push_back(pocketing::testing::RectangleLoop(5, 5, 10, 10));
  ToolpathOptions core_options;
  core_options.scheme = Scheme::kMultiStencil;
  core_options.tool_radius = 1.0;
  core_options.stepover = 1.0;
  core_options.grid_resolution = 0.5;
  const testing::CoreRun core =
      testing::RunCore(pocket, core_options, options.limits.max_grid_nodes);
  ASSERT_GE(core.levels.size(), 5u);
  testing::ExpectStreamMatchesCore(good, core, "after the storm");
  EXPECT_EQ(server->pool().workers(), 2u);
  EXPECT_TRUE(server->Drain(std::chrono::seconds(10)).finished_in_grace);
}

// A call that carries no request message at all (the client half-closes at
// once) is INVALID_ARGUMENT saying so, and the server goes on serving.
TEST(BadInputTest, CallWithoutARequestMessageIsInvalidArgument) {
  ServerOptions options = testing::TestServerOptions(1, 1);
  options.listen = "127.0.0.1:0";
  std::unique_ptr<PocketingServer> server = testing::StartTestServer(options);
  ASSERT_NE(server, nullptr);
  const std::shared_ptr<grpc::Channel> channel = testing::Channel(server->address());
  const StreamResult got = testing::StreamWithoutRequest(channel, std::chrono::seconds(30));
  EXPECT_EQ(got.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
      << got.status.error_message();
  EXPECT_NE(got.status.error_message().find("no GenerateToolpathRequest"), std::string::npos)
      << got.status.error_message();
  EXPECT_TRUE(got.events.empty());
  EXPECT_EQ(server->service().stats().rejected_invalid, 1u);
  auto stub = v1::PocketingService::NewStub(channel);
  const StreamResult good =
      testing::RunStream(*stub, testing::ValidBaseRequest(), std::chrono::seconds(60));
  EXPECT_TRUE(good.status.ok()) << good.status.error_message();
}

// The auth table (bad_input_cases.h AuthCases) against one in-process
// pocketd with --auth-tokens: each call gets its status, no message quotes a
// token, and the server goes on serving the right token.
TEST(BadInputTest, EveryAuthCaseGetsItsStatusAndTheServerStillServes) {
  std::string dir = (std::filesystem::temp_directory_path() / "pocketing-badauth-XXXXXX").string();
  ASSERT_NE(mkdtemp(dir.data()), nullptr);
  const std::string tokens = dir + "/tokens";
  {
    std::ofstream out(tokens);
    out << testing::AuthTokenFile();
  }
  ServerOptions options = testing::TestServerOptions(2, 4);
  options.listen = "127.0.0.1:0";
  options.auth_tokens_file = tokens;
  std::unique_ptr<PocketingServer> server = testing::StartTestServer(options);
  std::filesystem::remove_all(dir);  // read at start
  ASSERT_NE(server, nullptr);
  const std::shared_ptr<grpc::Channel> channel = testing::Channel(server->address());
  const std::string bytes = testing::ValidBaseRequest().SerializeAsString();

  // The limited client's one job, held running by a client that reads
  // nothing after the accepted event.
  auto slow = v1::PocketingService::NewStub(testing::SlowReaderChannel(server->address()));
  grpc::ClientContext held_context;
  held_context.AddMetadata("authorization", std::string("Bearer ") + testing::kAuthLimitedToken);
  held_context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
  auto held =
      slow->GenerateToolpath(&held_context, testing::RectangleRequest(100, 20, 0.5, 0.5, 0.05));
  v1::GenerateToolpathResponse accepted;
  ASSERT_TRUE(held->Read(&accepted) && accepted.has_accepted());

  const std::vector<testing::AuthCase> cases = testing::AuthCases();
  uint64_t unauthenticated = 0, client_limit = 0, completed = 0;
  std::set<std::string> names;
  for (const testing::AuthCase& c : cases) {
    SCOPED_TRACE(c.name);
    EXPECT_TRUE(names.insert(c.name).second) << "duplicate case name";
    std::vector<std::pair<std::string, std::string>> metadata;
    for (const std::string& value : c.authorization) metadata.emplace_back("authorization", value);
    const StreamResult got = testing::RawStream(channel, bytes, std::chrono::seconds(60), metadata);
    std::printf("%-40s %-18s %s\n", c.name.c_str(),
                got.status.ok() ? "OK" : std::to_string(got.status.error_code()).c_str(),
                got.status.error_message().substr(0, 100).c_str());
    ASSERT_EQ(got.status.error_code(), c.code) << got.status.error_message();
    const std::string& message = got.status.error_message();
    EXPECT_EQ(message.find(testing::kAuthToken), std::string::npos) << message;
    EXPECT_EQ(message.find(testing::kAuthLimitedToken), std::string::npos) << message;
    switch (c.code) {
      case grpc::StatusCode::UNAUTHENTICATED:
        ++unauthenticated;
        EXPECT_TRUE(got.events.empty());
        EXPECT_NE(message.find(c.detail), std::string::npos) << message;
        break;
      case grpc::StatusCode::RESOURCE_EXHAUSTED: {
        ++client_limit;
        EXPECT_TRUE(got.events.empty());
        const std::optional<google::rpc::ErrorInfo> info = FindErrorInfo(got.status);
        ASSERT_TRUE(info.has_value()) << message;
        EXPECT_EQ(info->reason(), c.detail);
        EXPECT_EQ(info->metadata().at("client"), "limited");
        break;
      }
      case grpc::StatusCode::OK:
        ++completed;
        ASSERT_GE(got.events.size(), 3u);
        EXPECT_TRUE(got.events.front().has_accepted());
        EXPECT_TRUE(got.events.back().has_summary());
        break;
      default:
        ADD_FAILURE() << "no case expects " << got.status.error_code();
    }
  }
  EXPECT_GE(unauthenticated, 8u);
  EXPECT_EQ(client_limit, 1u);
  const ServiceStats stats = server->service().stats();
  EXPECT_EQ(stats.rejected_unauthenticated, unauthenticated);
  EXPECT_EQ(stats.rejected_client_limit, client_limit);
  EXPECT_EQ(stats.completed, completed);
  EXPECT_EQ(server->pool().running(), 1u);  // the held job, still running

  // The held job is cancelled; the limited client is served again.
  held_context.TryCancel();
  while (held->Read(&accepted)) {
  }
  held->Finish();
  ASSERT_TRUE(testing::WaitUntil(
      [&] {
        return testing::RawStream(
                   channel, bytes, std::chrono::seconds(60),
                   {{"authorization", std::string("Bearer ") + testing::kAuthLimitedToken}})
            .status.ok();
      },
      std::chrono::seconds(20)));
  EXPECT_TRUE(server->Drain(std::chrono::seconds(10)).finished_in_grace);
}

}  // namespace
}  // namespace pocketing::server
