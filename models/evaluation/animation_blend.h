// The reference row the paper left out: plain animation blending. Two real
// clips are cut into gait cycles, cycle k of one is time-warped onto cycle k of
// the other, and their body-centred channels are blended linearly; the root is
// integrated again.
#ifndef STYLEMOTION_MODELS_EVALUATION_ANIMATION_BLEND_H_
#define STYLEMOTION_MODELS_EVALUATION_ANIMATION_BLEND_H_

#include <vector>

#include "absl/status/statusor.h"
#include "models/evaluation/real_clips.h"
#include "models/math/eigen_types.h"
#include "models/mocap/skeleton.h"

namespace stylemotion::evaluation {

// One gait cycle, in fractional frames [begin, end).
struct GaitCycle {
  double begin = 0;
  double end = 0;
};

// The cycles of a clip's steady walking (no turns): consecutive upward zero
// crossings of the gait signal (mean removed per steady range) inside one
// range, kept when the cycle lasts 0.5-2.5 s. In clip order.
std::vector<GaitCycle> GaitCycles(const mocap::Skeleton& skeleton,
                                  const RealClip& clip, double fps);

struct AnimationBlendOptions {
  double weight_a = 0.5;  // weight of clip a; b gets 1 - weight_a
  int frames = 300;
  int first_cycle = 0;  // cycle index both clips start at (varies the seed)
  // Cycle k of a is blended with cycle k + b_cycle_offset of b: another
  // pairing of the same clips (the judge's expectations use 1 and 2).
  int b_cycle_offset = 0;
};

// Time-warped linear blend of the steady walking of `a` and `b`. Output cycle k
// blends cycle k mod n_a of a with cycle k mod n_b of b at the same phase and
// lasts the weighted mean of their durations; velocities are rescaled to the
// output's frames.
absl::StatusOr<MatrixD> TimeWarpedBlend(const mocap::Skeleton& skeleton,
                                        const RealClip& a, const RealClip& b,
                                        double fps,
                                        const AnimationBlendOptions& options);

}  // namespace stylemotion::evaluation

#endif  // STYLEMOTION_MODELS_EVALUATION_ANIMATION_BLEND_H_
