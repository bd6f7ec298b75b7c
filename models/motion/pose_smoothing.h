// Pose smoothing: the last stage of the served cleanup (foot_contact.h). The
// Gibbs chains leave sampling noise frame to frame: the served output shook
// at 4x the real clips' jitter (third difference of joint positions,
// docs/EVALUATION.md). A 7-tap half-band FIR, [-1 0 9 16 9 0 -1] / 32, takes
// out what changes near the frame rate and keeps the gait: at 30 fps it passes
// 1 Hz at 0.9996, 2 Hz at 0.995 and 3 Hz at 0.974, has a double zero at 15 Hz,
// and cuts white noise's third difference to 0.17. Rotations are averaged as
// unit quaternions (sign-aligned to the middle frame, normalised), the root
// translation linearly, so a foot held still over the window stays still.
// The pose shows the motion kSmoothingDelayFrames (3) frames
// later; no frame waits. A stream starts as if its first frame had been held
// for the window before it.
#ifndef STYLEMOTION_MODELS_MOTION_POSE_SMOOTHING_H_
#define STYLEMOTION_MODELS_MOTION_POSE_SMOOTHING_H_

#include <array>
#include <vector>

#include "models/math/eigen_types.h"

namespace stylemotion {

inline constexpr int kSmoothingTaps = 7;
inline constexpr int kSmoothingDelayFrames = (kSmoothingTaps - 1) / 2;

class PoseSmoother {
 public:
  // `pose_size` = Skeleton::pose_size() (3 + 3 per bone).
  explicit PoseSmoother(int pose_size);

  // Rewrites the next frame (finite values) in place with the filtered pose.
  void Apply(double* pose_row);
  // Adds the next frame to the window without rewriting it.
  void Push(const double* pose_row);
  // Forgets the stream: the next frame starts it afresh.
  void Reset() { started_ = false; }

 private:
  // The last kSmoothingTaps frames as given (ring buffers, newest at newest_):
  // root translation, and per bone its rotation.
  std::array<Vec3, kSmoothingTaps> translations_;
  std::vector<std::array<Quat, kSmoothingTaps>> rotations_;
  int newest_ = 0;
  // Ring slot of the frame `age` frames before the newest.
  int Slot(int age) const {
    return (newest_ - age + kSmoothingTaps) % kSmoothingTaps;
  }
  bool started_ = false;
};

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_MOTION_POSE_SMOOTHING_H_
