#include "models/evaluation/style_classifier.h"

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "common/status_macros.h"
#include "models/evaluation/motion_measures.h"

namespace stylemotion::evaluation {
namespace {

bool IsHandBone(const std::string& name) {
  for (const char* hand :
       {"lhand", "lfingers", "lthumb", "rhand", "rfingers", "rthumb"}) {
    if (name == hand) return true;
  }
  return false;
}

// Window starts of `length` frames every `hop` frames inside [begin, end).
std::vector<int> Starts(int begin, int end, int length, int hop) {
  std::vector<int> starts;
  for (int s = begin; s + length <= end; s += hop) starts.push_back(s);
  return starts;
}

// The Ledoit-Wolf weight of mu I (mu = the sample covariance's mean
// eigenvalue) in the shrunk covariance of rows `residuals` (n x d) whose sample
// covariance is `sample`.
double LedoitWolfShrinkage(const Eigen::MatrixXd& residuals,
                           const Eigen::MatrixXd& sample) {
  const int n = static_cast<int>(residuals.rows());
  const int d = static_cast<int>(residuals.cols());
  const double mu = sample.trace() / d;
  const double distance =
      (sample - mu * Eigen::MatrixXd::Identity(d, d)).squaredNorm();
  double spread = 0;
  const Eigen::MatrixXd projected = residuals * sample;
  for (int i = 0; i < n; ++i) {
    const double norm = residuals.row(i).squaredNorm();
    spread += norm * norm - 2 * residuals.row(i).dot(projected.row(i));
  }
  spread = (spread + n * sample.squaredNorm()) / (static_cast<double>(n) * n);
  return distance > 0 ? std::clamp(spread / distance, 0.0, 1.0) : 1.0;
}

// Confusion and accuracies of predicted against true labels.
HeldOutEvaluation ScoreHeldOut(const std::vector<int>& predicted,
                               const std::vector<int>& labels, int styles) {
  HeldOutEvaluation h;
  h.windows = static_cast<int>(labels.size());
  h.confusion = Eigen::MatrixXi::Zero(styles, styles);
  for (size_t i = 0; i < labels.size(); ++i)
    ++h.confusion(labels[i], predicted[i]);
  int right = 0;
  h.style_accuracy.assign(styles, 0.0);
  for (int s = 0; s < styles; ++s) {
    right += h.confusion(s, s);
    const int total = h.confusion.row(s).sum();
    h.style_accuracy[s] =
        total > 0 ? static_cast<double>(h.confusion(s, s)) / total : 0;
  }
  h.accuracy = h.windows > 0 ? static_cast<double>(right) / h.windows : 0;
  return h;
}

// Per feature, the mean and 1 / standard deviation of the rows.
void FitStandardisation(const std::vector<Eigen::VectorXd>& rows,
                        Eigen::VectorXd* mean, Eigen::VectorXd* scale) {
  const int n = static_cast<int>(rows.size());
  *mean = Eigen::VectorXd::Zero(rows[0].size());
  for (const Eigen::VectorXd& x : rows) *mean += x;
  *mean /= n;
  Eigen::VectorXd var = Eigen::VectorXd::Zero(rows[0].size());
  for (const Eigen::VectorXd& x : rows) {
    var += (x - *mean).array().square().matrix();
  }
  *scale = (var / (n - 1)).cwiseSqrt().cwiseMax(1e-9).cwiseInverse();
}

// Each style's mean row (d x styles) and each row less its style's mean.
absl::Status ClassMeansAndResiduals(const std::vector<Eigen::VectorXd>& rows,
                                    const std::vector<int>& labels,
                                    const std::vector<std::string>& names,
                                    Eigen::MatrixXd* means_out,
                                    Eigen::MatrixXd* residuals) {
  const int n = static_cast<int>(rows.size()), d = rows[0].size();
  const int styles = static_cast<int>(names.size());
  Eigen::MatrixXd& means = *means_out;
  means = Eigen::MatrixXd::Zero(d, styles);
  std::vector<int> counts(styles, 0);
  for (int i = 0; i < n; ++i) {
    means.col(labels[i]) += rows[i];
    ++counts[labels[i]];
  }
  for (int s = 0; s < styles; ++s) {
    if (counts[s] == 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("style '", names[s], "' has no training window"));
    }
    means.col(s) /= counts[s];
  }
  residuals->resize(n, d);
  for (int i = 0; i < n; ++i)
    residuals->row(i) = (rows[i] - means.col(labels[i])).transpose();
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<StyleClassifier> StyleClassifier::Train(
    const RealClips& clips, const StyleClassifierOptions& options) {
  if (!(options.window_seconds > 0) || !(options.hop_seconds > 0) ||
      !(options.held_out_fraction > 0 && options.held_out_fraction < 1)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "StyleClassifierOptions: window_seconds = ", options.window_seconds,
        ", hop_seconds = ", options.hop_seconds,
        ", held_out_fraction = ", options.held_out_fraction,
        "; need window > 0, hop > 0 and 0 < held_out_fraction < 1"));
  }
  StyleClassifier c;
  c.skeleton_ = clips.skeleton;
  c.fps_ = clips.fps;
  c.style_names_ = clips.style_names();
  c.window_frames_ = std::max(
      2, static_cast<int>(std::lround(options.window_seconds * clips.fps)));
  c.hop_frames_ = std::max(
      1, static_cast<int>(std::lround(options.hop_seconds * clips.fps)));
  c.features_ = options.features;
  c.moving_throughout_ = options.moving_throughout;
  for (int b = 1; b < clips.skeleton.num_bones(); ++b) {
    if (options.include_hands || !IsHandBone(clips.skeleton.bones[b].name)) {
      c.bones_.push_back(b);
    }
  }
  const int styles = clips.num_styles();
  if (styles < 2) return absl::InvalidArgumentError("need at least 2 styles");

  // Raw window features: training (all phases, first part) and held out (phase
  // 0).
  std::vector<Eigen::VectorXd> train, test;
  std::vector<int> train_label, test_label;
  for (int s = 0; s < styles; ++s) {
    const RealClip& clip = clips.clips[s];
    const int begin = clip.walking.begin, end = clip.walking.end;
    const int split =
        begin + static_cast<int>(std::lround((1 - options.held_out_fraction) *
                                             (end - begin)));
    for (size_t phase = 0; phase < clip.phase_poses.size(); ++phase) {
      const MatrixD& poses = clip.phase_poses[phase];
      const MatrixD features = c.FrameFeatures(poses);
      const int last = static_cast<int>(poses.rows());
      for (int start : Starts(begin, std::min(split, last), c.window_frames_,
                              c.hop_frames_)) {
        train.push_back(c.WindowFeatures(features, start));
        train_label.push_back(s);
      }
      if (phase != 0) continue;
      for (int start : Starts(split, std::min(end, last), c.window_frames_,
                              c.hop_frames_)) {
        test.push_back(c.WindowFeatures(features, start));
        test_label.push_back(s);
      }
    }
  }
  if (train.empty()) {
    return absl::InvalidArgumentError("no training window in any clip");
  }
  const int n = static_cast<int>(train.size());
  const int d = static_cast<int>(train[0].size());
  if (n <= d) {
    return absl::InvalidArgumentError(
        absl::StrCat("only ", n, " training windows for ", d, " features"));
  }

  // Standardise.
  FitStandardisation(train, &c.feature_mean_, &c.feature_scale_);
  auto standardise = [&c](const Eigen::VectorXd& x) -> Eigen::VectorXd {
    return (x - c.feature_mean_).cwiseProduct(c.feature_scale_);
  };

  // Class means and within-class residuals.
  std::vector<Eigen::VectorXd> standardised;
  for (const Eigen::VectorXd& x : train) standardised.push_back(standardise(x));
  Eigen::MatrixXd means, residuals;
  RETURN_IF_ERROR(ClassMeansAndResiduals(standardised, train_label,
                                         c.style_names_, &means, &residuals));
  const Eigen::MatrixXd sample =
      residuals.transpose() * residuals / static_cast<double>(n);

  // Ledoit-Wolf shrinkage towards mu I.
  const double mu = sample.trace() / d;
  c.shrinkage_ = LedoitWolfShrinkage(residuals, sample);
  const Eigen::MatrixXd covariance =
      (1 - c.shrinkage_) * sample +
      c.shrinkage_ * mu * Eigen::MatrixXd::Identity(d, d);
  const Eigen::LLT<Eigen::MatrixXd> llt(covariance);
  if (llt.info() != Eigen::Success) {
    return absl::InternalError(
        "the shrunk covariance is not positive definite");
  }
  c.weights_ = llt.solve(means);
  c.offsets_.resize(styles);
  for (int s = 0; s < styles; ++s) {
    c.offsets_[s] = -0.5 * means.col(s).dot(c.weights_.col(s));
  }

  // Discriminant space: whiten (L^-1 x for covariance L L^T), then project on
  // an orthonormal basis Q of the span of the centred class means; as one
  // matrix P = Q^T L^-1 = (L^-T Q)^T.
  const Eigen::MatrixXd whitened_means = llt.matrixL().solve(means);
  const Eigen::MatrixXd centred =
      whitened_means.colwise() - whitened_means.rowwise().mean();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(centred, Eigen::ComputeThinU);
  const Eigen::MatrixXd basis = svd.matrixU().leftCols(styles - 1);
  c.projection_ = llt.matrixU().solve(basis).transpose();
  c.centroids_ = c.projection_ * means;

  // Held-out accuracy.
  std::vector<int> predicted(test.size());
  for (size_t i = 0; i < test.size(); ++i) {
    const Eigen::VectorXd scores =
        c.weights_.transpose() * standardise(test[i]) + c.offsets_;
    scores.maxCoeff(&predicted[i]);
  }
  c.held_out_ = ScoreHeldOut(predicted, test_label, styles);
  return c;
}

MatrixD StyleClassifier::FrameFeatures(const MatrixD& poses) const {
  const std::vector<std::vector<Vec3>> body =
      BodyFrameOffsets(skeleton_, poses);
  MatrixD features(poses.rows(), 3 * bones_.size());
  for (int t = 0; t < poses.rows(); ++t) {
    for (size_t k = 0; k < bones_.size(); ++k) {
      features.block<1, 3>(t, 3 * k) = body[t][bones_[k]].transpose();
    }
  }
  return features;
}

Eigen::VectorXd StyleClassifier::WindowFeatures(const MatrixD& frame_features,
                                                int begin) const {
  const int d = static_cast<int>(frame_features.cols());
  const auto block = frame_features.middleRows(begin, window_frames_);
  const Eigen::RowVectorXd mean = block.colwise().mean();
  const Eigen::VectorXd swing =
      ((block.rowwise() - mean).array().square().colwise().sum() /
       window_frames_)
          .sqrt()
          .transpose();
  if (features_ == WindowFeatureKind::kJointSpread) {
    // RMS distance of each joint from its mean position over the window.
    Eigen::VectorXd spread(d / 3);
    for (int k = 0; k < d / 3; ++k) spread[k] = swing.segment<3>(3 * k).norm();
    return spread;
  }
  Eigen::VectorXd out(2 * d);
  out.head(d) = mean.transpose();
  out.tail(d) = swing;
  return out;
}

StyleClassifier::WindowSpeeds StyleClassifier::Speeds(
    const MatrixD& poses) const {
  return {RootGroundSpeed(poses, fps_), SmoothSpeed(poses, fps_)};
}

bool StyleClassifier::Moving(const WindowSpeeds& speeds, int start) const {
  double mean = 0, slowest = speeds.smooth[start];
  for (int t = start; t < start + window_frames_ - 1; ++t) {
    mean += speeds.frame[t];
    slowest = std::min(slowest, speeds.smooth[t]);
  }
  return moving_throughout_ ? slowest >= kMovingSpeed
                            : mean / (window_frames_ - 1) >= kMovingSpeed;
}

Eigen::VectorXd StyleClassifier::Standardised(const MatrixD& frame_features,
                                              int begin) const {
  return (WindowFeatures(frame_features, begin) - feature_mean_)
      .cwiseProduct(feature_scale_);
}

int StyleClassifier::NearestStyle(const Eigen::VectorXd& position) const {
  if (position.size() != centroids_.rows()) return -1;
  int nearest = 0;
  (centroids_.colwise() - position).colwise().squaredNorm().minCoeff(&nearest);
  return nearest;
}

Eigen::VectorXd StyleClassifier::WindowPosterior(const MatrixD& frame_features,
                                                 int begin) const {
  const Eigen::VectorXd x = Standardised(frame_features, begin);
  Eigen::VectorXd scores = weights_.transpose() * x + offsets_;
  scores.array() -= scores.maxCoeff();
  scores = scores.array().exp();
  return scores / scores.sum();
}

std::vector<ClassifiedWindow> StyleClassifier::ClassifiedWindows(
    const MatrixD& poses) const {
  std::vector<ClassifiedWindow> windows;
  if (poses.rows() < window_frames_ || !poses.allFinite()) return windows;
  const MatrixD features = FrameFeatures(poses);
  const WindowSpeeds speeds = Speeds(poses);
  for (int start :
       Starts(0, static_cast<int>(poses.rows()), window_frames_, hop_frames_)) {
    windows.push_back({start, Moving(speeds, start),
                       WindowPosterior(features, start),
                       projection_ * Standardised(features, start)});
  }
  return windows;
}

std::vector<double> StyleClassifier::MeanPosterior(const MatrixD& poses) const {
  std::vector<double> mean(num_styles(), 0.0);
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(num_styles());
  int used = 0;
  for (const ClassifiedWindow& w : ClassifiedWindows(poses)) {
    if (!w.moving) continue;
    sum += w.posterior;
    ++used;
  }
  if (used == 0) return mean;
  for (int s = 0; s < num_styles(); ++s) mean[s] = sum[s] / used;
  return mean;
}

}  // namespace stylemotion::evaluation
