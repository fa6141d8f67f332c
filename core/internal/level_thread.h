// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// internal/level_thread.h: the second thread of a toolpath job. While the
// caller's thread marches, this one builds the levels the march has passed
// (contouring, projection, topology), one after another in the order they
// were submitted. Callers outside core/ must not use it.
//
// The two threads share no memory that either writes while the other reads:
// a level is submitted only once every node its builder reads is Alive, and
// the march never writes an Alive node again (see toolpath.cc); the jobs and
// the levels cross between the threads under the mutex. The caller's thread
// keeps the level sink: finished levels come back through TakeFinished, in
// order.

#ifndef POCKETING_CORE_INTERNAL_LEVEL_THREAD_H_
#define POCKETING_CORE_INTERNAL_LEVEL_THREAD_H_

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

namespace pocketing {
namespace internal {

// LevelThread runs `build` on each submitted Job, in order, on a thread of
// its own. When build returns nullopt (a level it could not make from what
// it was given), the thread pauses after it until Resume(): the caller may
// then do that level its own way with whatever `build` uses, and the levels
// after it still come out in order.
template <typename Job, typename Level>
class LevelThread {
 public:
  using Build = std::function<std::optional<Level>(const Job&)>;

  // Finished is a job back from the thread with its level, or with nullopt
  // when build could not make it (the thread is then paused).
  struct Finished {
    Job job;
    std::optional<Level> level;
  };

  // LevelThread starts the thread. Throws std::system_error when there is
  // no thread to be had.
  explicit LevelThread(Build build) : build_(std::move(build)), thread_([this] { Run(); }) {}

  LevelThread(const LevelThread&) = delete;
  LevelThread& operator=(const LevelThread&) = delete;

  // ~LevelThread stops the thread once the job in hand, if any, is done;
  // jobs not yet started are dropped.
  ~LevelThread() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stopping_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }

  // Submit queues `job` after the ones already submitted.
  void Submit(Job job) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      todo_.push_back(std::move(job));
    }
    cv_.notify_all();
  }

  // TakeFinished moves out the jobs finished so far, in order. Rethrows what
  // build threw (std::bad_alloc); the thread has then stopped.
  std::vector<Finished> TakeFinished() {
    std::lock_guard<std::mutex> lock(mu_);
    if (error_) std::rethrow_exception(error_);
    std::vector<Finished> out;
    out.swap(finished_);
    return out;
  }

  // outstanding returns the number of jobs submitted and not yet taken.
  size_t outstanding() const {
    std::lock_guard<std::mutex> lock(mu_);
    return todo_.size() + (busy_ ? 1 : 0) + finished_.size();
  }

  // WaitForFinished blocks until a job is finished, build has thrown, or no
  // job is left to start (none queued, or the thread paused).
  void WaitForFinished() {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [this] {
      return error_ || !finished_.empty() || (!busy_ && (todo_.empty() || paused_));
    });
  }

  // Resume lets the thread go on after a job build could not make.
  void Resume() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      paused_ = false;
    }
    cv_.notify_all();
  }

 private:
  void Run() {
    while (true) {
      Finished f;
      {
        std::unique_lock<std::mutex> lock(mu_);
        cv_.wait(lock, [this] { return stopping_ || (!paused_ && !todo_.empty()); });
        if (stopping_) return;
        f.job = std::move(todo_.front());
        todo_.pop_front();
        busy_ = true;
      }
      std::exception_ptr error;
      try {
        f.level = build_(f.job);
      } catch (...) {
        error = std::current_exception();
      }
      {
        std::lock_guard<std::mutex> lock(mu_);
        busy_ = false;
        if (error) {
          error_ = error;
          stopping_ = true;
        } else if (!f.level) {
          paused_ = true;
        }
        // Even after an error: the job is the caller's to destroy.
        finished_.push_back(std::move(f));
      }
      cv_.notify_all();
      if (error) return;
    }
  }

  const Build build_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Job> todo_;
  std::vector<Finished> finished_;
  bool busy_ = false;
  bool paused_ = false;
  bool stopping_ = false;
  std::exception_ptr error_;
  std::thread thread_;  // last: it starts once the rest is built
};

}  // namespace internal
}  // namespace pocketing

#endif  // POCKETING_CORE_INTERNAL_LEVEL_THREAD_H_
