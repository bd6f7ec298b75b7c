#include "models/evaluation/style_cues.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "absl/strings/str_cat.h"
#include "models/evaluation/motion_measures.h"

namespace stylemotion::evaluation {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kLowPercentile = 0.05;
constexpr double kHighPercentile = 0.95;

// Bones whose end points the cues use, left side then right side.
struct LegArm {
  const char* hip;    // ends at the hip joint
  const char* thigh;  // ends at the knee
  const char* shin;   // ends at the ankle
  const char* arm;    // ends at the wrist
};
constexpr LegArm kSides[] = {{"lhipjoint", "lfemur", "ltibia", "lradius"},
                             {"rhipjoint", "rfemur", "rtibia", "rradius"}};

double Spread(const std::vector<double>& x) {
  return Percentile(x, kHighPercentile) - Percentile(x, kLowPercentile);
}

}  // namespace

const char* CueName(int cue) {
  static const char* kNames[kNumCues] = {
      "thigh_swing", "knee_flexion", "ankle_lift", "cadence", "wrist_swing"};
  return cue >= 0 && cue < kNumCues ? kNames[cue] : "?";
}

absl::Status CheckCueBones(const mocap::Skeleton& skeleton) {
  for (const LegArm& side : kSides) {
    for (const char* name : {side.hip, side.thigh, side.shin, side.arm}) {
      if (skeleton.FindBone(name) < 1) {
        return absl::InvalidArgumentError(absl::StrCat(
            "skeleton '", skeleton.name, "' has no bone '", name, "'"));
      }
    }
  }
  return absl::OkStatus();
}

CueValues MeasureCues(const mocap::Skeleton& skeleton, const MatrixD& poses,
                      double fps, const MeasureSettings& settings,
                      double gait_period) {
  CueValues cues{};
  if (poses.rows() < 2 || !poses.allFinite()) return cues;
  const std::vector<std::vector<Vec3>> body = BodyFrameOffsets(skeleton, poses);
  // Ankle rest heights: the shin's end is foot point 0 (left) and 3 (right).
  const double rest[2] = {settings.foot_rest_heights[0],
                          settings.foot_rest_heights[3]};
  for (int side = 0; side < 2; ++side) {
    const int hip = skeleton.FindBone(kSides[side].hip);
    const int knee = skeleton.FindBone(kSides[side].thigh);
    const int ankle = skeleton.FindBone(kSides[side].shin);
    const int wrist = skeleton.FindBone(kSides[side].arm);
    std::vector<double> thigh, bend, lift, swing;
    for (int t = 0; t < poses.rows(); ++t) {
      const std::vector<Vec3>& b = body[t];
      const Vec3 upper = b[knee] - b[hip];
      const Vec3 lower = b[ankle] - b[knee];
      thigh.push_back(std::atan2(upper.z(), -upper.y()) * 180 / kPi);
      const double cosine = upper.normalized().dot(lower.normalized());
      bend.push_back(std::acos(std::clamp(cosine, -1.0, 1.0)) * 180 / kPi);
      // The root's world height plus the ankle's offset is its world height.
      lift.push_back(poses(t, 1) + b[ankle].y() - rest[side]);
      swing.push_back(b[wrist].z());
    }
    cues[kThighSwing] += 0.5 * Spread(thigh);
    cues[kKneeFlexion] += 0.5 * Spread(bend);
    cues[kAnkleLift] += 0.5 * Percentile(lift, kHighPercentile);
    cues[kWristSwing] += 0.5 * Spread(swing);
  }
  cues[kCadence] = gait_period > 0 ? 2 / gait_period : 0;
  return cues;
}

}  // namespace stylemotion::evaluation
