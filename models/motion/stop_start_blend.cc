#include "models/motion/stop_start_blend.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "common/config_error.h"

namespace stylemotion {
namespace {

// Progress within this of an end is at it: n steps of 1/n may sum to just
// under 1.
constexpr double kSnap = 1e-9;

double Smoothstep(double u) { return u * u * (3 - 2 * u); }

// Body-centred channels 2-4: heading change, forward and lateral speed.
bool IsVelocityChannel(int channel) { return channel >= 2 && channel <= 4; }

}  // namespace

absl::Status Validate(const StopStartOptions& options) {
  for (const auto& [name, value] :
       {std::pair<const char*, double>{"stop_seconds", options.stop_seconds},
        {"start_seconds", options.start_seconds}}) {
    if (!(value >= 0.1 && value <= 10)) {
      return ConfigurationError(name, absl::StrCat(value), "in [0.1, 10] s");
    }
  }
  return absl::OkStatus();
}

StopStartBlend::StopStartBlend(double fps, const StopStartOptions& options)
    : stop_step_(1 / std::max(1.0, options.stop_seconds * fps)),
      start_step_(1 / std::max(1.0, options.start_seconds * fps)),
      fps_(fps) {}

void StopStartBlend::Stop() {
  if (phase_ == GaitPhase::kWalking || phase_ == GaitPhase::kStarting) {
    phase_ = GaitPhase::kStopping;
  }
}

void StopStartBlend::Start() {
  if (phase_ == GaitPhase::kStanding || phase_ == GaitPhase::kStopping) {
    phase_ = GaitPhase::kStarting;
  }
}

void StopStartBlend::Reset() {
  phase_ = GaitPhase::kWalking;
  progress_ = 0;
  stopped_ = started_ = false;
}

double StopStartBlend::standing_weight() const { return Smoothstep(progress_); }

double StopStartBlend::StopDistanceSeconds() const {
  double seconds = 0;
  for (double p = progress_ + stop_step_; p < 1 + 0.5 * stop_step_;
       p += stop_step_) {
    seconds += (1 - Smoothstep(std::min(p, 1.0))) / fps_;
  }
  return seconds;
}

void StopStartBlend::Apply(const double* standing, int size,
                           double* body_centred) {
  stopped_ = started_ = false;
  if (phase_ == GaitPhase::kStopping) {
    progress_ = std::min(1.0, progress_ + stop_step_);
    if (progress_ >= 1 - kSnap) {
      progress_ = 1;
      phase_ = GaitPhase::kStanding;
      stopped_ = true;
    }
  } else if (phase_ == GaitPhase::kStarting) {
    progress_ = std::max(0.0, progress_ - start_step_);
    if (progress_ <= kSnap) {
      progress_ = 0;
      phase_ = GaitPhase::kWalking;
      started_ = true;
    }
  }
  const double w = standing_weight();
  if (w <= 0) return;
  for (int c = 0; c < size; ++c) {
    body_centred[c] = IsVelocityChannel(c)
                          ? (1 - w) * body_centred[c]
                          : (1 - w) * body_centred[c] + w * standing[c];
  }
}

}  // namespace stylemotion
