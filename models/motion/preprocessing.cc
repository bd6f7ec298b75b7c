#include "models/motion/preprocessing.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "absl/strings/str_cat.h"

namespace stylemotion {
namespace {

constexpr double kPi = 3.14159265358979323846;

double WrapAngle(double angle) {
  angle = std::fmod(angle + kPi, 2 * kPi);
  if (angle < 0) angle += 2 * kPi;
  return angle - kPi;
}

Mat3 RootRotation(const double* pose_row) {
  return mocap::ExpMapToRotation(Vec3(pose_row[3], pose_row[4], pose_row[5]));
}

// Rebuilds the root rotation from the two tilts and the heading: the hip axis r
// is fixed by tilt_right and the heading, and the forward axis f is the unit
// vector perpendicular to r with the right tilt that points ahead (r x up
// side).
Mat3 RotationFromTiltsAndHeading(double tilt_forward, double tilt_right,
                                 double heading) {
  const Vec3 up(0, 1, 0);
  const Vec3 r(std::sin(tilt_right) * std::cos(heading), -std::cos(tilt_right),
               std::sin(tilt_right) * std::sin(heading));
  Vec3 e1 = up - up.dot(r) * r;
  const double e1_norm = e1.norm();
  e1 = e1_norm > 1e-12 ? Vec3(e1 / e1_norm) : Vec3(1, 0, 0);
  const Vec3 e2 = r.cross(e1).normalized();
  const double a =
      std::clamp(-std::cos(tilt_forward) / std::max(e1.y(), 1e-12), -1.0, 1.0);
  const double b = std::sqrt(std::max(0.0, 1.0 - a * a));
  const Vec3 f = (a * e1 + b * e2).normalized();
  Mat3 R;
  R.col(0) = r;
  R.col(1) = f.cross(r);
  R.col(2) = f;
  return R;
}

}  // namespace

MatrixD DropFrames(const MatrixD& frames, int drop_rate, int phase) {
  const int rows =
      frames.rows() > phase
          ? static_cast<int>((frames.rows() - phase + drop_rate - 1) /
                             drop_rate)
          : 0;
  MatrixD out(rows, frames.cols());
  for (int i = 0; i < rows; ++i) out.row(i) = frames.row(phase + i * drop_rate);
  return out;
}

double RootHeading(const Mat3& root_rotation) {
  const Vec3 r = root_rotation.col(0);
  return std::atan2(r.z(), r.x());
}

MatrixD PosesToBodyCentred(const MatrixD& poses) {
  const int frames = static_cast<int>(poses.rows());
  MatrixD out = poses;
  if (frames == 0) return out;
  std::vector<double> heading(frames);
  for (int t = 0; t < frames; ++t) {
    const Mat3 R = RootRotation(poses.row(t).data());
    const Vec3 f = R.col(2), r = R.col(0);
    heading[t] = RootHeading(R);
    out(t, 0) = std::acos(std::clamp(-f.y(), -1.0, 1.0));
    out(t, 1) = std::acos(std::clamp(-r.y(), -1.0, 1.0));
    out(t, 5) = poses(t, 1);
  }
  for (int t = 0; t + 1 < frames; ++t) {
    const double dx = poses(t + 1, 0) - poses(t, 0);
    const double dz = poses(t + 1, 2) - poses(t, 2);
    const double m = std::hypot(dx, dz);
    const double direction = std::atan2(dz, dx);
    out(t, 2) = WrapAngle(heading[t + 1] - heading[t]);
    out(t, 3) = m * std::cos(heading[t] - direction);
    out(t, 4) = m * std::sin(heading[t] - direction);
  }
  if (frames >= 2) {
    for (int c = 2; c <= 4; ++c) out(frames - 1, c) = out(frames - 2, c);
  } else {
    for (int c = 2; c <= 4; ++c) out(0, c) = 0;
  }
  return out;
}

RootState InitialRootState(const MatrixD& poses) {
  RootState state;
  if (poses.rows() == 0) return state;
  state.heading = RootHeading(RootRotation(poses.row(0).data()));
  state.x = poses(0, 0);
  state.z = poses(0, 2);
  return state;
}

RootState ContinuingRootState(const MatrixD& poses) {
  if (poses.rows() < 2) return InitialRootState(poses);
  const MatrixD tail = poses.bottomRows(2);
  // The last row's body-centred velocities copy the one before (the step
  // from the second-last frame to the last), as PosesToBodyCentred does.
  const MatrixD body_centred = PosesToBodyCentred(tail);
  RootIntegrator integrator(InitialRootState(tail.bottomRows(1)));
  std::vector<double> pose(body_centred.cols());
  integrator.Next(body_centred.row(1).data(),
                  static_cast<int>(body_centred.cols()), pose.data());
  return integrator.state();
}

void RootIntegrator::Next(const double* body_centred, int size,
                          double* pose_out) {
  std::copy_n(body_centred, size, pose_out);
  pose_out[0] = state_.x;
  pose_out[1] = body_centred[5];
  pose_out[2] = state_.z;
  const Mat3 R = RotationFromTiltsAndHeading(body_centred[0], body_centred[1],
                                             state_.heading);
  const Vec3 r = mocap::RotationToExpMap(R);
  pose_out[3] = r.x();
  pose_out[4] = r.y();
  pose_out[5] = r.z();
  // This frame's velocities carry the root to the next frame.
  const double u = body_centred[3], w = body_centred[4];
  const double m = std::hypot(u, w);
  const double direction = state_.heading - std::atan2(w, u);
  state_.x += m * std::cos(direction);
  state_.z += m * std::sin(direction);
  state_.heading = WrapAngle(state_.heading + body_centred[2]);
}

MatrixD BodyCentredToPoses(const MatrixD& body_centred,
                           const RootState& start) {
  MatrixD poses(body_centred.rows(), body_centred.cols());
  RootIntegrator integrator(start);
  for (int t = 0; t < body_centred.rows(); ++t) {
    integrator.Next(body_centred.row(t).data(),
                    static_cast<int>(body_centred.cols()), poses.row(t).data());
  }
  return poses;
}

absl::StatusOr<FeatureSpec> FitFeatureSpec(const std::vector<MatrixD>& clips,
                                           double constant_threshold) {
  if (clips.empty())
    return absl::InvalidArgumentError("no clips to fit features on");
  const int channels = static_cast<int>(clips[0].cols());
  Eigen::Index frames = 0;
  for (const MatrixD& clip : clips) {
    if (clip.cols() != channels) {
      return absl::InvalidArgumentError(absl::StrCat(
          "clip has ", clip.cols(), " channels, expected ", channels));
    }
    if (!clip.allFinite())
      return absl::InvalidArgumentError("clip has non-finite values");
    frames += clip.rows();
  }
  if (frames < 2)
    return absl::InvalidArgumentError("need at least 2 frames to fit features");
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(channels);
  for (const MatrixD& clip : clips) sum += clip.colwise().sum().transpose();
  const Eigen::VectorXd mean = sum / static_cast<double>(frames);
  Eigen::VectorXd squares = Eigen::VectorXd::Zero(channels);
  for (const MatrixD& clip : clips) {
    squares += (clip.rowwise() - mean.transpose())
                   .array()
                   .square()
                   .colwise()
                   .sum()
                   .matrix()
                   .transpose();
  }
  const Eigen::VectorXd stddev =
      (squares / static_cast<double>(frames - 1)).cwiseSqrt();

  FeatureSpec spec;
  spec.channel_count = channels;
  spec.fill_values.assign(mean.data(), mean.data() + channels);
  for (int c = 0; c < channels; ++c) {
    if (stddev[c] > constant_threshold) spec.kept_channels.push_back(c);
  }
  spec.mean.resize(spec.num_features());
  spec.stddev.resize(spec.num_features());
  for (int i = 0; i < spec.num_features(); ++i) {
    spec.mean[i] = static_cast<float>(mean[spec.kept_channels[i]]);
    spec.stddev[i] = static_cast<float>(stddev[spec.kept_channels[i]]);
  }
  return spec;
}

Matrix NormalizeFeatures(const FeatureSpec& spec, const MatrixD& body_centred) {
  Matrix out(body_centred.rows(), spec.num_features());
  for (int t = 0; t < body_centred.rows(); ++t) {
    for (int i = 0; i < spec.num_features(); ++i) {
      out(t, i) = static_cast<float>(
          (body_centred(t, spec.kept_channels[i]) - spec.mean[i]) /
          spec.stddev[i]);
    }
  }
  return out;
}

void DenormalizeFeatures(const FeatureSpec& spec, const float* features,
                         double* body_centred) {
  std::copy(spec.fill_values.begin(), spec.fill_values.end(), body_centred);
  for (int i = 0; i < spec.num_features(); ++i) {
    body_centred[spec.kept_channels[i]] =
        static_cast<double>(features[i]) * spec.stddev[i] + spec.mean[i];
  }
}

MatrixD DenormalizeFeatures(const FeatureSpec& spec, const Matrix& features) {
  MatrixD out(features.rows(), spec.channel_count);
  for (int t = 0; t < features.rows(); ++t) {
    DenormalizeFeatures(spec, features.row(t).data(), out.row(t).data());
  }
  return out;
}

}  // namespace stylemotion
