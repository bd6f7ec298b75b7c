#include "server/worker_pool.h"

#include <algorithm>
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

ShardPool::ShardPool(int threads) {
  for (int i = 1; i < threads; ++i)
    helpers_.emplace_back([this, i] { Help(i); });
}

ShardPool::~ShardPool() {
  {
    absl::MutexLock lock(&mu_);
    stopping_ = true;
  }
  for (std::thread& thread : helpers_) thread.join();
}

void ShardPool::Run(int shards, absl::FunctionRef<void(int)> fn) {
  shards = std::clamp(shards, 1, threads());
  if (shards > 1) {
    absl::MutexLock lock(&mu_);
    fn_ = &fn;
    shards_ = shards;
    pending_ = shards - 1;
    ++generation_;
  }
  fn(0);
  if (shards > 1) {
    absl::MutexLock lock(&mu_);
    mu_.Await(absl::Condition(
        +[](int* pending) { return *pending == 0; }, &pending_));
    fn_ = nullptr;
  }
}

void ShardPool::Help(int index) {
  uint64_t seen = 0;
  while (true) {
    const absl::FunctionRef<void(int)>* fn = nullptr;
    {
      absl::MutexLock lock(&mu_);
      auto ready = [this, &seen]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
        return stopping_ || generation_ != seen;
      };
      mu_.Await(absl::Condition(&ready));
      if (stopping_) return;
      seen = generation_;
      if (index >= shards_) continue;  // this Run needs fewer threads
      fn = fn_;
    }
    (*fn)(index);
    absl::MutexLock lock(&mu_);
    --pending_;
  }
}

}  // namespace stylemotion::server
