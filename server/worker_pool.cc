#include "server/worker_pool.h"

#include <utility>

namespace stylemotion::server {

WorkerPool::WorkerPool(int threads, int max_queued) : max_queued_(max_queued) {
  for (int i = 0; i < threads; ++i) threads_.emplace_back([this] { Work(); });
}

WorkerPool::~WorkerPool() { Stop(); }

bool WorkerPool::TrySubmit(Job job) {
  absl::MutexLock lock(&mu_);
  if (stopping_ || static_cast<int>(jobs_.size()) >= max_queued_) return false;
  jobs_.push_back(std::move(job));
  return true;
}

bool WorkerPool::stopping() const {
  absl::MutexLock lock(&mu_);
  return stopping_;
}

void WorkerPool::Stop() {
  std::deque<Job> left;
  {
    absl::MutexLock lock(&mu_);
    stopping_ = true;
    left.swap(jobs_);
  }
  for (Job& job : left) job(/*stopping=*/true);
  for (std::thread& thread : threads_) {
    if (thread.joinable()) thread.join();
  }
}

void WorkerPool::Work() {
  while (true) {
    Job job;
    {
      absl::MutexLock lock(&mu_);
      mu_.Await(absl::Condition(
          +[](WorkerPool* pool) ABSL_EXCLUSIVE_LOCKS_REQUIRED(pool->mu_) {
            return pool->stopping_ || !pool->jobs_.empty();
          },
          this));
      if (jobs_.empty()) return;  // stopping
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    job(/*stopping=*/false);
  }
}

}  // namespace stylemotion::server
