#include "client/bvh_recorder.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "common/bvh_text.h"
#include "common/file_util.h"

namespace stylemotion::client {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

std::array<double, 3> ToArray(const v1::Vec3& v) {
  return {v.x(), v.y(), v.z()};
}

// BVH joint names end at the line end; keep them one token for other readers.
std::string SafeName(const std::string& name) {
  std::string safe = name;
  for (char& c : safe) {
    if (absl::ascii_isspace(static_cast<unsigned char>(c)) || c == '{' ||
        c == '}') {
      c = '_';
    }
  }
  return safe;
}

}  // namespace

std::array<double, 3> QuaternionToEulerZxyDegrees(double w, double x, double y,
                                                  double z) {
  const double r00 = 1 - 2 * (y * y + z * z);
  const double r01 = 2 * (x * y - w * z);
  const double r02 = 2 * (x * z + w * y);
  const double r10 = 2 * (x * y + w * z);
  const double r11 = 1 - 2 * (x * x + z * z);
  const double r12 = 2 * (y * z - w * x);
  const double r20 = 2 * (x * z - w * y);
  const double r21 = 2 * (y * z + w * x);
  const double r22 = 1 - 2 * (x * x + y * y);
  // R = Rz(a) Rx(b) Ry(c): R(2,1) = sin b and hypot(R(0,1), R(1,1)) = |cos b|.
  const double cos_b = std::hypot(r01, r11);
  const double b = std::atan2(r21, cos_b);
  // At gimbal lock only a + c is defined: pin c = 0.
  const double c = cos_b > 1e-12 ? std::atan2(-r20, r22) : 0.0;
  // Solve a from the first column of R * Ry(-c) * Rx(-b) = Rz(a), i.e.
  // R * (cos c, 0, sin c), so any error in c is absorbed by a.
  const double col0 = r00 * std::cos(c) + r02 * std::sin(c);
  const double col1 = r10 * std::cos(c) + r12 * std::sin(c);
  const double a = std::atan2(col1, col0);
  return {a * kRadToDeg, b * kRadToDeg, c * kRadToDeg};
}

absl::StatusOr<BvhRecorder> BvhRecorder::Create(const v1::Skeleton& skeleton,
                                                double fps) {
  if (!(fps > 0.0) || !std::isfinite(fps)) {
    return absl::InvalidArgumentError(
        absl::StrCat("BVH recorder: fps ", fps, " must be finite and > 0"));
  }
  if (skeleton.coordinates() != v1::COORDINATE_SYSTEM_NATIVE &&
      skeleton.coordinates() != v1::COORDINATE_SYSTEM_UNSPECIFIED) {
    return absl::InvalidArgumentError(
        "BVH recorder: the skeleton is in a left-handed coordinate system; "
        "record BVH files in native coordinates");
  }
  const int n = skeleton.joints_size();
  if (n == 0) {
    return absl::InvalidArgumentError(
        "BVH recorder: the skeleton has no joints");
  }
  if (skeleton.end_offsets_size() != 0 && skeleton.end_offsets_size() != n) {
    return absl::InvalidArgumentError(absl::StrCat(
        "BVH recorder: skeleton has ", skeleton.end_offsets_size(),
        " end_offsets for ", n, " joints; expected one per joint"));
  }
  BvhRecorder recorder;
  recorder.fps_ = fps;
  recorder.children_.resize(n);
  std::set<std::string> seen;
  for (int j = 0; j < n; ++j) {
    const v1::Joint& joint = skeleton.joints(j);
    if (joint.name().empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("BVH recorder: joint ", j, " has no name"));
    }
    const std::string name = SafeName(joint.name());
    if (!seen.insert(name).second) {
      return absl::InvalidArgumentError(
          absl::StrCat("BVH recorder: joint name '", name, "' appears twice"));
    }
    if (j == 0 && joint.parent() != -1) {
      return absl::InvalidArgumentError(
          absl::StrCat("BVH recorder: joint 0 ('", name,
                       "') must be the root (parent -1), "
                       "has parent ",
                       joint.parent()));
    }
    if (j > 0 && (joint.parent() < 0 || joint.parent() >= j)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "BVH recorder: joint ", j, " ('", name, "') has parent ",
          joint.parent(), "; parents must come before their children"));
    }
    recorder.names_.push_back(name);
    recorder.parents_.push_back(joint.parent());
    recorder.rest_offsets_.push_back(ToArray(joint.rest_offset()));
    recorder.end_offsets_.push_back(skeleton.end_offsets_size() == n
                                        ? ToArray(skeleton.end_offsets(j))
                                        : std::array<double, 3>{0, 0, 0});
    if (j > 0) recorder.children_[joint.parent()].push_back(j);
  }
  // Depth-first file order, children in skeleton order.
  std::vector<int> stack = {0};
  while (!stack.empty()) {
    const int j = stack.back();
    stack.pop_back();
    recorder.file_order_.push_back(j);
    const std::vector<int>& kids = recorder.children_[j];
    for (auto it = kids.rbegin(); it != kids.rend(); ++it) stack.push_back(*it);
  }
  return recorder;
}

absl::Status BvhRecorder::AddFrame(const v1::Frame& frame) {
  const int n = num_joints();
  if (frame.joint_rotations_size() != n) {
    return absl::InvalidArgumentError(
        absl::StrCat("BVH recorder: frame ", frame.index(), " has ",
                     frame.joint_rotations_size(),
                     " joint_rotations, the skeleton has ", n, " joints"));
  }
  std::vector<double> row;
  row.reserve(3 + 3 * n);
  row.push_back(frame.root_position().x() - rest_offsets_[0][0]);
  row.push_back(frame.root_position().y() - rest_offsets_[0][1]);
  row.push_back(frame.root_position().z() - rest_offsets_[0][2]);
  for (int j : file_order_) {
    const v1::Quat& q = frame.joint_rotations(j);
    const double norm = std::sqrt(q.w() * q.w() + q.x() * q.x() +
                                  q.y() * q.y() + q.z() * q.z());
    if (!(norm > 1e-9) || !std::isfinite(norm)) {
      return absl::InvalidArgumentError(
          absl::StrCat("BVH recorder: frame ", frame.index(), " joint '",
                       names_[j], "' has a zero or non-finite quaternion"));
    }
    const std::array<double, 3> zxy = QuaternionToEulerZxyDegrees(
        q.w() / norm, q.x() / norm, q.y() / norm, q.z() / norm);
    row.insert(row.end(), zxy.begin(), zxy.end());
  }
  rows_.push_back(std::move(row));
  return absl::OkStatus();
}

std::string BvhRecorder::Format() const {
  std::string out;
  out.reserve(4096 + rows_.size() * (3 + 3 * names_.size()) * 11);
  std::vector<BvhTextJoint> joints(names_.size());
  for (size_t j = 0; j < names_.size(); ++j) {
    joints[j] = {names_[j], rest_offsets_[j], children_[j], end_offsets_[j]};
  }
  AppendBvhHierarchy(joints, &out);
  AppendBvhMotionHeader(rows_.size(), fps_, &out);
  for (const std::vector<double>& row : rows_) {
    for (size_t i = 0; i < row.size(); ++i)
      AppendBvhNumber(&out, row[i], i == 0);
    out += '\n';
  }
  return out;
}

absl::Status BvhRecorder::Write(const std::string& path) const {
  return WriteFileAtomically(path, Format());
}

}  // namespace stylemotion::client
