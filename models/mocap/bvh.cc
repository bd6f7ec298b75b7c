#include "models/mocap/bvh.h"

#include <cassert>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/string_view.h"
#include "common/bvh_text.h"
#include "common/file_util.h"
#include "common/status_macros.h"
#include "models/mocap/text_util.h"

namespace stylemotion::mocap {
namespace {

// Offsets and channel values (centimetres or metres, degrees) beyond this are
// no capture (1e9 cm is 10,000 km of walking); near DBL_MAX, forward kinematics
// of a few would overflow to infinity.
constexpr double kMaxBvhValue = 1e9;

using internal::ParseFiniteDouble;
using internal::Tokenize;

constexpr double kRadToDeg = 180.0 / M_PI;
// Nesting limit: guards the recursive parser against hostile input.
constexpr int kMaxDepth = 256;

// R = Rz(z) * Rx(x) * Ry(y); returns (z, x, y) in degrees.
Vec3 EulerZxyDegrees(const Mat3& r) {
  // R(2,1) = sin x and hypot(R(0,1), R(1,1)) = |cos x|, so x is well
  // conditioned.
  const double cos_x = std::hypot(r(0, 1), r(1, 1));
  const double x = std::atan2(r(2, 1), cos_x);
  // Near gimbal lock (x = +-90) y is ill conditioned (R(2,0), R(2,2) ~ cos x),
  // and at it only z +- y is defined, so pin y = 0 there.
  const double y = cos_x > 1e-12 ? std::atan2(-r(2, 0), r(2, 2)) : 0.0;
  // Solve z from R * Ry(y)^T * Rx(x)^T = Rz(z) with the x, y actually chosen,
  // so any error in y is absorbed by z instead of showing up in the rebuilt
  // rotation.
  const Mat3 rz = r * Eigen::AngleAxisd(-y, Vec3::UnitY()).toRotationMatrix() *
                  Eigen::AngleAxisd(-x, Vec3::UnitX()).toRotationMatrix();
  const double z = std::atan2(rz(1, 0), rz(0, 0));
  return Vec3(z, x, y) * kRadToDeg;
}

// Parser.

struct BvhLine {
  int number;
  absl::string_view text;
};

absl::Status BvhError(int line, absl::string_view what) {
  return absl::InvalidArgumentError(
      absl::StrCat("BVH line ", line, ": ", what));
}

bool CanonicalChannel(absl::string_view token, std::string* name) {
  static const char* const kNames[] = {"Xposition", "Yposition", "Zposition",
                                       "Xrotation", "Yrotation", "Zrotation"};
  for (const char* n : kNames) {
    if (absl::EqualsIgnoreCase(token, n)) {
      *name = n;
      return true;
    }
  }
  return false;
}

class BvhParser {
 public:
  explicit BvhParser(absl::string_view text) {
    internal::LineReader reader(text);
    absl::string_view line;
    while (reader.Next(&line)) {
      if (!line.empty()) lines_.push_back({reader.line_number(), line});
    }
  }

  absl::StatusOr<BvhClip> Parse() {
    if (lines_.empty()) return absl::InvalidArgumentError("BVH is empty");
    absl::string_view token;
    if (!Next(&token) || token != "HIERARCHY") {
      return BvhError(line_number(),
                      absl::StrCat("expected HIERARCHY, got '", token, "'"));
    }
    if (!Next(&token) || token != "ROOT") {
      return BvhError(line_number(),
                      absl::StrCat("expected ROOT, got '", token, "'"));
    }
    RETURN_IF_ERROR(ParseJoint(/*parent=*/-1, /*depth=*/0));
    if (!Next(&token)) {
      return absl::DataLossError("BVH truncated: no MOTION section");
    }
    if (token == "ROOT") {
      return BvhError(line_number(), "more than one ROOT is not supported");
    }
    if (token != "MOTION") {
      return BvhError(line_number(),
                      absl::StrCat("expected MOTION, got '", token, "'"));
    }
    RETURN_IF_ERROR(ParseMotion());
    return std::move(clip_);
  }

 private:
  int line_number() const {
    if (li_ < lines_.size()) return lines_[li_].number;
    return lines_.empty() ? 0 : lines_.back().number;
  }

  // Next whitespace-separated token, crossing lines.
  bool Next(absl::string_view* token) {
    while (ti_ >= tokens_.size()) {
      if (started_) ++li_;
      started_ = true;
      if (li_ >= lines_.size()) {
        *token = absl::string_view();
        return false;
      }
      Tokenize(lines_[li_].text, &tokens_);
      ti_ = 0;
    }
    *token = tokens_[ti_++];
    return true;
  }

  // The tokens left on the current line, joined by spaces (joint names).
  std::string RestOfLine() {
    std::vector<absl::string_view> rest(tokens_.begin() + ti_, tokens_.end());
    ti_ = tokens_.size();
    // "ROOT Hips {" puts the brace on the name line; hand it back to the
    // caller.
    if (!rest.empty() && rest.back() == "{") {
      rest.pop_back();
      pending_brace_ = true;
    }
    return absl::StrJoin(rest, " ");
  }

  absl::Status Expect(absl::string_view want) {
    if (want == "{" && pending_brace_) {
      pending_brace_ = false;
      return absl::OkStatus();
    }
    absl::string_view token;
    if (!Next(&token)) {
      return absl::DataLossError(
          absl::StrCat("BVH truncated: expected '", want, "' at end of file"));
    }
    if (token != want) {
      return BvhError(line_number(),
                      absl::StrCat("expected '", want, "', got '", token, "'"));
    }
    return absl::OkStatus();
  }

  absl::Status ParseOffset(const std::string& joint, Vec3* offset) {
    for (int i = 0; i < 3; ++i) {
      absl::string_view token;
      if (!Next(&token)) return absl::DataLossError("BVH truncated in OFFSET");
      if (!ParseFiniteDouble(token, &(*offset)[i])) {
        return BvhError(line_number(),
                        absl::StrCat("joint '", joint, "': OFFSET value '",
                                     token, "' is not a finite number"));
      }
      if (std::fabs((*offset)[i]) > kMaxBvhValue) {
        return BvhError(line_number(),
                        absl::StrCat("joint '", joint, "': OFFSET value ",
                                     token, " must be within +-1e9"));
      }
    }
    return absl::OkStatus();
  }

  absl::Status ParseJoint(int parent, int depth) {
    if (depth > kMaxDepth) {
      return BvhError(line_number(), "hierarchy nested too deep");
    }
    const int name_line = line_number();
    BvhJoint joint;
    joint.name = RestOfLine();
    joint.parent = parent;
    if (joint.name.empty()) return BvhError(name_line, "joint has no name");
    RETURN_IF_ERROR(Expect("{"));
    const int index = static_cast<int>(clip_.joints.size());
    clip_.joints.push_back(joint);
    bool has_offset = false;
    bool has_channels = false;
    absl::string_view token;
    while (true) {
      if (!Next(&token)) {
        return absl::DataLossError(
            absl::StrCat("BVH truncated inside joint '", joint.name, "'"));
      }
      if (token == "}") break;
      if (token == "OFFSET") {
        if (has_offset) {
          return BvhError(line_number(), absl::StrCat("joint '", joint.name,
                                                      "' has two OFFSETs"));
        }
        has_offset = true;
        RETURN_IF_ERROR(ParseOffset(joint.name, &clip_.joints[index].offset));
      } else if (token == "CHANNELS") {
        if (has_channels) {
          return BvhError(
              line_number(),
              absl::StrCat("joint '", joint.name, "' has two CHANNELS lines"));
        }
        has_channels = true;
        RETURN_IF_ERROR(ParseChannels(index));
      } else if (token == "JOINT") {
        RETURN_IF_ERROR(ParseJoint(index, depth + 1));
      } else if (token == "End") {
        RETURN_IF_ERROR(ParseEndSite(index));
      } else {
        return BvhError(
            line_number(),
            absl::StrCat("joint '", joint.name, "': unexpected '", token, "'"));
      }
    }
    if (!has_offset) {
      return BvhError(name_line,
                      absl::StrCat("joint '", joint.name, "' has no OFFSET"));
    }
    return absl::OkStatus();
  }

  absl::Status ParseChannels(int index) {
    BvhJoint& joint = clip_.joints[index];
    absl::string_view token;
    if (!Next(&token)) return absl::DataLossError("BVH truncated in CHANNELS");
    int count = 0;
    if (!absl::SimpleAtoi(token, &count) || count < 0 || count > 6) {
      return BvhError(line_number(),
                      absl::StrCat("joint '", joint.name,
                                   "': bad channel count '", token, "'"));
    }
    for (int c = 0; c < count; ++c) {
      if (!Next(&token)) {
        return absl::DataLossError("BVH truncated in CHANNELS");
      }
      std::string name;
      if (!CanonicalChannel(token, &name)) {
        return BvhError(line_number(),
                        absl::StrCat("joint '", joint.name,
                                     "': unknown channel '", token, "'"));
      }
      for (const std::string& existing : joint.channels) {
        if (existing == name) {
          return BvhError(line_number(),
                          absl::StrCat("joint '", joint.name, "': channel ",
                                       name, " repeated"));
        }
      }
      joint.channels.push_back(std::move(name));
    }
    total_channels_ += count;
    return absl::OkStatus();
  }

  absl::Status ParseEndSite(int parent) {
    absl::string_view token;
    if (!Next(&token) || token != "Site") {
      return BvhError(
          line_number(),
          absl::StrCat("expected 'Site' after 'End', got '", token, "'"));
    }
    // Anything after "End Site" on its line (a name, or "{") is tolerated.
    RestOfLine();
    RETURN_IF_ERROR(Expect("{"));
    BvhJoint site;
    site.name = absl::StrCat(clip_.joints[parent].name, "_end");
    site.parent = parent;
    site.is_end_site = true;
    RETURN_IF_ERROR(Expect("OFFSET"));
    RETURN_IF_ERROR(ParseOffset(site.name, &site.offset));
    RETURN_IF_ERROR(Expect("}"));
    clip_.joints.push_back(std::move(site));
    return absl::OkStatus();
  }

  absl::Status ParseMotion() {
    if (total_channels_ == 0) {
      return BvhError(line_number(), "hierarchy has no channels");
    }
    absl::string_view token;
    if (!Next(&token) || token != "Frames:") {
      return BvhError(line_number(),
                      absl::StrCat("expected 'Frames:', got '", token, "'"));
    }
    long num_frames = 0;
    if (!Next(&token) || !absl::SimpleAtoi(token, &num_frames) ||
        num_frames < 0) {
      return BvhError(line_number(),
                      absl::StrCat("bad frame count '", token, "'"));
    }
    absl::string_view time_word;
    if (!Next(&token) || token != "Frame" || !Next(&time_word) ||
        time_word != "Time:") {
      return BvhError(line_number(), "expected 'Frame Time:'");
    }
    if (!Next(&token) || !ParseFiniteDouble(token, &clip_.frame_time) ||
        clip_.frame_time <= 0.0) {
      return BvhError(
          line_number(),
          absl::StrCat("Frame Time must be a positive number, got '", token,
                       "'"));
    }
    if (ti_ != tokens_.size()) {
      return BvhError(line_number(),
                      "unexpected text after the Frame Time value");
    }
    clip_.frames.resize(num_frames, total_channels_);
    long frame = 0;
    for (size_t li = li_ + 1; li < lines_.size(); ++li) {
      const BvhLine& line = lines_[li];
      if (frame >= num_frames) {
        return BvhError(
            line.number,
            absl::StrCat("more frame lines than Frames: ", num_frames));
      }
      Tokenize(line.text, &tokens_);
      if (static_cast<int>(tokens_.size()) != total_channels_) {
        const std::string what =
            absl::StrCat("frame ", frame, " has ", tokens_.size(),
                         " values, expected ", total_channels_);
        // A short last line is a file cut mid-frame.
        if (li + 1 == lines_.size() &&
            static_cast<int>(tokens_.size()) < total_channels_) {
          return absl::DataLossError(
              absl::StrCat("BVH truncated at line ", line.number, ": ", what));
        }
        return BvhError(line.number, what);
      }
      double* row = clip_.frames.row(frame).data();
      for (int c = 0; c < total_channels_; ++c) {
        if (!ParseFiniteDouble(tokens_[c], &row[c])) {
          return BvhError(line.number,
                          absl::StrCat("frame ", frame, " value ", c + 1, " '",
                                       tokens_[c], "' is not a finite number"));
        }
        if (std::fabs(row[c]) > kMaxBvhValue) {
          return BvhError(line.number, absl::StrCat("frame ", frame, " value ",
                                                    c + 1, " is ", tokens_[c],
                                                    "; must be within +-1e9"));
        }
      }
      ++frame;
    }
    if (frame < num_frames) {
      return absl::DataLossError(
          absl::StrCat("BVH truncated: Frames: ", num_frames, " declared, ",
                       frame, " present"));
    }
    return absl::OkStatus();
  }

  std::vector<BvhLine> lines_;
  size_t li_ = 0;
  bool started_ = false;
  std::vector<absl::string_view> tokens_;
  size_t ti_ = 0;
  bool pending_brace_ = false;
  int total_channels_ = 0;
  BvhClip clip_;
};

}  // namespace

absl::StatusOr<BvhClip> ParseBvh(std::string_view text) {
  return BvhParser(internal::ToAbsl(text)).Parse();
}

absl::StatusOr<BvhClip> ReadBvh(const std::string& path) {
  ASSIGN_OR_RETURN(const std::string text, internal::ReadTextFile(path));
  absl::StatusOr<BvhClip> clip = ParseBvh(text);
  if (!clip.ok()) return internal::WithPath(clip.status(), path);
  return clip;
}

std::string FormatBvh(const Skeleton& skeleton, const PoseMatrix& poses,
                      double fps, const BvhWriteOptions& options) {
  assert(poses.cols() == skeleton.pose_size());
  const int n = skeleton.num_bones();
  if (n == 0) return "";
  const double units = options.units_per_metre;
  std::vector<BvhTextJoint> joints(n);
  for (int b = 0; b < n; ++b) {
    const Bone& bone = skeleton.bones[b];
    joints[b].name = bone.name;
    // A joint sits at its bone's start, i.e. its parent's end.
    if (bone.parent >= 0) {
      const Vec3& start = skeleton.bones[bone.parent].bone_vector;
      joints[b].offset = {start[0] * units, start[1] * units, start[2] * units};
      joints[bone.parent].children.push_back(b);
    }
    joints[b].end_site = {bone.bone_vector[0] * units,
                          bone.bone_vector[1] * units,
                          bone.bone_vector[2] * units};
  }
  std::string out;
  out.reserve(4096 + poses.rows() * (6 + 3 * n) * 12);
  std::vector<int> joint_order;
  AppendBvhHierarchy(joints, &out, &joint_order);
  AppendBvhMotionHeader(poses.rows(), fps, &out);
  for (Eigen::Index f = 0; f < poses.rows(); ++f) {
    const double* row = poses.row(f).data();
    for (int i = 0; i < 3; ++i) {
      AppendBvhNumber(&out, row[i] * units, /*first=*/i == 0);
    }
    for (int b : joint_order) {
      const Vec3 zxy = EulerZxyDegrees(LocalRotation(skeleton, b, row));
      for (int i = 0; i < 3; ++i) AppendBvhNumber(&out, zxy[i]);
    }
    out += '\n';
  }
  return out;
}

absl::Status WriteBvh(const std::string& path, const Skeleton& skeleton,
                      const PoseMatrix& poses, double fps,
                      const BvhWriteOptions& options) {
  if (!(fps > 0.0) || !std::isfinite(fps)) {
    return absl::InvalidArgumentError(
        absl::StrCat("WriteBvh ", path, ": bad fps ", fps));
  }
  if (!(options.units_per_metre > 0.0) ||
      !std::isfinite(options.units_per_metre)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "WriteBvh ", path, ": bad units_per_metre ", options.units_per_metre));
  }
  if (skeleton.num_bones() == 0 || poses.cols() != skeleton.pose_size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("WriteBvh ", path, ": poses have ", poses.cols(),
                     " columns, skeleton pose_size is ", skeleton.pose_size()));
  }
  return WriteFileAtomically(path, FormatBvh(skeleton, poses, fps, options));
}

std::vector<Vec3> BvhJointWorldPositions(const BvhClip& clip, int frame) {
  if (frame < 0 || frame >= clip.frames.rows()) return {};
  const int n = static_cast<int>(clip.joints.size());
  std::vector<Vec3> positions(n);
  std::vector<Mat3> world(n);
  const double* row = clip.frames.row(frame).data();
  int column = 0;
  for (int j = 0; j < n; ++j) {
    const BvhJoint& joint = clip.joints[j];
    Vec3 translation = joint.offset;
    Mat3 rotation = Mat3::Identity();
    for (const std::string& channel : joint.channels) {
      if (column >= clip.frames.cols()) return {};
      const double v = row[column++];
      // Channel names are canonical ("Xposition", "Zrotation") after ParseBvh.
      const int axis = absl::ascii_toupper(channel[0]) - 'X';
      if (axis < 0 || axis > 2) continue;
      if (absl::ascii_tolower(channel[1]) == 'p') {
        translation[axis] += v;
      } else {
        // Listed order, intrinsic: each rotation applies in the frame of the
        // previous.
        static constexpr DofKind kAxes[] = {DofKind::kRx, DofKind::kRy,
                                            DofKind::kRz};
        rotation = rotation * AxisRotation(kAxes[axis], v);
      }
    }
    if (joint.parent < 0) {
      positions[j] = translation;
      world[j] = rotation;
    } else {
      positions[j] =
          positions[joint.parent] + world[joint.parent] * translation;
      world[j] = world[joint.parent] * rotation;
    }
  }
  return positions;
}

}  // namespace stylemotion::mocap
