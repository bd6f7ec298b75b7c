// A style classifier for criterion C4: linear discriminant analysis over short
// windows of real walking.
//
// Features of a frame: the end point of every non-root bone relative to the
// root, in the body's heading frame (x along the hip line on the ground, y up,
// z forward = perpendicular to the hip line), 3 x 30 values. Features of a
// window: the mean and the standard deviation of each of those over the window
// (posture and how it swings). They are standardised, and the classes share one
// covariance, shrunk towards a multiple of the identity by the Ledoit-Wolf
// estimate (no tuned constant). Styles have equal priors.
//
// Training data: the walking part of each clip (first to last frame of its
// steady walking, so the standing at both ends is left out; turn-arounds stay
// in), every downsampling phase, windows in the first 80% of it. The last 20%
// (phase 0) is held out and its accuracy reported.
#ifndef STYLEMOTION_MODELS_EVALUATION_STYLE_CLASSIFIER_H_
#define STYLEMOTION_MODELS_EVALUATION_STYLE_CLASSIFIER_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "models/eigen_types.h"
#include "models/evaluation/real_clips.h"
#include "models/mocap/skeleton.h"

namespace stylemotion::evaluation {

// m/s: slower than this the body stands (as SteadyWalkingRanges).
inline constexpr double kMovingSpeed = 0.2;

struct StyleClassifierOptions {
  double window_seconds = 1.0;
  double hop_seconds = 0.1;        // between windows, in training and in use
  double held_out_fraction = 0.2;  // the end of each clip's walking
};

struct HeldOutEvaluation {
  int windows = 0;
  double accuracy = 0;                 // fraction of windows classified right
  std::vector<double> style_accuracy;  // per true style
  Eigen::MatrixXi confusion;           // [true][predicted] window counts
};

// One window of a clip as the classifier sees it.
struct ClassifiedWindow {
  int start = 0;        // first frame
  bool moving = false;  // mean root ground speed >= kMovingSpeed
  Eigen::VectorXd posterior;
};

class StyleClassifier {
 public:
  static absl::StatusOr<StyleClassifier> Train(
      const RealClips& clips, const StyleClassifierOptions& options = {});

  int num_styles() const { return static_cast<int>(style_names_.size()); }
  const std::vector<std::string>& style_names() const { return style_names_; }
  int window_frames() const { return window_frames_; }
  int hop_frames() const { return hop_frames_; }
  double shrinkage() const { return shrinkage_; }
  const HeldOutEvaluation& held_out() const { return held_out_; }

  // Per-frame features (frames x 90).
  MatrixD FrameFeatures(const MatrixD& poses) const;
  // Style posterior of the window of frame features starting at `begin`.
  Eigen::VectorXd WindowPosterior(const MatrixD& frame_features,
                                  int begin) const;
  // Every window of the clip (one every hop_frames()), in time order; empty
  // when the clip is shorter than a window or not finite.
  std::vector<ClassifiedWindow> ClassifiedWindows(const MatrixD& poses) const;
  // Posterior averaged over the clip's windows (one every hop_frames()) in
  // which the root moves: mean ground speed >= kMovingSpeed. Standing carries
  // no walking style and the classifier never saw it. All zeros when no window
  // moves or the clip is not finite.
  std::vector<double> MeanPosterior(const MatrixD& poses) const;

 private:
  StyleClassifier() = default;
  Eigen::VectorXd WindowFeatures(const MatrixD& frame_features,
                                 int begin) const;

  mocap::Skeleton skeleton_;
  double fps_ = 30;
  std::vector<std::string> style_names_;
  int window_frames_ = 30;
  int hop_frames_ = 3;
  Eigen::VectorXd feature_mean_, feature_scale_;  // standardisation
  Eigen::MatrixXd weights_;                       // features x styles
  Eigen::VectorXd offsets_;                       // per style
  double shrinkage_ = 0;
  HeldOutEvaluation held_out_;
};

}  // namespace stylemotion::evaluation

#endif  // STYLEMOTION_MODELS_EVALUATION_STYLE_CLASSIFIER_H_
