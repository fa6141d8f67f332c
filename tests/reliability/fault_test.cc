// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// Faults against an in-process pocketd on 127.0.0.1:0: clients that vanish
// (a client process killed mid-stream or while queued), a client that stops
// reading (a client process frozen with SIGSTOP), deadlines that pass during
// validation and while the march computes, and workers that throw.
//
// What tests/server/pocketing_service_test.cc already shows is not repeated:
// a client-side cancel mid-stream, a deadline passing while queued or while
// the worker waits on a slow reader, an in-process stalled reader.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <new>
#include <numbers>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "server/internal/fault_injection.h"
#include "server/job_runner.h"
#include "server/pocketing_server.h"
#include "server/worker_pool.h"
#include "tests/server/server_test_util.h"

#ifndef FAULT_CLIENT_PATH
#error "FAULT_CLIENT_PATH must name the fault_client binary"
#endif

namespace pocketing::server {
namespace {

using std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;
using testing::OpenStream;
using testing::StreamResult;
using testing::WaitUntil;

constexpr milliseconds kWait(20000);  // bound of every wait for the server

// BlockingJob is the job fault_client sends: ~19 levels of ~5000 points each,
// far more than a non-reading client's window.
v1::GenerateToolpathRequest BlockingJob() {
  return testing::RectangleRequest(100, 20, 0.5, 0.5, 0.05);
}

// ClientProcess is a fault_client child whose stdout the test reads.
class ClientProcess {
 public:
  ClientProcess(const std::string& address, const std::string& mode) {
    int fds[2];
    EXPECT_EQ(pipe2(fds, O_CLOEXEC), 0);
    std::vector<std::string> args = {FAULT_CLIENT_PATH, address, mode};
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_ = fork();
    if (pid_ == 0) {
      dup2(fds[1], 1);
      execv(argv[0], argv.data());
      _exit(127);
    }
    close(fds[1]);
    out_ = fds[0];
  }
  ~ClientProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      int status = 0;
      waitpid(pid_, &status, 0);
    }
    close(out_);
  }

  // ReadLine returns the child's next stdout line, or "" after `timeout`
  // (or at its end).
  std::string ReadLine(milliseconds timeout) {
    const Clock::time_point give_up = Clock::now() + timeout;
    for (;;) {
      const size_t eol = buffer_.find('\n');
      if (eol != std::string::npos) {
        std::string line = buffer_.substr(0, eol);
        buffer_.erase(0, eol + 1);
        return line;
      }
      const auto left = std::chrono::duration_cast<milliseconds>(give_up - Clock::now()).count();
      if (left <= 0) return "";
      pollfd p = {out_, POLLIN, 0};
      if (poll(&p, 1, static_cast<int>(left)) <= 0) continue;
      char chunk[256];
      const ssize_t n = read(out_, chunk, sizeof chunk);
      if (n <= 0) return "";
      buffer_.append(chunk, static_cast<size_t>(n));
    }
  }

  void Signal(int signal_number) { kill(pid_, signal_number); }

  // Kill kills the child with SIGKILL and reaps it.
  void Kill() {
    kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
  }

 private:
  pid_t pid_ = -1;
  int out_ = -1;
  std::string buffer_;
};

class FaultTest : public ::testing::Test {
 protected:
  void Start(const ServerOptions& options) {
    server_ = testing::StartTestServer(options);
    ASSERT_NE(server_, nullptr);
    stub_ = v1::PocketingService::NewStub(testing::Channel(server_->address()));
    slow_stub_ = v1::PocketingService::NewStub(testing::SlowReaderChannel(server_->address()));
  }
  ServiceStats Stats() const { return server_->service().stats(); }
  bool PoolIdle() const { return server_->pool().running() == 0 && server_->pool().waiting() == 0; }

  // ExpectGoodJob checks that a small job still runs to its summary.
  void ExpectGoodJob() {
    const StreamResult r = testing::RunStream(*stub_, testing::RectangleRequest(20, 10, 1, 1, 0.1),
                                              milliseconds(30000));
    ASSERT_TRUE(r.status.ok()) << r.status.error_message();
    EXPECT_TRUE(r.events.back().has_summary());
  }

  std::unique_ptr<PocketingServer> server_;
  std::unique_ptr<v1::PocketingService::Stub> stub_;
  std::unique_ptr<v1::PocketingService::Stub> slow_stub_;
};

// --- Clients that vanish.

TEST_F(FaultTest, ClientKilledMidStreamFreesTheWorker) {
  Start(testing::TestServerOptions(1, 2));
  ClientProcess client(server_->address(), "hold-after-level");
  ASSERT_EQ(client.ReadLine(kWait), "accepted");
  ASSERT_EQ(client.ReadLine(kWait), "level 0");
  // The job is running and soon blocked on the client's full window.
  EXPECT_EQ(server_->pool().running(), 1u);
  client.Kill();
  // The kernel closes the connection: the call is cancelled and the worker
  // stops within one level's work.
  EXPECT_TRUE(WaitUntil([this] { return Stats().client_cancelled == 1 && PoolIdle(); }, kWait));
  EXPECT_EQ(Stats().completed, 0u);
  ExpectGoodJob();
}

TEST_F(FaultTest, ClientKilledWhileQueuedLeavesTheQueue) {
  Start(testing::TestServerOptions(1, 2));
  // The one worker is held by a job whose (in-process) client reads slowly.
  OpenStream running(*slow_stub_, BlockingJob());
  v1::GenerateToolpathResponse event;
  ASSERT_TRUE(running.Read(&event));
  ASSERT_TRUE(WaitUntil([this] { return server_->pool().running() == 1; }, kWait));

  ClientProcess client(server_->address(), "hold-after-accepted");
  ASSERT_EQ(client.ReadLine(kWait), "accepted");
  EXPECT_EQ(server_->pool().waiting(), 1u);
  client.Kill();
  EXPECT_TRUE(WaitUntil([this] { return server_->pool().waiting() == 0; }, kWait));
  EXPECT_TRUE(WaitUntil([this] { return Stats().client_cancelled == 1; }, kWait));
  // The running job is untouched and completes once read.
  const StreamResult rest = running.ReadAll();
  EXPECT_TRUE(rest.status.ok()) << rest.status.error_message();
  EXPECT_TRUE(rest.events.back().has_summary());
  EXPECT_EQ(Stats().completed, 1u);
}

// --- A client that stops reading.

TEST_F(FaultTest, FrozenClientIsCutOffAfterTheStallTimeout) {
  ServerOptions options = testing::TestServerOptions(1, 2);
  options.stall_timeout = milliseconds(500);
  options.max_unsent_levels = 2;
  Start(options);
  ClientProcess client(server_->address(), "pause-then-read");
  ASSERT_EQ(client.ReadLine(kWait), "accepted");
  client.Signal(SIGSTOP);  // frozen: its connection stays open, nothing is read
  const Clock::time_point frozen = Clock::now();
  ASSERT_TRUE(WaitUntil([this] { return Stats().client_stalled == 1 && PoolIdle(); }, kWait));
  const double freed_after = std::chrono::duration<double>(Clock::now() - frozen).count();
  // The worker waited for the stall timeout, not much longer.
  EXPECT_GE(freed_after, 0.4);
  EXPECT_LT(freed_after, 5.0);
  client.Signal(SIGCONT);
  // The client then reads what had reached it and an error, never a summary.
  std::string line;
  for (int i = 0; i < 100; ++i) {
    line = client.ReadLine(kWait);
    if (line.rfind("status", 0) == 0 || line.empty()) break;
  }
  ASSERT_EQ(line.rfind("status", 0), 0u) << line;
  EXPECT_EQ(line.find("status 0 "), std::string::npos) << line;
  EXPECT_NE(line.find("summary 0"), std::string::npos) << line;
  EXPECT_EQ(Stats().completed, 0u);
  ExpectGoodJob();
}

// --- Deadlines.

TEST_F(FaultTest, DeadlinePassingDuringValidationRunsNothing) {
  Start(testing::TestServerOptions(1, 2));
  // A valid pocket at the segment limit: a polygon of 10^5 pieces, whose
  // validation takes far longer than the call's deadline.
  v1::GenerateToolpathRequest request;
  v1::Polyline* p =
      request.mutable_pocket()->mutable_boundary()->add_segments()->mutable_polyline();
  constexpr int kPieces = 100000;
  for (int i = 0; i <= kPieces; ++i) {
    const double a = 2 * std::numbers::pi * (i % kPieces) / kPieces;
    v1::Point* q = p->add_points();
    q->set_x(1000 * std::cos(a));
    q->set_y(1000 * std::sin(a));
  }
  request.set_tool_radius(100);
  request.set_stepover(100);
  const StreamResult late = testing::RunStream(*stub_, request, milliseconds(50));
  EXPECT_EQ(late.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_TRUE(late.events.empty());
  EXPECT_TRUE(WaitUntil([this] { return Stats().deadline_exceeded == 1; }, kWait));
  EXPECT_EQ(Stats().accepted, 0u);
  EXPECT_TRUE(PoolIdle());
  // The same request with time to spare is valid and runs (the exact
  // topology certificate of its 8 levels against 10^5 pieces takes ~20 s
  // in a release build and ~60 s under ASan: time to spare is 200 s).
  const StreamResult on_time = testing::RunStream(*stub_, request, milliseconds(200000));
  EXPECT_TRUE(on_time.status.ok()) << on_time.status.error_message();
}

TEST_F(FaultTest, DeadlinePassingWhileMarchingStopsTheWorkerSoon) {
  ServerOptions options = testing::TestServerOptions(1, 2);
  options.limits.max_grid_nodes = uint64_t{1} << 24;
  Start(options);
  // 16M nodes, exact scheme, 490 levels: about 4 s of marching and
  // contouring on the 2-core development machine (0.8 s of it the march),
  // so the deadline passes mid-job (with a stepover of 1 the whole job now
  // takes about as long as the deadline). The client reads as fast as it
  // can, so the worker never waits on it.
  v1::GenerateToolpathRequest big =
      testing::RectangleRequest(100, 100, 1, 0.1, 0.025, v1::SCHEME_EXACT);
  const Clock::time_point start = Clock::now();
  const StreamResult late = testing::RunStream(*stub_, big, milliseconds(1500));
  EXPECT_EQ(late.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED)
      << late.status.error_message();
  ASSERT_TRUE(WaitUntil([this] { return PoolIdle(); }, kWait));
  const double freed = std::chrono::duration<double>(Clock::now() - start).count();
  std::printf("worker freed %.3f s after the call started (deadline 1.5 s)\n", freed);
  EXPECT_LT(freed, 1.5 + 3.0);
  EXPECT_TRUE(WaitUntil([this] { return Stats().deadline_exceeded == 1; }, kWait));
  EXPECT_EQ(Stats().completed, 0u);
  ExpectGoodJob();
}

// --- Workers that throw (the runner's test seam, internal/fault_injection.h).

// InjectFault throws for jobs labelled "fault:...": a std::exception at level
// 1, a non-std exception before the solver starts, bad_alloc at level 0.
void InjectFault(const PreparedJob& job, int64_t level) {
  if (job.label == "fault:runtime_error" && level == 1) {
    throw std::runtime_error("injected fault at level 1");
  }
  if (job.label == "fault:int" && level == internal::kBeforeSolve) throw 42;
  if (job.label == "fault:bad_alloc" && level == 0) throw std::bad_alloc();
}

// ScopedFaultHook installs InjectFault for one test.
class ScopedFaultHook {
 public:
  ScopedFaultHook() { previous_ = internal::SetSolverFaultHookForTesting(&InjectFault); }
  ~ScopedFaultHook() { internal::SetSolverFaultHookForTesting(previous_); }

 private:
  internal::SolverFaultHook previous_ = nullptr;
};

TEST_F(FaultTest, WorkersThatThrowEndTheirJobsAndThePoolKeepsItsSize) {
  ScopedFaultHook hook;
  Start(testing::TestServerOptions(2, 8));
  struct Fault {
    std::string label;
    grpc::StatusCode code;
    std::string message;
    size_t levels;
  };
  const std::vector<Fault> faults = {
      {"fault:runtime_error", grpc::StatusCode::INTERNAL, "injected fault at level 1", 1},
      {"fault:int", grpc::StatusCode::INTERNAL, "not a std::exception", 0},
      {"fault:bad_alloc", grpc::StatusCode::RESOURCE_EXHAUSTED, "out of memory", 0},
  };
  // Each fault three times, all at once: more faulting jobs than workers.
  std::vector<StreamResult> results(3 * faults.size());
  std::vector<std::thread> clients;
  for (size_t i = 0; i < results.size(); ++i) {
    clients.emplace_back([&, i] {
      v1::GenerateToolpathRequest request = testing::RectangleRequest(30, 20, 1, 1, 0.1);
      request.set_label(faults[i % faults.size()].label);
      auto stub = v1::PocketingService::NewStub(testing::Channel(server_->address()));
      results[i] = testing::RunStream(*stub, request, milliseconds(30000));
    });
  }
  for (std::thread& t : clients) t.join();
  for (size_t i = 0; i < results.size(); ++i) {
    const Fault& f = faults[i % faults.size()];
    SCOPED_TRACE(f.label);
    EXPECT_EQ(results[i].status.error_code(), f.code) << results[i].status.error_message();
    EXPECT_NE(results[i].status.error_message().find(f.message), std::string::npos)
        << results[i].status.error_message();
    // Accepted, the levels before the fault, and no summary.
    ASSERT_EQ(results[i].events.size(), 1 + f.levels);
    EXPECT_TRUE(results[i].events.front().has_accepted());
    for (const auto& e : results[i].events) EXPECT_FALSE(e.has_summary());
  }
  EXPECT_TRUE(WaitUntil([this] { return Stats().failed == 9; }, kWait));
  EXPECT_EQ(Stats().completed, 0u);
  EXPECT_TRUE(WaitUntil([this] { return PoolIdle(); }, kWait));

  // Both workers are alive: two jobs run at once.
  EXPECT_EQ(server_->pool().workers(), 2u);
  OpenStream a(*slow_stub_, BlockingJob()), b(*slow_stub_, BlockingJob());
  v1::GenerateToolpathResponse event;
  ASSERT_TRUE(a.Read(&event));
  ASSERT_TRUE(b.Read(&event));
  EXPECT_TRUE(WaitUntil([this] { return server_->pool().running() == 2; }, kWait));
  a.Cancel();
  b.Cancel();
  a.ReadAll();
  b.ReadAll();
  EXPECT_TRUE(WaitUntil([this] { return PoolIdle(); }, kWait));
  ExpectGoodJob();
}

// ThrowingPoolJob throws from Run (which PoolJob asks not to do).
class ThrowingPoolJob final : public PoolJob {
 public:
  void Run() override {
    ran.store(true);
    throw std::runtime_error("Run threw");
  }
  void Complete() override { completed.store(true); }
  void Abandon() override {}
  void RequestStop() override {}
  std::atomic<bool> ran{false}, completed{false};
};

// CountingPoolJob records its run.
class CountingPoolJob final : public PoolJob {
 public:
  void Run() override { thread = std::this_thread::get_id(); }
  void Complete() override { completed.store(true); }
  void Abandon() override {}
  void RequestStop() override {}
  std::thread::id thread;
  std::atomic<bool> completed{false};
};

TEST(WorkerPoolFaultTest, ARunThatThrowsStillCompletesAndTheThreadLivesOn) {
  WorkerPool pool(1, 4);
  ThrowingPoolJob bad;
  CountingPoolJob good;
  ASSERT_EQ(pool.TrySubmit(&bad), WorkerPool::SubmitResult::kAccepted);
  ASSERT_EQ(pool.TrySubmit(&good), WorkerPool::SubmitResult::kAccepted);
  ASSERT_TRUE(pool.WaitIdle(Clock::now() + kWait));
  EXPECT_TRUE(bad.ran.load());
  EXPECT_TRUE(bad.completed.load());
  EXPECT_TRUE(good.completed.load());
  EXPECT_EQ(pool.workers(), 1u);
}

}  // namespace
}  // namespace pocketing::server
