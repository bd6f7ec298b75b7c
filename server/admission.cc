#include "server/admission.h"

#include <algorithm>

namespace stylemotion::server {
namespace {

// Passes of less cost than this say more about fixed overheads than about
// cost (one one-style session at 10 iterations is 10).
constexpr double kMinCostObserved = 100;

}  // namespace

void Admission::ObserveStep(absl::Duration step, double cost) {
  if (cost < kMinCostObserved) return;
  seconds_per_cost_[next_] = absl::ToDoubleSeconds(step) / cost;
  next_ = (next_ + 1) % kWindow;
}

double Admission::SecondsPerCost() const {
  double least = 0;
  for (double s : seconds_per_cost_) {
    if (s > 0 && (least == 0 || s < least)) least = s;
  }
  return least;
}

double Admission::TickFraction(double load) const {
  return tick_seconds_ > 0 ? load * SecondsPerCost() / tick_seconds_ : 0;
}

bool Admission::Admits(double load, double cost) const {
  if (!enabled() || SecondsPerCost() == 0) return true;
  return TickFraction(load + cost) <= target_;
}

bool AdmitsBake(double tick_fraction, int generation_threads, int cores,
                int bakes_admitted, double target) {
  if (target <= 0) return true;
  const int cores_left =
      std::min(generation_threads, cores - bakes_admitted - 1);
  if (cores_left <= 0) return tick_fraction <= 0;
  return tick_fraction * generation_threads / cores_left <= target;
}

}  // namespace stylemotion::server
