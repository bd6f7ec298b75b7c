#include "models/generate/locomotion_control.h"

#include <algorithm>

namespace stylemotion {
namespace {

LocomotionGoal FreeGoal() { return LocomotionGoal{}; }

LocomotionState StateOf(GaitPhase phase, const Steering& steering) {
  switch (phase) {
    case GaitPhase::kWalking:
      return steering.state();
    case GaitPhase::kStopping:
      return LocomotionState::kStopping;
    case GaitPhase::kStanding:
      return LocomotionState::kStanding;
    case GaitPhase::kStarting:
      return LocomotionState::kStarting;
  }
  return LocomotionState::kWalking;
}

}  // namespace

LocomotionControl::LocomotionControl(
    double fps, const std::vector<std::vector<double>>& standing_poses,
    const std::vector<double>& turn_degrees_per_second,
    const StopStartOptions& options)
    : standing_poses_(standing_poses),
      turn_rates_(turn_degrees_per_second),
      options_(options),
      blend_(fps, options) {
  if (!standing_poses.empty()) standing_.assign(standing_poses[0].size(), 0);
}

absl::Status LocomotionControl::SetGoal(const LocomotionGoal& goal,
                                        FootContactCleanup* cleanup) {
  const bool stops = goal.kind == LocomotionGoal::Kind::kStop ||
                     goal.kind == LocomotionGoal::Kind::kStart ||
                     goal.stop_on_arrival;
  if (stops && standing_poses_.empty()) {
    return absl::FailedPreconditionError(
        "this model has no standing poses, so its sessions cannot stop: add "
        "them with stylemotion-train --add_locomotion_to");
  }
  stopping_to_arrive_ = false;
  switch (goal.kind) {
    case LocomotionGoal::Kind::kStop:
      cleanup->SetGoal(FreeGoal());
      stop_on_arrival_ = false;
      blend_.Stop();
      return absl::OkStatus();
    case LocomotionGoal::Kind::kStart:
      blend_.Start();
      return absl::OkStatus();
    default:
      cleanup->SetGoal(goal);
      stop_on_arrival_ =
          goal.kind == LocomotionGoal::Kind::kWalkTo && goal.stop_on_arrival;
      blend_.Start();
      return absl::OkStatus();
  }
}

void LocomotionControl::BlendBodyCentred(const std::vector<float>& style,
                                         double* body_centred,
                                         FootContactCleanup* cleanup) {
  if (!turn_rates_.empty()) {
    double rate = 0;
    for (size_t s = 0; s < style.size() && s < turn_rates_.size(); ++s) {
      rate += style[s] * turn_rates_[s];
    }
    cleanup->SetStyleTurnRate(rate);
  }
  if (standing_.empty()) return;
  if (blend_.phase() != GaitPhase::kWalking) {
    std::fill(standing_.begin(), standing_.end(), 0.0);
    for (size_t s = 0; s < style.size() && s < standing_poses_.size(); ++s) {
      if (style[s] <= 0) continue;
      const std::vector<double>& pose = standing_poses_[s];
      for (size_t c = 0; c < standing_.size(); ++c) {
        standing_[c] += style[s] * pose[c];
      }
    }
  }
  blend_.Apply(standing_.data(), static_cast<int>(standing_.size()),
               body_centred);
  cleanup->SetPaceWeight(1 - blend_.standing_weight());
}

LocomotionReport LocomotionControl::AfterFrame(FootContactCleanup* cleanup) {
  const Steering& steering = cleanup->steering();
  LocomotionReport report;
  report.stopped = blend_.stopped();
  report.started = blend_.started();
  report.arrived = steering.arrived();
  if (report.stopped && stopping_to_arrive_) {
    report.arrived = true;  // a stop_on_arrival goal arrives standing
    stopping_to_arrive_ = false;
  }
  // Stop so that the stop's distance ends at the point (or at once, if the
  // walk reached the radius first).
  const bool moving = blend_.phase() == GaitPhase::kWalking ||
                      blend_.phase() == GaitPhase::kStarting;
  if (stop_on_arrival_ && moving &&
      (steering.arrived() ||
       steering.DistanceToGoal() <=
           steering.speed() * blend_.StopDistanceSeconds())) {
    report.arrived = false;
    stop_on_arrival_ = false;
    stopping_to_arrive_ = true;
    cleanup->SetGoal(FreeGoal());
    blend_.Stop();
  }
  report.state = StateOf(blend_.phase(), steering);
  return report;
}

}  // namespace stylemotion
