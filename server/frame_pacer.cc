#include "server/frame_pacer.h"

#include <algorithm>
#include <utility>

namespace stylemotion::server {

FramePacer::~FramePacer() { Stop(); }

void FramePacer::Start() {
  absl::MutexLock lock(&mu_);
  if (thread_.joinable() || stopping_) return;
  thread_ = std::thread([this] { Loop(); });
}

void FramePacer::Stop() {
  {
    absl::MutexLock lock(&mu_);
    stopping_ = true;
  }
  wake_.Notify();
  if (thread_.joinable()) thread_.join();
}

void FramePacer::At(absl::Time when, std::shared_ptr<Outbox> outbox) {
  bool wake = false;
  {
    absl::MutexLock lock(&mu_);
    heap_.push_back(Release{when, std::move(outbox)});
    std::push_heap(heap_.begin(), heap_.end(), Later);
    wake = when < sleeping_until_;
  }
  if (wake) wake_.Notify();
}

int FramePacer::pending() const {
  absl::MutexLock lock(&mu_);
  return static_cast<int>(heap_.size());
}

bool FramePacer::Wakeable() const {
  if (heap_.empty()) return stopping_;
  return heap_.front().when < sleeping_until_;
}

void FramePacer::Loop() {
  while (true) {
    {
      absl::MutexLock lock(&mu_);
      // Sleep until the earliest release, or until an earlier one arrives;
      // stop once nothing is pending.
      while (true) {
        if (!heap_.empty() && heap_.front().when <= MonotonicNow()) break;
        if (heap_.empty() && stopping_) return;
        sleeping_until_ =
            heap_.empty() ? absl::InfiniteFuture() : heap_.front().when;
        wake_.WaitUntil(mu_, sleeping_until_, [this] {
          mu_.AssertHeld();
          return Wakeable();
        });
      }
      sleeping_until_ = absl::InfiniteFuture();
      // Everything due now, in one go: the sessions of a model share a tick.
      const absl::Time now = MonotonicNow();
      while (!heap_.empty() && heap_.front().when <= now) {
        std::pop_heap(heap_.begin(), heap_.end(), Later);
        due_.push_back(std::move(heap_.back().outbox));
        heap_.pop_back();
      }
    }
    // Writes start outside the lock, so shard threads can keep queueing.
    for (std::shared_ptr<Outbox>& outbox : due_) outbox->SendDue();
    due_.clear();
  }
}

}  // namespace stylemotion::server
