#include "models/evaluation/motion_measures.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "models/evaluation/motion_metrics.h"
#include "models/motion/foot_contact.h"
#include "models/motion/preprocessing.h"

namespace stylemotion::evaluation {
namespace {

constexpr double kPi = 3.14159265358979323846;

int AxisIndex(mocap::DofKind kind) {
  switch (kind) {
    case mocap::DofKind::kRx:
      return 0;
    case mocap::DofKind::kRy:
      return 1;
    case mocap::DofKind::kRz:
      return 2;
    default:
      return -1;
  }
}

// Angles (radians) with R = R_k(angles[2]) R_j(angles[1]) R_i(angles[0]) for
// distinct axes i, j, k (Tait-Bryan, i applied first).
std::array<double, 3> DecomposeTaitBryan(const Mat3& R, int i, int j, int k) {
  const bool cyclic = (j == (i + 1) % 3) && (k == (j + 1) % 3);
  const double s = cyclic ? 1.0 : -1.0;
  const double sin_beta = std::clamp(-s * R(k, i), -1.0, 1.0);
  return {std::atan2(s * R(k, j), R(k, k)), std::asin(sin_beta),
          std::atan2(s * R(j, i), R(i, i))};
}

// Rotational dof axes of a bone, in ASF order.
std::vector<int> RotationAxes(const mocap::Bone& bone) {
  std::vector<int> axes;
  for (mocap::DofKind kind : bone.dofs) {
    const int axis = AxisIndex(kind);
    if (axis >= 0) axes.push_back(axis);
  }
  return axes;
}

std::vector<double> Unwrap(std::vector<double> x) {
  for (size_t t = 1; t < x.size(); ++t) {
    while (x[t] - x[t - 1] > kPi) x[t] -= 2 * kPi;
    while (x[t] - x[t - 1] < -kPi) x[t] += 2 * kPi;
  }
  return x;
}

}  // namespace

absl::Status CheckSkeleton(const mocap::Skeleton& skeleton) {
  std::vector<std::string> needed(FootPointBoneNames().begin(),
                                  FootPointBoneNames().end());
  for (const std::string& name : LegBoneNames()) needed.push_back(name);
  for (const std::string& name : needed) {
    if (skeleton.FindBone(name) < 1) {
      return absl::InvalidArgumentError(absl::StrCat(
          "skeleton '", skeleton.name, "' has no bone '", name, "'"));
    }
  }
  return absl::OkStatus();
}

std::vector<std::string> JointDofNames(const mocap::Skeleton& skeleton) {
  static const char* kAxisNames[] = {"rx", "ry", "rz"};
  std::vector<std::string> names;
  for (int b = 1; b < skeleton.num_bones(); ++b) {
    for (int axis : RotationAxes(skeleton.bones[b])) {
      names.push_back(
          absl::StrCat(skeleton.bones[b].name, ".", kAxisNames[axis]));
    }
  }
  return names;
}

MatrixD JointDofAngles(const mocap::Skeleton& skeleton, const MatrixD& poses) {
  std::vector<std::vector<int>> axes(skeleton.num_bones());
  int columns = 0;
  for (int b = 1; b < skeleton.num_bones(); ++b) {
    axes[b] = RotationAxes(skeleton.bones[b]);
    columns += static_cast<int>(axes[b].size());
  }
  MatrixD angles(poses.rows(), columns);
  for (int t = 0; t < poses.rows(); ++t) {
    int column = 0;
    for (int b = 1; b < skeleton.num_bones(); ++b) {
      const std::vector<int>& dof = axes[b];
      if (dof.empty()) continue;
      // Complete the order to three axes with the missing ones in the middle (a
      // 2-dof bone) or last (1 dof): their angles are then zero and the listed
      // angles cover the full circle, with no second Euler solution.
      std::vector<int> missing;
      for (int a = 0; a < 3; ++a) {
        if (std::find(dof.begin(), dof.end(), a) == dof.end())
          missing.push_back(a);
      }
      std::array<int, 3> order;
      std::array<int, 3> slot = {0, 1, 2};  // where dof d's angle comes out
      if (dof.size() == 3) {
        order = {dof[0], dof[1], dof[2]};
      } else if (dof.size() == 2) {
        order = {dof[0], missing[0], dof[1]};
        slot = {0, 2, 1};
      } else {
        order = {dof[0], missing[0], missing[1]};
      }
      const double* r = poses.row(t).data() + 3 + 3 * b;
      const Mat3 R = mocap::ExpMapToRotation(Vec3(r[0], r[1], r[2]));
      const std::array<double, 3> theta =
          DecomposeTaitBryan(R, order[0], order[1], order[2]);
      for (size_t d = 0; d < dof.size(); ++d) {
        angles(t, column++) = theta[slot[d]] * 180.0 / kPi;
      }
    }
  }
  return angles;
}

std::vector<std::array<Vec3, 6>> FootPoints(const mocap::Skeleton& skeleton,
                                            const MatrixD& poses) {
  std::array<int, 6> bones;
  for (int i = 0; i < 6; ++i)
    bones[i] = skeleton.FindBone(FootPointBoneNames()[i]);
  std::vector<std::array<Vec3, 6>> points(poses.rows());
  for (int t = 0; t < poses.rows(); ++t) {
    const std::vector<Vec3> joints =
        mocap::JointWorldPositions(skeleton, poses.row(t).data());
    for (int i = 0; i < 6; ++i) points[t][i] = joints[bones[i]];
  }
  return points;
}

MeasureSettings CalibrateMeasureSettings(
    const mocap::Skeleton& skeleton, const std::vector<MatrixD>& clips,
    const std::vector<std::vector<int>>& standing) {
  MeasureSettings settings;
  std::array<std::vector<double>, 6> heights;
  for (size_t c = 0; c < clips.size() && c < standing.size(); ++c) {
    if (standing[c].empty()) continue;
    MatrixD frames(standing[c].size(), clips[c].cols());
    for (size_t i = 0; i < standing[c].size(); ++i) {
      frames.row(i) = clips[c].row(standing[c][i]);
    }
    for (const std::array<Vec3, 6>& points : FootPoints(skeleton, frames)) {
      for (int i = 0; i < 6; ++i) heights[i].push_back(points[i].y());
    }
  }
  for (int i = 0; i < 6; ++i) {
    std::vector<double>& h = heights[i];
    if (h.empty()) continue;
    std::nth_element(h.begin(), h.begin() + h.size() / 2, h.end());
    settings.foot_rest_heights[i] = h[h.size() / 2];
  }
  Eigen::VectorXd lo, hi;
  for (const MatrixD& clip : clips) {
    const MatrixD angles = JointDofAngles(skeleton, clip);
    if (angles.rows() == 0) continue;
    const Eigen::VectorXd clip_lo = angles.colwise().minCoeff().transpose();
    const Eigen::VectorXd clip_hi = angles.colwise().maxCoeff().transpose();
    lo = lo.size() == 0 ? clip_lo : Eigen::VectorXd(lo.cwiseMin(clip_lo));
    hi = hi.size() == 0 ? clip_hi : Eigen::VectorXd(hi.cwiseMax(clip_hi));
  }
  int column = 0;
  for (int b = 1; b < skeleton.num_bones(); ++b) {
    bool moves = false;
    for (size_t d = 0; d < RotationAxes(skeleton.bones[b]).size();
         ++d, ++column) {
      if (lo.size() > column && hi[column] - lo[column] > 0.01) moves = true;
    }
    if (moves) settings.jerk_bones.push_back(b);
  }
  return settings;
}

double MeanSquaredJointJerk(const mocap::Skeleton& skeleton,
                            const MatrixD& poses, double fps,
                            const std::vector<int>& bones) {
  const int frames = static_cast<int>(poses.rows());
  if (frames < 4) return 0;
  std::vector<int> measured = bones;
  if (measured.empty()) {
    for (int b = 1; b < skeleton.num_bones(); ++b) {
      if (!RotationAxes(skeleton.bones[b]).empty()) measured.push_back(b);
    }
  }
  std::vector<double> per_bone;
  std::vector<Vec3> velocity(frames - 1);
  for (int b : measured) {
    const int c = 3 + 3 * b;
    Mat3 previous = mocap::ExpMapToRotation(
        Vec3(poses(0, c), poses(0, c + 1), poses(0, c + 2)));
    for (int t = 0; t + 1 < frames; ++t) {
      const Mat3 next = mocap::ExpMapToRotation(
          Vec3(poses(t + 1, c), poses(t + 1, c + 1), poses(t + 1, c + 2)));
      velocity[t] = mocap::RotationToExpMap(previous.transpose() * next) * fps;
      previous = next;
    }
    double sum = 0;
    for (int t = 0; t + 2 < frames - 1; ++t) {
      sum +=
          ((velocity[t + 2] - 2 * velocity[t + 1] + velocity[t]) * (fps * fps))
              .squaredNorm();
    }
    per_bone.push_back(sum / (3.0 * (frames - 3)));
  }
  if (per_bone.empty()) return 0;
  std::sort(per_bone.begin(), per_bone.end());
  const size_t n = per_bone.size();
  return n % 2 == 1 ? per_bone[n / 2]
                    : 0.5 * (per_bone[n / 2 - 1] + per_bone[n / 2]);
}

double FootSkating(const std::vector<std::array<Vec3, 6>>& foot_points,
                   double fps, const std::array<double, 6>& rest_heights) {
  double sum = 0;
  int count = 0;
  for (size_t t = 0; t + 1 < foot_points.size(); ++t) {
    for (int i = 0; i < 6; ++i) {
      const Vec3& p = foot_points[t][i];
      const Vec3& q = foot_points[t + 1][i];
      const double limit = rest_heights[i] + kSkateHeightMetres;
      if (p.y() < limit && q.y() < limit) {
        sum += std::hypot(q.x() - p.x(), q.z() - p.z()) * fps;
        ++count;
      }
    }
  }
  return count > 0 ? sum / count : 0;
}

double Percentile(std::vector<double> x, double q) {
  if (x.empty()) return 0;
  const size_t k = static_cast<size_t>(std::lround(q * (x.size() - 1)));
  std::nth_element(x.begin(), x.begin() + k, x.end());
  return x[k];
}

double Median(std::vector<double> x) {
  if (x.empty()) return 0;
  std::sort(x.begin(), x.end());
  const size_t n = x.size();
  return n % 2 == 1 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

double HeadingDrift(const MatrixD& poses, double fps) {
  const int frames = static_cast<int>(poses.rows());
  if (frames < 2) return 0;
  std::vector<double> heading(frames);
  for (int t = 0; t < frames; ++t) {
    heading[t] = RootHeading(
        mocap::ExpMapToRotation(Vec3(poses(t, 3), poses(t, 4), poses(t, 5))));
  }
  heading = Unwrap(std::move(heading));
  const int n =
      std::clamp(static_cast<int>(std::lround(kHeadingAverageSeconds * fps)), 1,
                 frames / 2);
  double first = 0, last = 0;
  for (int t = 0; t < n; ++t) {
    first += heading[t];
    last += heading[frames - n + t];
  }
  const double seconds = (frames - n) / fps;
  return std::abs(last - first) / n * 180.0 / kPi / seconds;
}

std::vector<std::vector<Vec3>> BodyFrameOffsets(const mocap::Skeleton& skeleton,
                                                const MatrixD& poses) {
  std::vector<std::vector<Vec3>> out(poses.rows());
  for (int t = 0; t < poses.rows(); ++t) {
    const double* row = poses.row(t).data();
    const Mat3 root = mocap::ExpMapToRotation(Vec3(row[3], row[4], row[5]));
    Vec3 hips = root.col(0);
    hips.y() = 0;
    hips = hips.norm() > 1e-9 ? Vec3(hips.normalized()) : Vec3::UnitX();
    const Vec3 forward = hips.cross(Vec3::UnitY());
    const std::vector<Vec3> joints = mocap::JointWorldPositions(skeleton, row);
    out[t].resize(joints.size());
    for (size_t b = 0; b < joints.size(); ++b) {
      const Vec3 offset = joints[b] - joints[0];
      out[t][b] = Vec3(offset.dot(hips), offset.y(), offset.dot(forward));
    }
  }
  return out;
}

NetSpeed NetWalkingSpeed(const MatrixD& poses, double fps) {
  NetSpeed out;
  const int frames = static_cast<int>(poses.rows());
  const int length =
      static_cast<int>(std::lround(kNetSpeedWindowSeconds * fps));
  const int hop =
      std::max(1, static_cast<int>(std::lround(kNetSpeedHopSeconds * fps)));
  const int second = std::max(1, static_cast<int>(std::lround(fps)));
  if (frames <= length || length < 2 * second) return out;
  std::vector<double> heading(frames), path(frames, 0.0);
  for (int t = 0; t < frames; ++t) {
    heading[t] = RootHeading(
        mocap::ExpMapToRotation(Vec3(poses(t, 3), poses(t, 4), poses(t, 5))));
    if (t > 0) {
      path[t] = path[t - 1] + std::hypot(poses(t, 0) - poses(t - 1, 0),
                                         poses(t, 2) - poses(t - 1, 2));
    }
  }
  heading = Unwrap(std::move(heading));
  const double seconds = length / fps;
  std::vector<double> speeds;
  for (int s = 0; s + length < frames; s += hop) {
    const int e = s + length;
    if ((path[e] - path[s]) / seconds < 0.2) continue;  // kMovingSpeed
    double first = 0, last = 0;
    for (int k = 0; k < second; ++k) {
      first += heading[s + k];
      last += heading[e - second + 1 + k];
    }
    const double turn = std::abs(last - first) / second * 180.0 / kPi;
    if (turn > kMaxNetSpeedTurnDegrees) continue;
    speeds.push_back(
        std::hypot(poses(e, 0) - poses(s, 0), poses(e, 2) - poses(s, 2)) /
        seconds);
  }
  out.windows = static_cast<int>(speeds.size());
  if (!speeds.empty()) {
    const size_t k = static_cast<size_t>(
        std::lround(kNetSpeedPercentile * (speeds.size() - 1)));
    std::nth_element(speeds.begin(), speeds.begin() + k, speeds.end());
    out.speed = speeds[k];
  }
  return out;
}

double Jitter(const mocap::Skeleton& skeleton, const MatrixD& poses,
              double fps) {
  const int frames = static_cast<int>(poses.rows());
  if (frames < 4) return 0;
  std::vector<std::vector<Vec3>> joints(frames);
  for (int t = 0; t < frames; ++t) {
    joints[t] = mocap::JointWorldPositions(skeleton, poses.row(t).data());
  }
  double sum = 0;
  int count = 0;
  for (int t = 0; t + 3 < frames; ++t) {
    for (size_t b = 0; b < joints[t].size(); ++b) {
      const Vec3 third = joints[t + 3][b] - 3 * joints[t + 2][b] +
                         3 * joints[t + 1][b] - joints[t][b];
      sum += third.norm();
      ++count;
    }
  }
  return sum / count * fps * fps * fps;
}

MotionMeasures MeasureMotion(const mocap::Skeleton& skeleton,
                             const MatrixD& poses, double fps,
                             const MeasureSettings& settings) {
  MotionMeasures m;
  m.frames = static_cast<int>(poses.rows());
  m.finite = poses.allFinite();
  if (!m.finite || m.frames < 2) return m;

  const std::vector<std::array<Vec3, 6>> feet = FootPoints(skeleton, poses);
  int touching = 0, above = 0, flight = 0, longest = 0;
  for (const std::array<Vec3, 6>& frame : feet) {
    double lowest = std::numeric_limits<double>::infinity();
    double lowest_above_rest = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 6; ++i) {
      lowest = std::min(lowest, frame[i].y());
      lowest_above_rest = std::min(
          lowest_above_rest, frame[i].y() - settings.foot_rest_heights[i]);
    }
    if (lowest_above_rest < kContactHeightMetres) {
      ++touching;
      flight = 0;
    } else {
      longest = std::max(longest, ++flight);
    }
    if (lowest > -kContactHeightMetres) ++above;
  }
  m.contact_fraction = static_cast<double>(touching) / m.frames;
  m.above_sinking_fraction = static_cast<double>(above) / m.frames;
  m.longest_flight_seconds = longest / fps;
  m.root_height_min = poses.col(1).minCoeff();
  m.root_height_max = poses.col(1).maxCoeff();
  m.foot_skating = FootSkating(feet, fps, settings.foot_rest_heights);

  const GaitPeriod gait =
      DominantGaitPeriod(GaitSignal(skeleton, poses), fps, kGaitMinLagSeconds,
                         std::min(kGaitMaxLagSeconds, 0.5 * m.frames / fps));
  m.gait_peak = gait.peak;
  m.gait_period = gait.seconds;

  double distance = 0;
  for (int t = 0; t + 1 < m.frames; ++t) {
    distance += std::hypot(poses(t + 1, 0) - poses(t, 0),
                           poses(t + 1, 2) - poses(t, 2));
  }
  m.mean_speed = distance / ((m.frames - 1) / fps);

  const int leg_frames =
      std::min(m.frames, static_cast<int>(std::lround(kLegStdSeconds * fps)));
  m.leg_std = LegJointStd(skeleton, poses.bottomRows(leg_frames));
  m.joint_jerk =
      MeanSquaredJointJerk(skeleton, poses, fps, settings.jerk_bones);
  m.heading_drift = HeadingDrift(poses, fps);
  m.net_speed = NetWalkingSpeed(poses, fps);
  m.jitter = Jitter(skeleton, poses, fps);
  return m;
}

}  // namespace stylemotion::evaluation
