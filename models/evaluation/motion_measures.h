// Measurements of a clip of pose rows that the evaluation judge compares with
// the same measurements of real walking: joint angles, foot contact, skating,
// pace, smoothness and heading drift. Every function treats real and generated
// clips alike.
#ifndef STYLEMOTION_MODELS_EVALUATION_MOTION_MEASURES_H_
#define STYLEMOTION_MODELS_EVALUATION_MOTION_MEASURES_H_

#include <array>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "models/math/eigen_types.h"
#include "models/mocap/skeleton.h"

namespace stylemotion::evaluation {

// Foot points are joint centres, not skin: standing on the floor (CMU's y = 0)
// they sit 3.5-6.5 cm above it. Whether a foot point touches the ground is
// therefore judged by its height above its rest height (MeasureSettings), the
// height it has while the subject stands still. Sinking is judged against the
// floor itself: a joint centre below y = 0 is through the floor whatever its
// rest height.
//
// A foot point this close to its rest height touches the ground (C2 contact,
// flight); the lowest foot point this far below the floor sinks (C2 sinking).
inline constexpr double kContactHeightMetres = 0.05;
// A foot point this close to the ground should not slide (C2 skating).
inline constexpr double kSkateHeightMetres = 0.03;
// Leg joint spread is measured over the last this many seconds (C3).
inline constexpr double kLegStdSeconds = 5.0;
// Lags searched for the gait period (C3).
inline constexpr double kGaitMinLagSeconds = 0.5;
inline constexpr double kGaitMaxLagSeconds = 2.5;
// Heading drift compares the mean heading over the first and last this many
// seconds (one gait cycle, which cancels the hips' own sway).
inline constexpr double kHeadingAverageSeconds = 1.0;

// The foot points are the end points of FootPointBoneNames()
// (models/motion/foot_contact.h): ankle, toe base and toe tip, left then right.

// Checks that `skeleton` has every bone the measures use.
absl::Status CheckSkeleton(const mocap::Skeleton& skeleton);

// Names "lfemur.rx", ... of the joint degrees of freedom: every rotational dof
// of every non-root bone, in bone order and each bone's ASF dof order.
std::vector<std::string> JointDofNames(const mocap::Skeleton& skeleton);

// The joint dof angles (degrees) of every frame, one column per JointDofNames
// entry: each bone's R_dof decomposed into rotations about its ASF dof axes, in
// their order. For a real clip these are the AMC values.
MatrixD JointDofAngles(const mocap::Skeleton& skeleton, const MatrixD& poses);

// World positions of the foot points per frame.
std::vector<std::array<Vec3, 6>> FootPoints(const mocap::Skeleton& skeleton,
                                            const MatrixD& poses);

// What the measures need to know about the data they are compared with.
struct MeasureSettings {
  // Per foot point (FootPointBoneNames order), its height standing on the floor
  // (m).
  std::array<double, 6> foot_rest_heights = {0, 0, 0, 0, 0, 0};
  // Bones whose jerk is measured; empty: every bone with a rotational dof.
  std::vector<int> jerk_bones;
};

// Calibrates the settings on real clips (pose rows at any rate): rest heights
// are the median heights of the foot points over the standing frames,
// `standing[c]` lists clip c's; jerk bones are the bones with a dof that moves
// (range > 0.01 degrees).
MeasureSettings CalibrateMeasureSettings(
    const mocap::Skeleton& skeleton, const std::vector<MatrixD>& clips,
    const std::vector<std::vector<int>>& standing);

// Mean squared jerk of the joint angles, (rad/s^3)^2. Per bone: angular
// velocity w_t = log(R_t^T R_t+1) * fps of its R_dof (no Euler wrap or gimbal
// flips), jerk = (w_t+2 - 2 w_t+1 + w_t) * fps^2, squared and averaged over
// frames and the 3 components. The result is the median over the bones, so that
// one joint with glitchy markers (CMU's thumbs and toes) does not decide it.
double MeanSquaredJointJerk(const mocap::Skeleton& skeleton,
                            const MatrixD& poses, double fps,
                            const std::vector<int>& bones = {});

// Mean horizontal speed (m/s) of the foot points over the frame steps in which
// the point stays within kSkateHeightMetres of the ground; 0 if it never does.
double FootSkating(const std::vector<std::array<Vec3, 6>>& foot_points,
                   double fps, const std::array<double, 6>& rest_heights);

// The median (the mean of the middle two for an even count); 0 if empty.
double Median(std::vector<double> x);
// The value at rank round(q * (n - 1)) for q in [0, 1]; 0 if empty.
double Percentile(std::vector<double> x, double q);

// Degrees per second of turning: the mean root heading over the last
// kHeadingAverageSeconds minus that over the first, over the time between them.
double HeadingDrift(const MatrixD& poses, double fps);

// Every non-root bone's end point relative to the root, per frame, in the
// body's heading frame: x along the hip line on the ground, y up, z forward
// (perpendicular to the hip line). [frame][bone], bone 0 (the root) is zero.
std::vector<std::vector<Vec3>> BodyFrameOffsets(const mocap::Skeleton& skeleton,
                                                const MatrixD& poses);

// C3.speed v2, net walking speed. Windows of kNetSpeedWindowSeconds every
// kNetSpeedHopSeconds (rounded to whole frames: 8 at 30 fps); the upper
// quartile over the windows that count: the speed the clip cruises at, which a
// turn-around's slowing down and speeding up (up to half the windows of a real
// 10 s window) does not decide, while walking on the spot keeps every window
// slow. A window counts when the root moves (mean ground speed
// >= 0.2 m/s along its path) and does not turn sharply (mean heading over its
// last second within kMaxNetSpeedTurnDegrees of that over its first second:
// a turn-around, never the few degrees a second of unasked drift). Its speed
// is the distance between the root's ground positions at its two ends over
// its duration, so swaying back and forth on the spot reads near zero where
// path length would not.
inline constexpr double kNetSpeedWindowSeconds = 2.0;
inline constexpr double kNetSpeedHopSeconds = 0.25;
inline constexpr double kMaxNetSpeedTurnDegrees = 30.0;
inline constexpr double kNetSpeedPercentile = 0.75;
struct NetSpeed {
  double speed = 0;  // m/s, upper quartile over the counted windows; 0: none
  int windows = 0;   // counted windows
};
NetSpeed NetWalkingSpeed(const MatrixD& poses, double fps);

// Jitter: mean magnitude of the third difference of every joint's world
// position, in m/s^3 (the difference times fps^3). Shaking raises it; smooth
// walking of any pace keeps it low.
double Jitter(const mocap::Skeleton& skeleton, const MatrixD& poses,
              double fps);

// Everything the judge measures on a clip except the joint-range check and the
// style classifier, which need the training data.
struct MotionMeasures {
  bool finite = true;  // every pose value is finite
  int frames = 0;
  // Heights are above the ground, per foot point (see MeasureSettings).
  double contact_fraction =
      0;  // frames with a foot point within 5 cm of the ground
  double longest_flight_seconds =
      0;  // longest run with no foot point within 5 cm
  double above_sinking_fraction =
      0;                       // frames whose lowest foot point > floor - 5 cm
  double root_height_min = 0;  // metres
  double root_height_max = 0;
  double foot_skating = 0;   // m/s, see FootSkating
  double gait_peak = 0;      // autocorrelation peak of the gait signal
  double gait_period = 0;    // seconds; 0 when no peak in [0.5, 2.5] s
  double mean_speed = 0;     // mean root ground speed, m/s
  double leg_std = 0;        // LegJointStd over the last 5 s, radians
  double joint_jerk = 0;     // MeanSquaredJointJerk
  double heading_drift = 0;  // deg/s, see HeadingDrift
  NetSpeed net_speed;        // C3.speed v2
  double jitter = 0;         // m/s^3, see Jitter
};

// Measures `poses` (pose rows at `fps`). A clip with a non-finite value gets
// finite = false and nothing else.
MotionMeasures MeasureMotion(const mocap::Skeleton& skeleton,
                             const MatrixD& poses, double fps,
                             const MeasureSettings& settings);

}  // namespace stylemotion::evaluation

#endif  // STYLEMOTION_MODELS_EVALUATION_MOTION_MEASURES_H_
