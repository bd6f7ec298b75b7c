#include "models/evaluation/motion_metrics.h"

#include <cmath>

namespace stylemotion {

std::vector<double> GaitSignal(const mocap::Skeleton& skeleton,
                               const MatrixD& poses) {
  const int left = skeleton.FindBone("lfoot"),
            right = skeleton.FindBone("rfoot");
  std::vector<double> signal(poses.rows(), 0.0);
  if (left < 0 || right < 0) return signal;
  for (int t = 0; t < poses.rows(); ++t) {
    const Mat3 root =
        mocap::ExpMapToRotation(Vec3(poses(t, 3), poses(t, 4), poses(t, 5)));
    Vec3 hips = root.col(0);
    hips.y() = 0;
    const Vec3 forward = hips.normalized().cross(Vec3::UnitY());
    const std::vector<Vec3> joints =
        mocap::JointWorldPositions(skeleton, poses.row(t).data());
    signal[t] = (joints[left] - joints[right]).dot(forward);
  }
  return signal;
}

GaitPeriod DominantGaitPeriod(const std::vector<double>& signal, double fps,
                              double min_seconds, double max_seconds) {
  const int n = static_cast<int>(signal.size());
  double mean = 0;
  for (double x : signal) mean += x;
  mean /= std::max(1, n);
  double energy = 0;
  for (double x : signal) energy += (x - mean) * (x - mean);
  GaitPeriod best;
  if (energy <= 0) return best;
  const int lo = std::max(1, static_cast<int>(std::floor(min_seconds * fps)));
  const int hi =
      std::min(n - 2, static_cast<int>(std::ceil(max_seconds * fps)));
  // Biased normalisation (divide by the whole signal's energy): a peak at k
  // periods is damped by (1 - lag / length), so the fundamental wins over its
  // multiples.
  auto autocorrelation = [&](int lag) {
    double sum = 0;
    for (int t = 0; t + lag < n; ++t)
      sum += (signal[t] - mean) * (signal[t + lag] - mean);
    return sum / energy;
  };
  best.peak = -2;
  for (int lag = lo; lag <= hi; ++lag) {
    const double r = autocorrelation(lag);
    if (r > autocorrelation(lag - 1) && r >= autocorrelation(lag + 1) &&
        r > best.peak) {
      best.peak = r;
      best.seconds = lag / fps;
    }
  }
  if (best.seconds == 0) best.peak = 0;
  return best;
}

const std::vector<std::string>& LegBoneNames() {
  static const std::vector<std::string> names = {"lfemur", "ltibia", "lfoot",
                                                 "rfemur", "rtibia", "rfoot"};
  return names;
}

double LegJointStd(const mocap::Skeleton& skeleton, const MatrixD& poses) {
  double total = 0;
  int channels = 0;
  for (const std::string& name : LegBoneNames()) {
    const int bone = skeleton.FindBone(name);
    if (bone < 1) continue;
    for (int c = 3 + 3 * bone; c < 6 + 3 * bone; ++c) {
      const double mean = poses.col(c).mean();
      const double var = (poses.col(c).array() - mean).square().mean();
      if (var < 1e-12)
        continue;  // exp-map components a 1-dof joint never moves
      total += std::sqrt(var);
      ++channels;
    }
  }
  return channels > 0 ? total / channels : 0;
}

}  // namespace stylemotion
