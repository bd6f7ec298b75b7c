#include "models/evaluation/animation_blend.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "models/evaluation/motion_measures.h"
#include "models/evaluation/motion_metrics.h"
#include "models/motion/preprocessing.h"

namespace stylemotion::evaluation {
namespace {

// Body-centred row at fractional frame `f` (linear interpolation), with the
// velocity channels (heading change, forward and lateral speed) scaled by
// `velocity_scale`.
void Sample(const MatrixD& body, double f, double velocity_scale, double weight,
            double* out) {
  const int last = static_cast<int>(body.rows()) - 1;
  f = std::clamp(f, 0.0, static_cast<double>(last));
  const int t0 = std::min(static_cast<int>(std::floor(f)), last);
  const int t1 = std::min(t0 + 1, last);
  const double u = f - t0;
  for (int c = 0; c < body.cols(); ++c) {
    double value = (1 - u) * body(t0, c) + u * body(t1, c);
    if (c >= 2 && c <= 4) value *= velocity_scale;
    out[c] += weight * value;
  }
}

}  // namespace

std::vector<GaitCycle> GaitCycles(const mocap::Skeleton& skeleton,
                                  const RealClip& clip, double fps) {
  std::vector<GaitCycle> cycles;
  for (const FrameRange& range : clip.steady) {
    const MatrixD run =
        clip.poses().middleRows(range.begin, range.end - range.begin);
    std::vector<double> signal = GaitSignal(skeleton, run);
    double mean = 0;
    for (double x : signal) mean += x;
    mean /= std::max<size_t>(1, signal.size());
    std::vector<double> crossings;
    for (size_t t = 0; t + 1 < signal.size(); ++t) {
      const double s0 = signal[t] - mean, s1 = signal[t + 1] - mean;
      if (s0 < 0 && s1 >= 0) {
        crossings.push_back(range.begin + t + (-s0) / (s1 - s0));
      }
    }
    for (size_t i = 0; i + 1 < crossings.size(); ++i) {
      const double seconds = (crossings[i + 1] - crossings[i]) / fps;
      if (seconds >= kGaitMinLagSeconds && seconds <= kGaitMaxLagSeconds) {
        cycles.push_back({crossings[i], crossings[i + 1]});
      }
    }
  }
  return cycles;
}

absl::StatusOr<MatrixD> TimeWarpedBlend(const mocap::Skeleton& skeleton,
                                        const RealClip& a, const RealClip& b,
                                        double fps,
                                        const AnimationBlendOptions& options) {
  if (!(options.weight_a >= 0 && options.weight_a <= 1) || options.frames < 1 ||
      options.first_cycle < 0 || options.b_cycle_offset < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "AnimationBlendOptions: weight_a = ", options.weight_a,
        ", frames = ", options.frames, ", first_cycle = ", options.first_cycle,
        ", b_cycle_offset = ", options.b_cycle_offset,
        "; need weight_a in [0, 1], frames >= 1, first_cycle >= 0, "
        "b_cycle_offset >= 0"));
  }
  const std::vector<GaitCycle> cycles_a = GaitCycles(skeleton, a, fps);
  const std::vector<GaitCycle> cycles_b = GaitCycles(skeleton, b, fps);
  if (cycles_a.empty() || cycles_b.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("no gait cycle found in the steady walking of ",
                     cycles_a.empty() ? a.trial : b.trial));
  }
  const MatrixD body_a = PosesToBodyCentred(a.poses());
  const MatrixD body_b = PosesToBodyCentred(b.poses());
  const double wa = options.weight_a, wb = 1 - options.weight_a;
  MatrixD blended = MatrixD::Zero(options.frames, body_a.cols());
  int k = options.first_cycle;
  double phase = 0;
  for (int t = 0; t < options.frames; ++t) {
    const GaitCycle& ca = cycles_a[k % cycles_a.size()];
    const GaitCycle& cb =
        cycles_b[(k + options.b_cycle_offset) % cycles_b.size()];
    const double length_a = ca.end - ca.begin, length_b = cb.end - cb.begin;
    const double length = wa * length_a + wb * length_b;
    double* row = blended.row(t).data();
    Sample(body_a, ca.begin + phase * length_a, length_a / length, wa, row);
    Sample(body_b, cb.begin + phase * length_b, length_b / length, wb, row);
    phase += 1 / length;
    if (phase >= 1) {
      phase -= 1;
      ++k;
    }
  }
  return BodyCentredToPoses(blended);
}

}  // namespace stylemotion::evaluation
