// Two thread pools of the server.
//
// WorkerPool: a few threads with a bounded job queue, for work that must not
// run on gRPC reaction threads (Bake). Every accepted job runs exactly once:
// normally with stopping = false, or with stopping = true when the pool stops
// before it started, so a job that owes a reply (a Finish) can always send one.
//
// ShardPool: a fixed set of threads that run the shards of one scheduler tick
// (scheduler.h). Run(n, fn) calls fn(0) on the calling thread and fn(k) on
// helper thread k for k < n, and returns when every call has returned. The
// hand-off is one mutex and a generation counter: no allocation and no
// queue per tick, and each shard index always runs on the same thread, so
// per-thread state (a BatchStepper's buffers) stays with one thread.
#ifndef STYLEMOTION_SERVER_WORKER_POOL_H_
#define STYLEMOTION_SERVER_WORKER_POOL_H_

#include <cstdint>
#include <deque>
#include <functional>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/functional/function_ref.h"
#include "absl/synchronization/mutex.h"

namespace stylemotion::server {

class WorkerPool {
 public:
  using Job = std::function<void(bool stopping)>;

  WorkerPool(int threads, int max_queued);
  ~WorkerPool();  // Stop()

  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  // False (and the job is not taken) when the queue is full or the pool
  // stopped.
  bool TrySubmit(Job job) ABSL_LOCKS_EXCLUDED(mu_);
  // Runs queued jobs with stopping = true, lets running ones finish, joins.
  void Stop() ABSL_LOCKS_EXCLUDED(mu_);
  bool stopping() const ABSL_LOCKS_EXCLUDED(mu_);

 private:
  void Work() ABSL_LOCKS_EXCLUDED(mu_);

  const int max_queued_;
  mutable absl::Mutex mu_;
  std::deque<Job> jobs_ ABSL_GUARDED_BY(mu_);
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  std::vector<std::thread> threads_;
};

class ShardPool {
 public:
  // `threads` >= 1 shards run at once: the caller and threads - 1 helpers.
  explicit ShardPool(int threads);
  ~ShardPool();  // joins the helpers

  ShardPool(const ShardPool&) = delete;
  ShardPool& operator=(const ShardPool&) = delete;

  int threads() const { return static_cast<int>(helpers_.size()) + 1; }

  // Runs fn(0) .. fn(shards - 1), shard k on thread k (0 = the caller), and
  // returns when all have returned. shards in [1, threads()]. Not reentrant;
  // call from one thread at a time. Everything the caller wrote before Run is
  // visible to the shards, and everything the shards wrote is visible to the
  // caller after it (the mutex orders them).
  void Run(int shards, absl::FunctionRef<void(int)> fn)
      ABSL_LOCKS_EXCLUDED(mu_);

 private:
  void Help(int index) ABSL_LOCKS_EXCLUDED(mu_);

  absl::Mutex mu_;
  uint64_t generation_ ABSL_GUARDED_BY(mu_) = 0;  // one per Run
  int shards_ ABSL_GUARDED_BY(mu_) = 0;
  int pending_ ABSL_GUARDED_BY(mu_) = 0;  // helper shards still running
  const absl::FunctionRef<void(int)>* fn_ ABSL_GUARDED_BY(mu_) = nullptr;
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  std::vector<std::thread> helpers_;
};

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_WORKER_POOL_H_
