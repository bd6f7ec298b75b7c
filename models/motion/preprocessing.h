// Preprocessing between pose rows (mocap/skeleton.h) and model features, after
// Taylor's preprocess1/preprocess2 (docs/design/models.md 1.2-1.4) and its
// exact inverse (postprocess1/2).
//
// Body-centred channels: a pose row with its 6 root channels replaced by
//   [tilt_forward, tilt_right, heading_change, forward_speed, lateral_speed,
//   height]
// (radians, radians per frame, metres per frame, metres). The bone exp-maps
// follow unchanged. Features are the non-constant body-centred channels,
// normalised to zero mean and unit variance.
#ifndef STYLEMOTION_MODELS_MOTION_PREPROCESSING_H_
#define STYLEMOTION_MODELS_MOTION_PREPROCESSING_H_

#include <vector>

#include "absl/status/statusor.h"
#include "models/math/eigen_types.h"
#include "models/mocap/skeleton.h"

namespace stylemotion {

constexpr int kRootChannels = 6;

// Keeps every `drop_rate`-th frame starting at `phase` (no filtering, as
// Taylor).
MatrixD DropFrames(const MatrixD& frames, int drop_rate, int phase = 0);

// Heading of a root rotation: angle of the hip (local x) axis on the ground
// plane, atan2(z, x) of W(root) * x.
double RootHeading(const Mat3& root_rotation);

// Pose rows -> body-centred channels (preprocess1). The last frame copies the
// velocities of the one before, as Taylor's code does.
MatrixD PosesToBodyCentred(const MatrixD& poses);

// Where an integrated root trajectory starts.
struct RootState {
  double heading = 0;  // radians
  double x = 0;        // metres
  double z = 0;
};
RootState InitialRootState(const MatrixD& poses);
// Where the frame after the last of `poses` (at least 2 rows) starts: the
// last frame's ground position and heading, moved on by its velocity.
RootState ContinuingRootState(const MatrixD& poses);

// Streams body-centred rows back into pose rows, integrating heading and ground
// position (postprocess2): frame t's velocities move the root to frame t + 1.
class RootIntegrator {
 public:
  explicit RootIntegrator(const RootState& start = {}) : state_(start) {}
  // Writes the pose row for one body-centred row.
  void Next(const double* body_centred, int size, double* pose_out);
  const RootState& state() const { return state_; }

 private:
  RootState state_;
};

// Body-centred channels -> pose rows for a whole clip.
MatrixD BodyCentredToPoses(const MatrixD& body_centred,
                           const RootState& start = {});

// Which channels are modelled and how they are normalised.
struct FeatureSpec {
  int channel_count = 0;  // body-centred channels per frame (96 for CMU)
  std::vector<int> kept_channels;  // indices of modelled channels, ascending
  Vector mean;                     // per kept channel
  Vector stddev;                   // per kept channel (N - 1 denominator)
  std::vector<double>
      fill_values;  // every channel's mean, to refill dropped ones
  int num_features() const { return static_cast<int>(kept_channels.size()); }
};

// Fits the spec over all frames of all clips. A channel whose standard
// deviation is at most `constant_threshold` is constant and dropped.
absl::StatusOr<FeatureSpec> FitFeatureSpec(
    const std::vector<MatrixD>& body_centred_clips,
    double constant_threshold = 1e-6);

// Body-centred rows -> normalised features (float), and back.
Matrix NormalizeFeatures(const FeatureSpec& spec, const MatrixD& body_centred);
void DenormalizeFeatures(const FeatureSpec& spec, const float* features,
                         double* body_centred);
MatrixD DenormalizeFeatures(const FeatureSpec& spec, const Matrix& features);

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_MOTION_PREPROCESSING_H_
