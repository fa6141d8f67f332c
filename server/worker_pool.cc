// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.

#include "server/worker_pool.h"

#include <algorithm>
#include <utility>

namespace pocketing::server {

WorkerPool::WorkerPool(uint32_t workers, uint32_t queue_capacity)
    : queue_capacity_(queue_capacity) {
  const uint32_t n = std::max<uint32_t>(workers, 1);
  threads_.reserve(n);
  for (uint32_t i = 0; i < n; ++i) threads_.emplace_back([this] { WorkerLoop(); });
}

WorkerPool::~WorkerPool() {
  std::vector<PoolJob*> abandoned;
  {
    std::lock_guard<std::mutex> lock(mu_);
    accepting_ = false;
    shutdown_ = true;
    abandoned.assign(queue_.begin(), queue_.end());
    queue_.clear();
    for (PoolJob* job : running_) job->RequestStop();
  }
  work_ready_.notify_all();
  idle_.notify_all();
  AbandonAll(std::move(abandoned));
  for (std::thread& t : threads_) t.join();
}

WorkerPool::SubmitResult WorkerPool::TrySubmit(PoolJob* job) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!accepting_) return SubmitResult::kStopped;
    if (running_.size() + queue_.size() >= threads_.size() + queue_capacity_) {
      return SubmitResult::kQueueFull;
    }
    queue_.push_back(job);
  }
  work_ready_.notify_one();
  return SubmitResult::kAccepted;
}

bool WorkerPool::HasRoom() const {
  std::lock_guard<std::mutex> lock(mu_);
  return accepting_ && running_.size() + queue_.size() < threads_.size() + queue_capacity_;
}

bool WorkerPool::Remove(PoolJob* job) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = std::find(queue_.begin(), queue_.end(), job);
    if (it == queue_.end()) return false;
    queue_.erase(it);
  }
  idle_.notify_all();
  job->Abandon();
  return true;
}

void WorkerPool::StopAccepting() {
  std::lock_guard<std::mutex> lock(mu_);
  accepting_ = false;
}

bool WorkerPool::WaitIdle(std::chrono::steady_clock::time_point deadline) {
  std::unique_lock<std::mutex> lock(mu_);
  return idle_.wait_until(
      lock, deadline, [this] { return running_.empty() && queue_.empty() && completing_ == 0; });
}

void WorkerPool::CancelAll() {
  std::vector<PoolJob*> abandoned;
  {
    std::lock_guard<std::mutex> lock(mu_);
    abandoned.assign(queue_.begin(), queue_.end());
    queue_.clear();
    for (PoolJob* job : running_) job->RequestStop();
  }
  idle_.notify_all();
  AbandonAll(std::move(abandoned));
}

uint32_t WorkerPool::running() const {
  std::lock_guard<std::mutex> lock(mu_);
  return static_cast<uint32_t>(running_.size());
}

uint32_t WorkerPool::waiting() const {
  std::lock_guard<std::mutex> lock(mu_);
  return static_cast<uint32_t>(queue_.size());
}

std::deque<PoolJob*>::iterator WorkerPool::FindRunnable() {
  for (auto it = queue_.begin(); it != queue_.end(); ++it) {
    const uint32_t max = (*it)->group_max_running();
    if (max == 0) return it;
    const auto running = group_running_.find((*it)->group());
    if (running == group_running_.end() || running->second < max) return it;
  }
  return queue_.end();
}

void WorkerPool::WorkerLoop() {
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    work_ready_.wait(lock, [this] { return shutdown_ || FindRunnable() != queue_.end(); });
    const auto next = FindRunnable();
    if (next == queue_.end()) return;  // shutdown_ and nothing left to run
    PoolJob* job = *next;
    queue_.erase(next);
    running_.insert(job);
    // The job's group, copied: Complete may destroy the job.
    const bool limited = job->group_max_running() > 0;
    const std::string group = limited ? job->group() : std::string();
    if (limited) ++group_running_[group];
    lock.unlock();
    // A job that throws must not take the thread with it (the pool keeps its
    // size); Complete still runs, and the job reports its own failure.
    try {
      job->Run();
    } catch (...) {
    }
    lock.lock();
    running_.erase(job);
    if (limited) {
      if (--group_running_[group] == 0) group_running_.erase(group);
      // A job of the group that waited for this one may start now.
      work_ready_.notify_all();
    }
    ++completing_;
    // Complete may destroy the job: the pool must not reference it after.
    lock.unlock();
    job->Complete();
    lock.lock();
    --completing_;
    idle_.notify_all();
  }
}

void WorkerPool::AbandonAll(std::vector<PoolJob*> jobs) {
  for (PoolJob* job : jobs) job->Abandon();
}

}  // namespace pocketing::server
