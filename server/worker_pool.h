// A few threads with a bounded job queue, for work that must not run on gRPC
// reaction threads (Bake). Every accepted job runs exactly once: normally with
// stopping = false, or with stopping = true when the pool stops before it
// started, so a job that owes a reply (a Finish) can always send one.
#ifndef STYLEMOTION_SERVER_WORKER_POOL_H_
#define STYLEMOTION_SERVER_WORKER_POOL_H_

#include <deque>
#include <functional>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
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

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_WORKER_POOL_H_
