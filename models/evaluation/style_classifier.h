// A style classifier over windows of real walking: linear discriminant
// analysis, used two ways. C4 v2 (StyleClassifierOptions::StyleSpace()) places
// a clip in the discriminant space; the issue-4 C4, kept as a diagnostic,
// averages posteriors (StyleClassifierOptions{}).
//
// Features of a frame: the end point of every non-root bone relative to the
// root, in the body's heading frame (BodyFrameOffsets), 3 values a bone; the
// hands (hand, fingers, thumb) can be left out. Features of a window, by
// WindowFeatureKind: kPostureAndSwing, the mean and the standard deviation of
// each of those values (posture and swing); kJointSpread, one number a joint,
// its RMS distance from its mean position over the window (how far it swings,
// in any direction). They are standardised,
// and the classes share one covariance, shrunk towards a multiple of the
// identity by the Ledoit-Wolf estimate (no tuned constant). Styles have equal
// priors.
//
// The discriminant space: the standardised features whitened by that
// covariance and projected on the span of the class means (styles - 1
// dimensions). Distances to the centroids there differ from the Mahalanobis
// distances the classifier decides by only in a term common to every style,
// so the nearest centroid is the classifier's answer.
//
// Training data: the walking part of each clip (first to last frame of its
// steady walking, so the standing at both ends is left out; turn-arounds stay
// in), every downsampling phase, windows in the first 80% of it. The last 20%
// (phase 0) is held out and its accuracy reported. (Training only on windows
// that move throughout was tried for the style space and read every gate
// worse: docs/EVALUATION.md.)
#ifndef STYLEMOTION_MODELS_EVALUATION_STYLE_CLASSIFIER_H_
#define STYLEMOTION_MODELS_EVALUATION_STYLE_CLASSIFIER_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "models/evaluation/real_clips.h"
#include "models/math/eigen_types.h"
#include "models/mocap/skeleton.h"

namespace stylemotion::evaluation {

// m/s: slower than this the body stands (as SteadyWalkingRanges).
inline constexpr double kMovingSpeed = 0.2;

enum class WindowFeatureKind { kPostureAndSwing, kJointSpread };

struct StyleClassifierOptions {
  double window_seconds = 1.0;
  double hop_seconds = 0.1;        // between windows, in training and in use
  double held_out_fraction = 0.2;  // the end of each clip's walking
  WindowFeatureKind features = WindowFeatureKind::kPostureAndSwing;
  bool include_hands = true;
  // A window moves when its mean root ground speed is at least kMovingSpeed;
  // with this, when its 0.5 s mean speed is at every frame (it holds no
  // standing, no start from or stop to it).
  bool moving_throughout = false;

  // C4 v2's space: joint spread over 3 s windows of walking (two to three
  // gait cycles, so a window holds whole cycles of any style), hands left out
  // (CMU's hand markers are the noisiest and carry no gait). Posture is left
  // out too: it tells takes apart more than styles (docs/EVALUATION.md).
  static StyleClassifierOptions StyleSpace() {
    StyleClassifierOptions o;
    o.window_seconds = 3.0;
    o.include_hands = false;
    o.features = WindowFeatureKind::kJointSpread;
    o.moving_throughout = true;
    return o;
  }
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
  bool moving = false;  // see StyleClassifierOptions::moving_throughout
  Eigen::VectorXd posterior;
  Eigen::VectorXd position;  // in the discriminant space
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

  // Class means in the discriminant space, one column per style.
  const Eigen::MatrixXd& centroids() const { return centroids_; }
  // The style whose centroid is nearest `position`; -1 for a vector of
  // another size (an empty position: no moving window).
  int NearestStyle(const Eigen::VectorXd& position) const;

  // Per-frame features (frames x 3 per bone used).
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
  Eigen::VectorXd Standardised(const MatrixD& frame_features, int begin) const;
  struct WindowSpeeds {
    std::vector<double> frame;   // RootGroundSpeed
    std::vector<double> smooth;  // SmoothSpeed
  };
  WindowSpeeds Speeds(const MatrixD& poses) const;
  // Whether the window starting at `start` moves (ClassifiedWindow::moving).
  bool Moving(const WindowSpeeds& speeds, int start) const;

  mocap::Skeleton skeleton_;
  double fps_ = 30;
  std::vector<std::string> style_names_;
  int window_frames_ = 30;
  int hop_frames_ = 3;
  WindowFeatureKind features_ = WindowFeatureKind::kPostureAndSwing;
  bool moving_throughout_ = false;
  std::vector<int> bones_;  // the bones whose end points are features
  Eigen::VectorXd feature_mean_, feature_scale_;  // standardisation
  Eigen::MatrixXd weights_;                       // features x styles
  Eigen::VectorXd offsets_;                       // per style
  Eigen::MatrixXd projection_;  // discriminant dims x features
  Eigen::MatrixXd centroids_;   // discriminant dims x styles
  double shrinkage_ = 0;
  HeldOutEvaluation held_out_;
};

}  // namespace stylemotion::evaluation

#endif  // STYLEMOTION_MODELS_EVALUATION_STYLE_CLASSIFIER_H_
