// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "server/worker_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace pocketing::server {
namespace {

using std::chrono::milliseconds;
using std::chrono::steady_clock;

// GatedJob runs until Release() or RequestStop(), and records what the pool
// did with it.
class GatedJob : public PoolJob {
 public:
  explicit GatedJob(std::vector<int>* order = nullptr, std::mutex* order_mu = nullptr, int id = 0)
      : order_(order), order_mu_(order_mu), id_(id) {}

  void Run() override {
    if (order_ != nullptr) {
      std::lock_guard<std::mutex> lock(*order_mu_);
      order_->push_back(id_);
    }
    started = true;
    std::unique_lock<std::mutex> lock(mu_);
    // Bounded: a test that forgets to release fails instead of hanging.
    released_cv_.wait_for(lock, std::chrono::seconds(20), [this] { return released_; });
  }
  void Complete() override { completed = true; }
  void Abandon() override { abandoned = true; }
  void RequestStop() override {
    stop_requested = true;
    Release();
  }

  void Release() {
    std::lock_guard<std::mutex> lock(mu_);
    released_ = true;
    released_cv_.notify_all();
  }

  std::atomic<bool> started{false}, completed{false}, abandoned{false}, stop_requested{false};

 private:
  std::vector<int>* order_;
  std::mutex* order_mu_;
  int id_;
  std::mutex mu_;
  std::condition_variable released_cv_;
  bool released_ = false;
};

bool WaitFor(const std::atomic<bool>& flag) {
  const auto give_up = steady_clock::now() + std::chrono::seconds(10);
  while (!flag.load()) {
    if (steady_clock::now() > give_up) return false;
    std::this_thread::sleep_for(milliseconds(1));
  }
  return true;
}

TEST(WorkerPoolTest, AdmitsWorkersPlusQueueThenRefuses) {
  WorkerPool pool(2, 1);
  GatedJob a, b, c, d;
  EXPECT_EQ(pool.TrySubmit(&a), WorkerPool::SubmitResult::kAccepted);
  EXPECT_EQ(pool.TrySubmit(&b), WorkerPool::SubmitResult::kAccepted);
  EXPECT_EQ(pool.TrySubmit(&c), WorkerPool::SubmitResult::kAccepted);
  EXPECT_FALSE(pool.HasRoom());
  EXPECT_EQ(pool.TrySubmit(&d), WorkerPool::SubmitResult::kQueueFull);
  ASSERT_TRUE(WaitFor(a.started));
  ASSERT_TRUE(WaitFor(b.started));
  EXPECT_EQ(pool.running(), 2u);
  EXPECT_EQ(pool.waiting(), 1u);
  EXPECT_FALSE(c.started);

  a.Release();
  ASSERT_TRUE(WaitFor(c.started));  // the freed worker takes the queued job
  EXPECT_TRUE(WaitFor(a.completed));
  EXPECT_EQ(pool.TrySubmit(&d), WorkerPool::SubmitResult::kAccepted);
  b.Release();
  c.Release();
  d.Release();
  EXPECT_TRUE(pool.WaitIdle(steady_clock::now() + std::chrono::seconds(10)));
  EXPECT_TRUE(b.completed && c.completed && d.completed);
  EXPECT_FALSE(a.abandoned || b.abandoned || c.abandoned || d.abandoned);
}

TEST(WorkerPoolTest, RunsInSubmissionOrder) {
  std::vector<int> order;
  std::mutex order_mu;
  WorkerPool pool(1, 8);
  std::vector<std::unique_ptr<GatedJob>> jobs;
  for (int i = 0; i < 6; ++i) {
    jobs.push_back(std::make_unique<GatedJob>(&order, &order_mu, i));
    jobs.back()->Release();  // runs straight through
    ASSERT_EQ(pool.TrySubmit(jobs.back().get()), WorkerPool::SubmitResult::kAccepted);
  }
  ASSERT_TRUE(pool.WaitIdle(steady_clock::now() + std::chrono::seconds(10)));
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3, 4, 5}));
}

TEST(WorkerPoolTest, RemoveTakesOnlyWaitingJobs) {
  WorkerPool pool(1, 2);
  GatedJob running, waiting;
  ASSERT_EQ(pool.TrySubmit(&running), WorkerPool::SubmitResult::kAccepted);
  ASSERT_TRUE(WaitFor(running.started));
  ASSERT_EQ(pool.TrySubmit(&waiting), WorkerPool::SubmitResult::kAccepted);
  EXPECT_FALSE(pool.Remove(&running));  // already running: not removed
  EXPECT_TRUE(pool.Remove(&waiting));
  EXPECT_TRUE(waiting.abandoned);
  EXPECT_FALSE(pool.Remove(&waiting));  // only once
  EXPECT_EQ(pool.waiting(), 0u);
  running.Release();
  EXPECT_TRUE(pool.WaitIdle(steady_clock::now() + std::chrono::seconds(10)));
  EXPECT_FALSE(waiting.started);
  EXPECT_FALSE(waiting.completed);
}

TEST(WorkerPoolTest, StopAcceptingRefusesButRunsWhatWasAccepted) {
  WorkerPool pool(1, 2);
  GatedJob a, b, c;
  ASSERT_EQ(pool.TrySubmit(&a), WorkerPool::SubmitResult::kAccepted);
  ASSERT_EQ(pool.TrySubmit(&b), WorkerPool::SubmitResult::kAccepted);
  pool.StopAccepting();
  EXPECT_EQ(pool.TrySubmit(&c), WorkerPool::SubmitResult::kStopped);
  EXPECT_FALSE(pool.WaitIdle(steady_clock::now() + milliseconds(20)));  // a still gated
  a.Release();
  b.Release();
  EXPECT_TRUE(pool.WaitIdle(steady_clock::now() + std::chrono::seconds(10)));
  EXPECT_TRUE(a.completed && b.completed);
}

TEST(WorkerPoolTest, CancelAllStopsRunningAndAbandonsWaiting) {
  WorkerPool pool(1, 2);
  GatedJob running, waiting1, waiting2;
  ASSERT_EQ(pool.TrySubmit(&running), WorkerPool::SubmitResult::kAccepted);
  ASSERT_TRUE(WaitFor(running.started));
  ASSERT_EQ(pool.TrySubmit(&waiting1), WorkerPool::SubmitResult::kAccepted);
  ASSERT_EQ(pool.TrySubmit(&waiting2), WorkerPool::SubmitResult::kAccepted);
  pool.CancelAll();
  EXPECT_TRUE(running.stop_requested);
  EXPECT_TRUE(waiting1.abandoned && waiting2.abandoned);
  EXPECT_TRUE(pool.WaitIdle(steady_clock::now() + std::chrono::seconds(10)));
  EXPECT_TRUE(running.completed);
  EXPECT_FALSE(waiting1.started || waiting2.started);
}

TEST(WorkerPoolTest, DestructorAbandonsWaitingAndStopsRunning) {
  GatedJob running, waiting;
  {
    WorkerPool pool(1, 1);
    ASSERT_EQ(pool.TrySubmit(&running), WorkerPool::SubmitResult::kAccepted);
    ASSERT_TRUE(WaitFor(running.started));
    ASSERT_EQ(pool.TrySubmit(&waiting), WorkerPool::SubmitResult::kAccepted);
  }
  EXPECT_TRUE(running.stop_requested);
  EXPECT_TRUE(running.completed);
  EXPECT_TRUE(waiting.abandoned);
  EXPECT_FALSE(waiting.started);
}

TEST(WorkerPoolTest, ZeroQueueAdmitsOnlyIdleWorkers) {
  WorkerPool pool(1, 0);
  GatedJob a, b;
  EXPECT_EQ(pool.workers(), 1u);
  EXPECT_EQ(pool.queue_capacity(), 0u);
  ASSERT_EQ(pool.TrySubmit(&a), WorkerPool::SubmitResult::kAccepted);
  EXPECT_EQ(pool.TrySubmit(&b), WorkerPool::SubmitResult::kQueueFull);
  a.Release();
  ASSERT_TRUE(pool.WaitIdle(steady_clock::now() + std::chrono::seconds(10)));
  EXPECT_EQ(pool.TrySubmit(&b), WorkerPool::SubmitResult::kAccepted);
  b.Release();
  EXPECT_TRUE(pool.WaitIdle(steady_clock::now() + std::chrono::seconds(10)));
}

// GroupedJob is a GatedJob of a group with a running limit.
class GroupedJob : public GatedJob {
 public:
  GroupedJob(std::string group, uint32_t max_running)
      : group_(std::move(group)), max_running_(max_running) {}
  std::string group() const override { return group_; }
  uint32_t group_max_running() const override { return max_running_; }

 private:
  const std::string group_;
  const uint32_t max_running_;
};

TEST(WorkerPoolTest, AGroupAtItsRunningLimitWaitsWhileOtherGroupsRun) {
  WorkerPool pool(3, 4);
  GroupedJob a1("a", 1), a2("a", 1), b1("b", 1), free1("", 0);
  ASSERT_EQ(pool.TrySubmit(&a1), WorkerPool::SubmitResult::kAccepted);
  ASSERT_TRUE(WaitFor(a1.started));
  ASSERT_EQ(pool.TrySubmit(&a2), WorkerPool::SubmitResult::kAccepted);
  ASSERT_EQ(pool.TrySubmit(&b1), WorkerPool::SubmitResult::kAccepted);
  ASSERT_EQ(pool.TrySubmit(&free1), WorkerPool::SubmitResult::kAccepted);
  // b1 and free1 start on the two free workers; a2 waits behind a1.
  ASSERT_TRUE(WaitFor(b1.started));
  ASSERT_TRUE(WaitFor(free1.started));
  std::this_thread::sleep_for(milliseconds(50));
  EXPECT_FALSE(a2.started.load());
  EXPECT_EQ(pool.waiting(), 1u);
  b1.Release();
  free1.Release();
  ASSERT_TRUE(WaitFor(b1.completed));
  std::this_thread::sleep_for(milliseconds(50));
  EXPECT_FALSE(a2.started.load());  // free workers, but a's limit
  a1.Release();
  ASSERT_TRUE(WaitFor(a2.started));
  a2.Release();
  EXPECT_TRUE(pool.WaitIdle(steady_clock::now() + std::chrono::seconds(10)));
}

}  // namespace
}  // namespace pocketing::server
