// Foot-contact cleanup: a causal post-processing step for generated walks that
// re-derives the root's ground motion from the feet that touch the ground, so
// planted feet stop sliding (issue 4, "served" output).
//
// Why the root: a generated frame carries the root's ground velocity as model
// channels, and the model reproduces gait, pace and style but not the coupling
// between those channels and the legs (docs/EVALUATION.md measured planted feet
// sliding at 0.4-0.7 m/s). The legs are the more reliable half, so while a
// foot point is in contact the root moves by exactly what keeps that point
// still; in the air the model's root velocity is kept. Heading, height, tilts
// and every joint angle are left as generated.
//
// Per frame t, with o_i(t) the ground-plane offset of foot point i from the
// root (forward kinematics of the generated pose) and c_i = min(w_i(t-1),
// w_i(t)) its contact weight over the step:
//   d_foot = -sum_i c_i (o_i(t) - o_i(t-1)) / sum_i c_i
//   d      = a d_foot + (1 - a) d_model,   a = min(1, sum_i c_i)
//   root(t) = root(t-1) + d
// where d_model is the generated root displacement. w_i falls linearly from 1
// at `full_contact_metres` above the point's ground height to 0 at
// `no_contact_metres`. Ground heights are calibrated on the model's own
// training clips (its seed clips): a low quantile of each point's height.
//
// It needs only the previous frame, so a server can apply it to a live stream
// with no added latency.
#ifndef STYLEMOTION_MODELS_FOOT_CONTACT_H_
#define STYLEMOTION_MODELS_FOOT_CONTACT_H_

#include <array>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "models/eigen_types.h"
#include "models/mocap/skeleton.h"
#include "models/model.h"

namespace stylemotion {

inline constexpr int kFootPoints = 6;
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
};

absl::Status Validate(const FootContactOptions& options);

// What the cleanup knows about one skeleton.
struct FootContactCalibration {
  std::array<int, kFootPoints> bones = {};  // bone index of each foot point
  std::array<double, kFootPoints> ground_heights = {};  // metres (y up)
};

// Calibrates on the model's seed clips (its training data, decoded to poses).
// Fails when the skeleton lacks a foot bone or the model has no seed clip.
absl::StatusOr<FootContactCalibration> CalibrateFootContact(
    const StyleModel& model, const FootContactOptions& options = {});

// One stream's cleanup state: fixed size, no allocation per frame.
class FootContactCleanup {
 public:
  FootContactCleanup(const mocap::Skeleton& skeleton,
                     const FootContactCalibration& calibration,
                     const FootContactOptions& options = {});

  // Rewrites the root ground position (pose_row[0] and [2]) of the next frame
  // of the stream in place. The first frame passes through unchanged.
  void Apply(double* pose_row);

  // Forgets the stream (the next frame passes through).
  void Reset() { has_previous_ = false; }

 private:
  void FootOffsets(const double* pose_row,
                   std::array<Vec3, kFootPoints>* offsets,
                   std::array<double, kFootPoints>* weights);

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
  const FootContactOptions options_;
  bool has_previous_ = false;
  std::array<Vec3, kFootPoints> previous_offsets_;
  std::array<double, kFootPoints> previous_weights_ = {};
  double previous_raw_x_ = 0, previous_raw_z_ = 0;  // generated root
  double previous_x_ = 0, previous_z_ = 0;          // cleaned root
};

// A whole clip (pose rows) through a fresh cleanup.
MatrixD CleanFootContact(const mocap::Skeleton& skeleton,
                         const FootContactCalibration& calibration,
                         const MatrixD& poses,
                         const FootContactOptions& options = {});

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_FOOT_CONTACT_H_
