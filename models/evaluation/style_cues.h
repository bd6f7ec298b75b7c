// C5: style cues, the amplitudes a person reads a walking style from. Each is
// one number per clip, measured the same way on real and generated motion:
//
//   thigh_swing   deg  5th..95th percentile range of the thigh's forward angle
//                      in the body's sagittal plane (hip to knee), both legs
//   knee_flexion  deg  the same range of the knee's bend (thigh to shin)
//   ankle_lift    m    95th percentile of the ankle's height above its rest
//                      height (MeasureSettings), both legs
//   cadence       1/s  steps per second, two per gait period
//   wrist_swing   m    5th..95th percentile range of the wrist's forward
//                      offset from the root in the heading frame, both arms
//
// Percentile ranges rather than extremes, so that one glitchy frame does not
// decide a cue.
#ifndef STYLEMOTION_MODELS_EVALUATION_STYLE_CUES_H_
#define STYLEMOTION_MODELS_EVALUATION_STYLE_CUES_H_

#include <array>

#include "absl/status/status.h"
#include "models/evaluation/motion_measures.h"
#include "models/math/eigen_types.h"
#include "models/mocap/skeleton.h"

namespace stylemotion::evaluation {

enum Cue { kThighSwing, kKneeFlexion, kAnkleLift, kCadence, kWristSwing };
inline constexpr int kNumCues = 5;
using CueValues = std::array<double, kNumCues>;

const char* CueName(int cue);  // "thigh_swing", ...

// Checks that `skeleton` has the bones the cues use.
absl::Status CheckCueBones(const mocap::Skeleton& skeleton);

// The cues of `poses` (pose rows at `fps`); `gait_period` in seconds, as
// MotionMeasures::gait_period (0: no gait, cadence 0).
CueValues MeasureCues(const mocap::Skeleton& skeleton, const MatrixD& poses,
                      double fps, const MeasureSettings& settings,
                      double gait_period);

}  // namespace stylemotion::evaluation

#endif  // STYLEMOTION_MODELS_EVALUATION_STYLE_CUES_H_
