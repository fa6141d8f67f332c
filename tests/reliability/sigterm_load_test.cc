// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// SIGTERM under load: a real pocketd process (tests/load/pocketd_process.h)
// on 127.0.0.1, both workers busy with long jobs, a full queue and clients
// still sending short jobs, receives SIGTERM. Every call must end either
// complete (OK, the summary last, its level count equal to the levels
// received) or UNAVAILABLE with no summary (cancelled at the end of the grace
// period, or refused while draining, or refused by a server that is gone),
// or, for a call refused at once by the full queue, RESOURCE_EXHAUSTED with
// nothing streamed, or, for a call that races with the final shutdown,
// CANCELLED with nothing streamed:
// nothing half-written, nothing hung. pocketd exits with status 0 within the
// grace period plus a bound for the final flush.

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "tests/load/pocketd_process.h"
#include "tests/server/server_test_util.h"

#ifndef POCKETD_PATH
#error "POCKETD_PATH must name the pocketd binary"
#endif

namespace pocketing::server {
namespace {

using std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

constexpr milliseconds kGrace(250);
// kExitBound bounds the time from SIGTERM to exit: the grace, then the
// server's flush of cancelled calls and its shutdown (pocketing_server.h).
constexpr milliseconds kExitBound(kGrace + milliseconds(15000));
// kCallDeadline bounds every call, so that a hang fails the test instead of
// stalling it.
constexpr milliseconds kCallDeadline(60000);

// LongJob: a 100 x 100 rectangle at h = 0.05 (2001^2 nodes, ~250 levels of
// ~8000 points): 1.2-1.3 s of pocketd's time alone on the development
// machine (2026-12-17), several times the 0.25 s grace. With a grace of 1 s
// the two running jobs had come to finish within it now and then, and the
// test to count fewer than five cancelled.
v1::GenerateToolpathRequest LongJob() {
  return testing::RectangleRequest(100, 100, 0.5, 0.2, 0.05);
}

// ShortJob: a few milliseconds of work.
v1::GenerateToolpathRequest ShortJob() { return testing::RectangleRequest(20, 10, 1, 1, 0.1); }

// Outcome is one call as its client saw it.
struct Outcome {
  grpc::StatusCode code = grpc::StatusCode::OK;
  std::string message;
  int levels = 0;
  bool summary_last = false;
  int64_t summary_levels = -1;
  bool summary_elsewhere = false;  // a summary that is not the last event
};

// Call runs one call to its end. `accepted` (when given) counts the call once
// its first event (the `accepted` event, sent only for a job the pool took)
// arrives, `streaming` once its first level does.
Outcome Call(v1::PocketingService::Stub& stub, const v1::GenerateToolpathRequest& request,
             std::atomic<int>* accepted, std::atomic<int>* streaming) {
  Outcome out;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + kCallDeadline);
  std::unique_ptr<grpc::ClientReader<v1::GenerateToolpathResponse>> reader =
      stub.GenerateToolpath(&context, request);
  v1::GenerateToolpathResponse event;
  bool counted = false;
  bool first = true;
  bool last_was_summary = false;
  while (reader->Read(&event)) {
    if (first && accepted != nullptr) accepted->fetch_add(1);
    first = false;
    if (last_was_summary) out.summary_elsewhere = true;
    last_was_summary = event.has_summary();
    if (event.has_level()) {
      ++out.levels;
      if (!counted && streaming != nullptr) {
        streaming->fetch_add(1);
        counted = true;
      }
    }
    if (event.has_summary()) out.summary_levels = event.summary().level_count();
  }
  out.summary_last = last_was_summary;
  const grpc::Status status = reader->Finish();
  out.code = status.error_code();
  out.message = status.error_message();
  return out;
}

// RemovedAtEnd removes the file at `path` when it goes out of scope.
struct RemovedAtEnd {
  ~RemovedAtEnd() { std::remove(path.c_str()); }
  std::string path;
};

TEST(SigtermUnderLoadTest, EveryCallEndsCompleteOrUnavailableAndPocketdExitsZero) {
  // Declared before the server, so it goes after the server has stopped.
  const RemovedAtEnd log{::testing::TempDir() + "/sigterm_load_pocketd_" +
                         std::to_string(getpid()) + ".log"};
  absl::StatusOr<load::PocketdProcess> server = load::PocketdProcess::Start(
      POCKETD_PATH,
      {"--workers=2", "--queue=3", "--grace=0.25", "--max-grid-nodes=4200000", "--log-level=info"},
      log.path, milliseconds(30000));
  ASSERT_TRUE(server.ok()) << server.status().message();
  auto channel = testing::Channel(server->address());
  auto stub = v1::PocketingService::NewStub(channel);

  std::mutex mu;
  std::vector<Outcome> outcomes;
  std::atomic<int> long_accepted{0};
  std::atomic<int> long_streaming{0};
  std::atomic<bool> stop_short{false};
  std::vector<std::thread> clients;
  // Two long jobs for the two workers, three more for the queue.
  for (int i = 0; i < 5; ++i) {
    clients.emplace_back([&] {
      Outcome o = Call(*stub, LongJob(), &long_accepted, &long_streaming);
      std::lock_guard<std::mutex> lock(mu);
      outcomes.push_back(o);
    });
  }
  // Every long job must hold its place (running or queued) before the short
  // jobs start: a short job in a queue slot would have a long one refused.
  ASSERT_TRUE(testing::WaitUntil([&] { return long_accepted.load() >= 5; }, milliseconds(30000)));
  // Two clients sending short jobs until well after SIGTERM (each loop ends
  // after 200 calls at most, or when told).
  for (int i = 0; i < 2; ++i) {
    clients.emplace_back([&] {
      for (int n = 0; n < 200 && !stop_short.load(); ++n) {
        Outcome o = Call(*stub, ShortJob(), nullptr, nullptr);
        std::lock_guard<std::mutex> lock(mu);
        outcomes.push_back(o);
      }
    });
  }

  // SIGTERM once both workers stream their long jobs.
  ASSERT_TRUE(testing::WaitUntil([&] { return long_streaming.load() >= 2; }, milliseconds(30000)));
  const Clock::time_point sigterm = Clock::now();
  ASSERT_TRUE(server->Signal(SIGTERM));
  const int exit_status = server->WaitExit(kExitBound);
  const auto took = std::chrono::duration_cast<milliseconds>(Clock::now() - sigterm);
  stop_short.store(true);
  for (std::thread& t : clients) t.join();

  EXPECT_EQ(exit_status, 0) << server->Log();
  EXPECT_LE(took, kExitBound);

  std::map<grpc::StatusCode, int> by_code;
  for (const Outcome& o : outcomes) {
    ++by_code[o.code];
    EXPECT_FALSE(o.summary_elsewhere);
    if (o.code == grpc::StatusCode::OK) {
      EXPECT_TRUE(o.summary_last);
      EXPECT_EQ(o.summary_levels, o.levels);
    } else if (o.code == grpc::StatusCode::RESOURCE_EXHAUSTED ||
               o.code == grpc::StatusCode::CANCELLED) {
      // Refused at once by a full queue (before SIGTERM), or a call that
      // raced with the final shutdown, which gRPC cancels before the service
      // has seen it (the client library retries it like UNAVAILABLE):
      // nothing streamed.
      EXPECT_EQ(o.levels, 0) << o.message;
      EXPECT_EQ(o.summary_levels, -1) << o.message;
    } else {
      EXPECT_EQ(o.code, grpc::StatusCode::UNAVAILABLE) << o.message;
      EXPECT_EQ(o.summary_levels, -1) << "a summary on a call that failed: " << o.message;
    }
  }
  // The long jobs were running or queued at SIGTERM and cannot end within
  // the grace: at least those five end UNAVAILABLE.
  EXPECT_GE(by_code[grpc::StatusCode::UNAVAILABLE], 5);
  std::printf(
      "SIGTERM to exit: %lld ms; calls: %d OK, %d UNAVAILABLE, %d RESOURCE_EXHAUSTED, %zu in all\n",
      static_cast<long long>(took.count()), by_code[grpc::StatusCode::OK],
      by_code[grpc::StatusCode::UNAVAILABLE], by_code[grpc::StatusCode::RESOURCE_EXHAUSTED],
      outcomes.size());
  for (const auto& [code, n] : by_code) std::printf("  status %d: %d calls\n", code, n);
  EXPECT_NE(server->Log().find("SIGTERM: draining"), std::string::npos) << server->Log();
}

}  // namespace
}  // namespace pocketing::server
