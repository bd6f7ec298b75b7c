// Admission by measured headroom: a real-time session is admitted only if the
// step time measured so far says the tick still has room for it. The cost of
// a session's step is its paths times its Gibbs iterations (a two-style
// multi-path session at 100 iterations costs 200); the seconds a unit of cost
// takes are learnt from the passes: the least step time / cost of the last
// kWindow passes, so a pass slowed by a burst of opens, another process or a
// new session's first steps does not count as the cost of the sessions.
#ifndef STYLEMOTION_SERVER_ADMISSION_H_
#define STYLEMOTION_SERVER_ADMISSION_H_

#include <array>

#include "absl/time/time.h"

namespace stylemotion::server {

// A refusal for headroom carries this payload (milliseconds, as text); the
// stream's end turns it into gRPC's retry pushback trailer
// (grpc-retry-pushback-ms), which gRPC's own retry policy honours.
inline constexpr char kRetryAfterPayload[] = "stylemotion/retry-after-ms";
inline constexpr char kRetryAfterMs[] = "2000";

class Admission {
 public:
  // `target`: the fraction of the tick the admitted sessions' steps may take
  // (0: no admission by headroom, only --max_sessions).
  Admission(absl::Duration tick, double target)
      : tick_seconds_(absl::ToDoubleSeconds(tick)), target_(target) {}

  // A pass stepped sessions of total `cost` in `step` (wall time).
  void ObserveStep(absl::Duration step, double cost);

  // The fraction of the tick the steps of sessions of total cost `load`
  // take, by the measurements so far (0 before any).
  double TickFraction(double load) const;
  // Whether a session of `cost` fits beside `load`.
  bool Admits(double load, double cost) const;

  double target() const { return target_; }
  bool enabled() const { return target_ > 0; }

 private:
  static constexpr int kWindow = 64;  // about 2 s of passes at 30 fps
  double SecondsPerCost() const;

  const double tick_seconds_;
  const double target_;
  std::array<double, kWindow> seconds_per_cost_ = {};  // 0: no pass yet
  int next_ = 0;
};

// Bakes run on their own worker threads as fast as they can, each taking
// about one of the machine's `cores` while it runs. A bake is admitted if the
// real-time sessions' measured `tick_fraction` (stepped on
// `generation_threads`) still fits `target` on the cores left to those
// threads once it and the `bakes_admitted` before it run; with no core left,
// only while no real-time session runs. A target of 0 admits every bake.
bool AdmitsBake(double tick_fraction, int generation_threads, int cores,
                int bakes_admitted, double target);

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_ADMISSION_H_
