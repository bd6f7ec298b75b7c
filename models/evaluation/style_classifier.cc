#include "models/evaluation/style_classifier.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace stylemotion::evaluation {
namespace {

// Window starts of `length` frames every `hop` frames inside [begin, end).
std::vector<int> Starts(int begin, int end, int length, int hop) {
  std::vector<int> starts;
  for (int s = begin; s + length <= end; s += hop) starts.push_back(s);
  return starts;
}

}  // namespace

absl::StatusOr<StyleClassifier> StyleClassifier::Train(
    const RealClips& clips, const StyleClassifierOptions& options) {
  if (!(options.window_seconds > 0) || !(options.hop_seconds > 0) ||
      !(options.held_out_fraction > 0 && options.held_out_fraction < 1)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "StyleClassifierOptions: window_seconds = ",
        options.window_seconds,
        ", hop_seconds = ",
        options.hop_seconds,
        ", held_out_fraction = ",
        options.held_out_fraction,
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
      for (int start : Starts(
               begin, std::min(split, last), c.window_frames_, c.hop_frames_)) {
        train.push_back(c.WindowFeatures(features, start));
        train_label.push_back(s);
      }
      if (phase != 0) continue;
      for (int start : Starts(
               split, std::min(end, last), c.window_frames_, c.hop_frames_)) {
        test.push_back(c.WindowFeatures(features, start));
        test_label.push_back(s);
      }
    }
  }
  const int n = static_cast<int>(train.size());
  const int d = static_cast<int>(train[0].size());
  if (n <= d) {
    return absl::InvalidArgumentError(
        absl::StrCat("only ", n, " training windows for ", d, " features"));
  }

  // Standardise.
  c.feature_mean_ = Eigen::VectorXd::Zero(d);
  for (const Eigen::VectorXd& x : train) c.feature_mean_ += x;
  c.feature_mean_ /= n;
  Eigen::VectorXd var = Eigen::VectorXd::Zero(d);
  for (const Eigen::VectorXd& x : train) {
    var += (x - c.feature_mean_).array().square().matrix();
  }
  c.feature_scale_ = (var / (n - 1)).cwiseSqrt().cwiseMax(1e-9).cwiseInverse();
  auto standardise = [&c](const Eigen::VectorXd& x) -> Eigen::VectorXd {
    return (x - c.feature_mean_).cwiseProduct(c.feature_scale_);
  };

  // Class means and within-class residuals.
  Eigen::MatrixXd means = Eigen::MatrixXd::Zero(d, styles);
  std::vector<int> counts(styles, 0);
  for (int i = 0; i < n; ++i) {
    means.col(train_label[i]) += standardise(train[i]);
    ++counts[train_label[i]];
  }
  for (int s = 0; s < styles; ++s) {
    if (counts[s] == 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "style '", c.style_names_[s], "' has no training window"));
    }
    means.col(s) /= counts[s];
  }
  Eigen::MatrixXd residuals(n, d);
  for (int i = 0; i < n; ++i) {
    residuals.row(i) =
        (standardise(train[i]) - means.col(train_label[i])).transpose();
  }
  const Eigen::MatrixXd sample =
      residuals.transpose() * residuals / static_cast<double>(n);

  // Ledoit-Wolf shrinkage towards mu I.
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
  c.shrinkage_ = distance > 0 ? std::clamp(spread / distance, 0.0, 1.0) : 1.0;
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

  // Held-out accuracy.
  HeldOutEvaluation& h = c.held_out_;
  h.windows = static_cast<int>(test.size());
  h.confusion = Eigen::MatrixXi::Zero(styles, styles);
  for (size_t i = 0; i < test.size(); ++i) {
    const Eigen::VectorXd scores =
        c.weights_.transpose() * standardise(test[i]) + c.offsets_;
    int predicted = 0;
    scores.maxCoeff(&predicted);
    ++h.confusion(test_label[i], predicted);
  }
  int right = 0;
  h.style_accuracy.assign(styles, 0.0);
  for (int s = 0; s < styles; ++s) {
    right += h.confusion(s, s);
    const int total = h.confusion.row(s).sum();
    h.style_accuracy[s] =
        total > 0 ? static_cast<double>(h.confusion(s, s)) / total : 0;
  }
  h.accuracy = h.windows > 0 ? static_cast<double>(right) / h.windows : 0;
  return c;
}

MatrixD StyleClassifier::FrameFeatures(const MatrixD& poses) const {
  const int bones = skeleton_.num_bones();
  MatrixD features(poses.rows(), 3 * (bones - 1));
  for (int t = 0; t < poses.rows(); ++t) {
    const double* row = poses.row(t).data();
    const Mat3 root = mocap::ExpMapToRotation(Vec3(row[3], row[4], row[5]));
    Vec3 hips = root.col(0);
    hips.y() = 0;
    hips = hips.norm() > 1e-9 ? Vec3(hips.normalized()) : Vec3::UnitX();
    const Vec3 forward = hips.cross(Vec3::UnitY());
    const std::vector<Vec3> joints = mocap::JointWorldPositions(skeleton_, row);
    for (int b = 1; b < bones; ++b) {
      const Vec3 offset = joints[b] - joints[0];
      features(t, 3 * (b - 1)) = offset.dot(hips);
      features(t, 3 * (b - 1) + 1) = offset.y();
      features(t, 3 * (b - 1) + 2) = offset.dot(forward);
    }
  }
  return features;
}

Eigen::VectorXd StyleClassifier::WindowFeatures(const MatrixD& frame_features,
                                                int begin) const {
  const int d = static_cast<int>(frame_features.cols());
  const auto block = frame_features.middleRows(begin, window_frames_);
  Eigen::VectorXd out(2 * d);
  const Eigen::RowVectorXd mean = block.colwise().mean();
  out.head(d) = mean.transpose();
  out.tail(d) = ((block.rowwise() - mean).array().square().colwise().sum() /
                 window_frames_)
                    .sqrt()
                    .transpose();
  return out;
}

Eigen::VectorXd StyleClassifier::WindowPosterior(const MatrixD& frame_features,
                                                 int begin) const {
  const Eigen::VectorXd x =
      (WindowFeatures(frame_features, begin) - feature_mean_)
          .cwiseProduct(feature_scale_);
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
  const std::vector<double> speed = RootGroundSpeed(poses, fps_);
  for (int start :
       Starts(0, static_cast<int>(poses.rows()), window_frames_, hop_frames_)) {
    double mean_speed = 0;
    for (int t = start; t < start + window_frames_ - 1; ++t)
      mean_speed += speed[t];
    windows.push_back({start,
                       mean_speed / (window_frames_ - 1) >= kMovingSpeed,
                       WindowPosterior(features, start)});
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
