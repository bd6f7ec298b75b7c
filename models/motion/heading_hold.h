// Heading hold: a causal stage of the served cleanup that removes the turning
// nobody asked for. Generated walks drift a few degrees a second (characters
// walk in arcs: docs/EVALUATION.md). The stage turns the whole body about the
// vertical through the root so that its heading, averaged over the last
// `average_seconds` (about one gait cycle, which cancels the hips' own sway),
// stays where it was after the stream's first such window; the root's ground
// displacement is turned with it. The sway within a cycle, the posture and
// every root-relative joint position stay as generated, so the style figures
// of the motion do not change.
//
// It needs only the last `average_seconds` of headings: fixed size state, no
// added latency.
#ifndef STYLEMOTION_MODELS_MOTION_HEADING_HOLD_H_
#define STYLEMOTION_MODELS_MOTION_HEADING_HOLD_H_

#include <vector>

#include "models/math/eigen_types.h"

namespace stylemotion {

// The rotation about the vertical that adds `heading_change` (radians) to
// RootHeading (preprocessing.h) of any root rotation it is applied to.
Mat3 HeadingRotation(double heading_change);

class HeadingHold {
 public:
  HeadingHold(double fps, double average_seconds = 1.0);

  // Rewrites the next frame in place: root ground position (pose_row[0], [2])
  // and root rotation (pose_row[3..5]). The caller passes finite rows only.
  void Apply(double* pose_row);
  // Forgets the stream.
  void Reset();
  // Starts the stream's averaging afresh but keeps turning the body by the
  // correction in effect, so that the heading does not snap back after a
  // frame the caller could not use.
  void Restart();

  // The correction applied to the last frame (radians).
  double correction() const { return correction_; }

  // Whether a heading is held yet (after the stream's first window).
  bool holding() const { return has_target_; }
  // The mean heading held (unwrapped, radians); valid while holding().
  double held_heading() const { return base_ + target_; }
  // Holds `heading` from the next frame on (steering.h); while holding().
  void TurnTo(double heading) { target_ = heading - base_; }

 private:
  std::vector<double> window_;  // last headings, unwrapped (ring buffer)
  int filled_ = 0, next_ = 0;
  double sum_ = 0;
  bool has_previous_ = false, has_target_ = false;
  double previous_heading_ = 0;  // unwrapped, as generated
  double target_ = 0;            // the mean heading to hold
  double correction_ = 0;
  double base_ = 0;  // correction carried over a Restart
  double previous_raw_x_ = 0, previous_raw_z_ = 0;
  double previous_x_ = 0, previous_z_ = 0;
};

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_MOTION_HEADING_HOLD_H_
