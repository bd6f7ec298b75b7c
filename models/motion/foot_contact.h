// Foot-contact cleanup: the server's "served" output, a causal post-process of
// generated walks in four stages: 0. the heading held (heading_hold.h); 1. the
// root moved on the ground by what keeps planted feet still, no slower than
// 0.9 of the model's pace while the legs step; 2. (opt-in) planted legs bent by
// IK to hold their feet (leg_ik.h); 3. the pose smoothed (pose_smoothing.h).
// Stages 0-1 change only the root, 2 the thighs and knees, 3 every channel.
// How each stage works and why: docs/design/served_cleanup.md.
#ifndef STYLEMOTION_MODELS_MOTION_FOOT_CONTACT_H_
#define STYLEMOTION_MODELS_MOTION_FOOT_CONTACT_H_

#include <array>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "models/math/eigen_types.h"
#include "models/mocap/skeleton.h"
#include "models/motion/heading_hold.h"
#include "models/motion/leg_ik.h"
#include "models/motion/pose_smoothing.h"
#include "models/motion/steering.h"

namespace stylemotion {

inline constexpr int kFootPoints = 6;
inline constexpr int kPointsPerFoot = 3;  // ankle, toe base, toe tip
// Most bones on the root-to-feet paths a skeleton may have (CMU: 11).
inline constexpr int kMaxFootChainBones = 32;

// The bones whose end points are the foot points: ankle (end of the shin), toe
// base (end of the foot) and toe tip (end of the toes), left then right (CMU
// ASF names).
const std::array<const char*, kFootPoints>& FootPointBoneNames();

struct FootContactOptions {
  // Height above a point's ground height (m) up to which it is fully planted,
  // and from which it is free.
  double full_contact_metres = 0.02;
  double no_contact_metres = 0.05;
  // Quantile of a point's height over the training clips taken as its ground
  // height (the point rests on the ground for far more than 5% of a walk).
  double ground_quantile = 0.05;
  // The second stage (leg IK holding planted points at their locks).
  bool hold_planted_feet = false;
  // Contact weight at which a point's ground position is locked, and how long
  // it must have stayed at least that far down first.
  double lock_weight = 0.5;
  double lock_delay_seconds = 0.067;
  // How far (m, on the ground plane) a locked point may have been carried off
  // before the hold lets go (the foot is then swinging).
  double max_lock_slip_metres = 0.15;
  // Time over which a lifted foot lets go of its hold (4 frames at 30 fps).
  double release_seconds = 0.13;
  // Stage 0: hold the heading (heading_hold.h), before the root stage.
  bool hold_heading = true;
  double heading_average_seconds = 1.0;
  // Goals turn the heading held (steering.h); needs hold_heading.
  SteeringOptions steering;
  // Root stage: keep the model's pace. The feet shape the root's motion
  // within a step; while the legs step, the root's mean ground velocity over
  // about `speed_average_seconds` (exponential means), along the model's, is
  // at least `min_speed_fraction` of the model's, so legs that disagree can no
  // longer make the walk walk on the spot.
  bool keep_model_speed = true;
  double speed_average_seconds = 1.0;
  double min_speed_fraction = 0.9;
  // Last stage: the pose smoothed over 7 frames (pose_smoothing.h).
  bool smooth_pose = true;
};

absl::Status Validate(const FootContactOptions& options);

// What the cleanup knows about one skeleton.
struct FootContactCalibration {
  std::array<int, kFootPoints> bones = {};  // bone index of each foot point
  std::array<double, kFootPoints> ground_heights = {};  // metres (y up)
  double fps = 30;  // frame rate of the model's poses
};

// Calibrates on walking clips of the skeleton (pose rows at `fps`): a model's
// training clips (model.h has the overload that takes the model). Fails when
// the skeleton lacks a foot bone or there is no clip.
absl::StatusOr<FootContactCalibration> CalibrateFootContact(
    const mocap::Skeleton& skeleton, const std::vector<MatrixD>& clips,
    double fps, const FootContactOptions& options = {});

// One stream's cleanup state: fixed size, no allocation per frame.
class FootContactCleanup {
 public:
  FootContactCleanup(const mocap::Skeleton& skeleton,
                     const FootContactCalibration& calibration,
                     const FootContactOptions& options = {});

  // Rewrites the next frame of the stream in place: the root ground position
  // (pose_row[0] and [2]), with hold_heading the root rotation (pose_row[3..5],
  // turned about the vertical) and, with hold_planted_feet, the thigh and knee
  // rotations of a leg whose planted points have left their locks. The first
  // frame passes through unchanged, and so does a frame with a non-finite
  // value, after which the stream starts afresh.
  void Apply(double* pose_row);

  // A locomotion goal from the next frame on (with hold_heading; otherwise
  // ignored). The first second of a stream walks straight: the heading hold
  // needs it to know the heading.
  void SetGoal(const LocomotionGoal& goal) { steering_.SetGoal(goal); }
  // The turn rate of the style in effect (Steering::SetStyleTurnRate).
  void SetStyleTurnRate(double degrees_per_second) {
    steering_.SetStyleTurnRate(degrees_per_second);
  }
  const Steering& steering() const { return steering_; }
  // How much of the keep_model_speed stage applies from the next frame: 1
  // while walking, down to 0 as a stop ends in standing (stop_start_blend.h),
  // whose root must come to rest although the model's mean pace lags behind.
  void SetPaceWeight(double weight) { pace_weight_ = weight; }

  // Adds a frame (a served one: cleaned already) to the smoothing window
  // without serving it, so a resumed stream goes on from the frames it
  // continues.
  void PrimeSmoothing(const double* pose_row) {
    if (options_.smooth_pose) smoother_.Push(pose_row);
  }

  // Forgets the stream (the next frame passes through).
  void Reset() {
    has_previous_ = false;
    smoother_.Reset();
    heading_.Restart();
    steering_.Restart();
    model_velocity_ = feet_velocity_ = Vec3::Zero();
    leg_speed_ = 0;
    locked_.fill(false);
    down_frames_.fill(0);
    release_frames_left_.fill(0);
    hold_shift_.fill(Vec3::Zero());
  }

 private:
  // Forward kinematics of the chain: world rotation and end point per link.
  struct ChainPose {
    std::array<Mat3, kMaxFootChainBones> rotations;
    std::array<Vec3, kMaxFootChainBones> positions;
  };
  void Kinematics(const double* pose_row, ChainPose* pose) const;
  // Contact weight of each foot point in that pose.
  void ContactWeights(const ChainPose& pose,
                      std::array<double, kFootPoints>* weights) const;
  void MoveRoot(const ChainPose& pose,
                const std::array<double, kFootPoints>& weights,
                double* pose_row);
  // `pose` is the kinematics after the root stage.
  void HoldPlantedFeet(const ChainPose& pose,
                       const std::array<double, kFootPoints>& weights,
                       double* pose_row);

  const mocap::Skeleton& skeleton_;
  const FootContactCalibration calibration_;
  // Forward kinematics over only the bones on the paths from the root to the
  // foot points (11 of CMU's 31), parents first. Its buffers live on the stack
  // in FootOffsets, so an idle stream costs only this state.
  struct ChainLink {
    int bone = 0;
    int parent_link = -1;  // index into chain_, -1 for the root
  };
  std::vector<ChainLink> chain_;
  std::array<int, kFootPoints> foot_links_ = {};  // chain_ index per point
  // Per side (left, right): the leg the second stage bends, the chain index of
  // its thigh's parent, and whether the skeleton has such a leg.
  std::array<LegChain, 2> legs_;
  std::array<int, 2> hip_links_ = {-1, -1};
  std::array<bool, 2> has_leg_ = {false, false};
  const FootContactOptions options_;
  PoseSmoother smoother_;
  HeadingHold heading_;
  Steering steering_;
  // keep_model_speed: exponential means of the model's and the feet's root
  // displacement per frame, and their weight per frame.
  Vec3 model_velocity_ = Vec3::Zero(), feet_velocity_ = Vec3::Zero();
  double speed_rate_ = 0;
  double leg_speed_ = 0;  // mean speed of the contact points against the root
  double pace_weight_ = 1;
  bool has_previous_ = false;
  std::array<Vec3, kFootPoints> previous_offsets_;
  std::array<double, kFootPoints> previous_weights_ = {};
  double previous_raw_x_ = 0, previous_raw_z_ = 0;  // generated root
  double previous_x_ = 0, previous_z_ = 0;          // cleaned root
  // Second stage: whether each point is locked, and where (ground plane).
  std::array<bool, kFootPoints> locked_ = {};
  std::array<Vec3, kFootPoints> locks_;
  // Frames each point has been down (contact weight >= lock_weight).
  std::array<int, kFootPoints> down_frames_ = {};
  int lock_delay_frames_ = 0;  // lock_delay_seconds at the calibration's fps
  // Per side: the last hold's shift while it is let go of, and for how many
  // more frames.
  std::array<Vec3, 2> release_shift_;
  // Per side: the shift the last frame's hold applied to the foot.
  std::array<Vec3, 2> hold_shift_ = {Vec3::Zero(), Vec3::Zero()};
  std::array<int, 2> release_frames_left_ = {0, 0};
  int release_frames_ = 0;  // release_seconds at the calibration's fps
};

// A whole clip (pose rows) through a fresh cleanup.
MatrixD CleanFootContact(const mocap::Skeleton& skeleton,
                         const FootContactCalibration& calibration,
                         const MatrixD& poses,
                         const FootContactOptions& options = {});

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_MOTION_FOOT_CONTACT_H_
