// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// worker_pool.h: a fixed pool of worker threads over a bounded queue of jobs.
//
// At most `workers` jobs run at once and at most `queue_capacity` more wait;
// a submission beyond that is refused at once (never blocks), so the server
// sheds load instead of buffering it. Jobs are run in submission order.
//
// Lifetime: the pool holds raw pointers. A submitted job must stay alive until
// the pool calls its Complete() or Abandon(), which is the pool's last use of
// it (either may destroy the job).

#ifndef POCKETING_SERVER_WORKER_POOL_H_
#define POCKETING_SERVER_WORKER_POOL_H_

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <unordered_set>
#include <vector>

namespace pocketing::server {

// PoolJob is the interface a job implements to run on a WorkerPool.
class PoolJob {
 public:
  virtual ~PoolJob() = default;

  // Run does the work on a worker thread. RequestStop() may be called
  // concurrently from another thread while Run is in progress. Run should not
  // throw; if it does, the pool drops the exception (the worker thread lives
  // on) and calls Complete as usual, so Run must record a failure before
  // anything that may throw.
  virtual void Run() = 0;

  // Complete is called on the worker thread after Run returned, once the pool
  // no longer references the job.
  virtual void Complete() = 0;

  // Abandon is called instead of Run and Complete when the job is removed
  // from the queue before it started (WorkerPool::Remove, CancelAll).
  virtual void Abandon() = 0;

  // RequestStop asks a running job to end soon (WorkerPool::CancelAll). Called
  // with the pool's lock held: it must not call back into the pool.
  virtual void RequestStop() = 0;

  // group names the jobs that share a running limit (pocketd: a client), or
  // is empty; at most group_max_running() jobs of a group run at once (0: no
  // limit). A job over its group's limit waits in the queue while later
  // jobs of other groups start. Called with the pool's lock held; both must
  // not change while the job is in the pool.
  virtual std::string group() const { return std::string(); }
  virtual uint32_t group_max_running() const { return 0; }
};

// WorkerPool runs PoolJobs on a fixed set of threads. Thread-safe.
class WorkerPool {
 public:
  // SubmitResult says what TrySubmit did.
  enum class SubmitResult {
    kAccepted,   // queued; it will run (or be abandoned)
    kQueueFull,  // `workers` running and `queue_capacity` waiting already
    kStopped,    // the pool no longer accepts jobs (StopAccepting)
  };

  // WorkerPool starts `workers` threads (>= 1) and admits `queue_capacity`
  // waiting jobs beyond them.
  WorkerPool(uint32_t workers, uint32_t queue_capacity);

  // ~WorkerPool abandons every waiting job, asks running ones to stop, waits
  // for them and joins the threads.
  ~WorkerPool();

  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  // TrySubmit queues a job if there is room. Never blocks.
  SubmitResult TrySubmit(PoolJob* job);

  // HasRoom reports whether TrySubmit would accept a job now (a hint: another
  // thread may take the room first).
  bool HasRoom() const;

  // Remove takes a job out of the queue if it has not started; returns true
  // when it did (the pool then calls job->Abandon() before returning).
  bool Remove(PoolJob* job);

  // StopAccepting makes every later TrySubmit return kStopped. Queued and
  // running jobs go on.
  void StopAccepting();

  // WaitIdle waits until no job runs, waits or is completing (every Complete
  // call has returned), or until `deadline`; returns whether the pool is idle.
  bool WaitIdle(std::chrono::steady_clock::time_point deadline);

  // CancelAll abandons every waiting job and asks every running job to stop.
  void CancelAll();

  // running returns the number of jobs running now.
  uint32_t running() const;

  // waiting returns the number of jobs queued and not started.
  uint32_t waiting() const;

  uint32_t workers() const { return static_cast<uint32_t>(threads_.size()); }
  uint32_t queue_capacity() const { return queue_capacity_; }

 private:
  void WorkerLoop();
  // FindRunnable returns the first queued job whose group is under its
  // running limit, or queue_.end() (mu_ held).
  std::deque<PoolJob*>::iterator FindRunnable();
  // AbandonAll abandons `jobs`, outside the lock.
  static void AbandonAll(std::vector<PoolJob*> jobs);

  const uint32_t queue_capacity_;
  mutable std::mutex mu_;
  std::condition_variable work_ready_;  // a job was queued, or shutdown
  std::condition_variable idle_;        // a job finished or was removed
  std::deque<PoolJob*> queue_;
  std::unordered_set<PoolJob*> running_;
  std::unordered_map<std::string, uint32_t> group_running_;  // limited groups only
  uint32_t completing_ = 0;                                  // jobs whose Complete is in progress
  bool accepting_ = true;
  bool shutdown_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace pocketing::server

#endif  // POCKETING_SERVER_WORKER_POOL_H_
