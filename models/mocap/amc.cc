#include "models/mocap/amc.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/string_view.h"
#include "common/status_macros.h"
#include "models/mocap/text_util.h"

namespace stylemotion::mocap {
namespace {

using internal::ParseFiniteDouble;
using internal::Tokenize;

// First column of each bone's dofs in an AMC row; the last entry is the total.
std::vector<int> ChannelOffsets(const Skeleton& skeleton) {
  std::vector<int> offsets(skeleton.num_bones() + 1, 0);
  for (int b = 0; b < skeleton.num_bones(); ++b) {
    offsets[b + 1] =
        offsets[b] + static_cast<int>(skeleton.bones[b].dofs.size());
  }
  return offsets;
}

bool IsFrameNumber(absl::string_view token) {
  if (token.empty()) return false;
  for (char c : token) {
    if (!absl::ascii_isdigit(c)) return false;
  }
  return true;
}

std::string Where(int line, long frame) {
  return absl::StrCat("AMC line ", line, " (frame ", frame, "): ");
}

// "bone 'x'" / "3 bones: 'x', 'y', 'z'" for the dof bones a frame lacks, or
// "" when it is complete.
std::string MissingBones(const Skeleton& skeleton,
                         const std::vector<char>& seen) {
  std::vector<std::string> names;
  for (int b = 0; b < skeleton.num_bones(); ++b) {
    if (!seen[b] && !skeleton.bones[b].dofs.empty()) {
      names.push_back(absl::StrCat("'", skeleton.bones[b].name, "'"));
    }
  }
  if (names.empty()) return std::string();
  if (names.size() == 1) return absl::StrCat("bone ", names[0]);
  return absl::StrCat(names.size(), " bones: ", absl::StrJoin(names, ", "));
}

// One "bone v1 v2 ..." line of a frame into its channels of `row`; errors
// start with `where`.
absl::Status ParseBoneLine(
    const std::vector<absl::string_view>& tokens, const std::string& where,
    const Skeleton& skeleton,
    const std::unordered_map<std::string_view, int>& bone_index,
    const std::vector<int>& offsets, std::vector<char>* seen, double* row) {
  const auto it =
      bone_index.find(std::string_view(tokens[0].data(), tokens[0].size()));
  if (it == bone_index.end()) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, "unknown bone '", tokens[0], "'"));
  }
  const int bone = it->second;
  if ((*seen)[bone]) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, "bone '", tokens[0], "' appears twice"));
  }
  (*seen)[bone] = 1;
  const size_t expected = skeleton.bones[bone].dofs.size();
  if (tokens.size() - 1 != expected) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, "bone '", tokens[0], "' has ", tokens.size() - 1,
                     " values, expected ", expected));
  }
  double* out = row + offsets[bone];
  for (size_t v = 0; v < expected; ++v) {
    auto bad_value = [&](absl::string_view what) {
      return absl::InvalidArgumentError(absl::StrCat(
          where, "bone '", tokens[0], "' value ", v + 1, " ", what));
    };
    if (!ParseFiniteDouble(tokens[v + 1], &out[v])) {
      return bad_value(
          absl::StrCat("'", tokens[v + 1], "' is not a finite number"));
    }
    // Degrees or ASF length units; beyond this no capture is meant, and
    // sums over frames (moving averages) would lose all precision.
    if (std::fabs(out[v]) > 1e6) {
      return bad_value(absl::StrCat("is ", out[v], "; must be within +-1e6"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<AmcMotion> ParseAmc(std::string_view text,
                                   const Skeleton& skeleton) {
  const int num_bones = skeleton.num_bones();
  if (num_bones == 0) {
    return absl::InvalidArgumentError("skeleton has no bones");
  }
  const std::vector<int> offsets = ChannelOffsets(skeleton);
  const int num_channels = offsets.back();
  std::unordered_map<std::string_view, int> bone_index;
  for (int b = 0; b < num_bones; ++b) {
    bone_index.emplace(skeleton.bones[b].name, b);
  }

  std::vector<double> data;
  // CMU files hold ~800 bytes of text per frame; only a guess to avoid
  // regrowth.
  data.reserve((text.size() / 800 + 1) * num_channels);
  std::vector<char> seen(num_bones, 0);
  long frame_count = 0;
  long frame_number = 0;
  int frame_line = 0;
  auto missing_bones = [&]() { return MissingBones(skeleton, seen); };

  internal::LineReader reader(internal::ToAbsl(text));
  absl::string_view line;
  std::vector<absl::string_view> tokens;
  while (reader.Next(&line)) {
    if (line.empty()) continue;
    const int line_number = reader.line_number();
    if (line[0] == ':') {
      if (frame_count > 0) {
        return absl::InvalidArgumentError(
            absl::StrCat(Where(line_number, frame_number), "header '", line,
                         "' after the frames"));
      }
      const std::string keyword = absl::AsciiStrToUpper(line);
      if (keyword == ":FULLY-SPECIFIED" || keyword == ":DEGREES") continue;
      if (keyword == ":RADIANS") {
        return absl::InvalidArgumentError(absl::StrCat(
            "AMC line ", line_number, ": :RADIANS is not supported"));
      }
      return absl::InvalidArgumentError(absl::StrCat(
          "AMC line ", line_number, ": unknown header '", line, "'"));
    }
    Tokenize(line, &tokens);
    if (tokens.size() == 1 && IsFrameNumber(tokens[0])) {
      long number = 0;
      if (!absl::SimpleAtoi(tokens[0], &number)) {
        return absl::InvalidArgumentError(absl::StrCat(
            "AMC line ", line_number, ": bad frame number '", tokens[0], "'"));
      }
      if (frame_count > 0) {
        const std::string missing = missing_bones();
        if (!missing.empty()) {
          return absl::InvalidArgumentError(
              absl::StrCat("AMC frame ", frame_number, " (line ", frame_line,
                           ") is missing ", missing));
        }
        if (number != frame_number + 1) {
          return absl::InvalidArgumentError(absl::StrCat(
              "AMC line ", line_number, ": frame ", number, " follows frame ",
              frame_number, " (frames must be consecutive)"));
        }
      }
      frame_number = number;
      frame_line = line_number;
      ++frame_count;
      data.resize(frame_count * num_channels, 0.0);
      std::fill(seen.begin(), seen.end(), 0);
      continue;
    }
    if (frame_count == 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("AMC line ", line_number, ": '", tokens[0],
                       "' before the first frame number"));
    }
    double* row = data.data() + (frame_count - 1) * num_channels;
    RETURN_IF_ERROR(ParseBoneLine(tokens, Where(line_number, frame_number),
                                  skeleton, bone_index, offsets, &seen, row));
  }
  if (frame_count == 0) {
    return absl::InvalidArgumentError(
        "AMC has no frames (empty or header only)");
  }
  const std::string missing = missing_bones();
  if (!missing.empty()) {
    return absl::DataLossError(absl::StrCat("AMC truncated: last frame ",
                                            frame_number, " (line ", frame_line,
                                            ") is missing ", missing));
  }
  AmcMotion motion;
  motion.values =
      Eigen::Map<const MatrixD>(data.data(), frame_count, num_channels);
  return motion;
}

absl::StatusOr<AmcMotion> ReadAmc(const std::string& path,
                                  const Skeleton& skeleton) {
  ASSIGN_OR_RETURN(const std::string text, internal::ReadTextFile(path));
  absl::StatusOr<AmcMotion> motion = ParseAmc(text, skeleton);
  if (!motion.ok()) return internal::WithPath(motion.status(), path);
  return motion;
}

PoseMatrix AmcToPoses(const Skeleton& skeleton, const AmcMotion& motion) {
  const int num_bones = skeleton.num_bones();
  const std::vector<int> offsets = ChannelOffsets(skeleton);
  // `motion` must come from ParseAmc with this skeleton.
  assert(motion.values.cols() == offsets.back());
  PoseMatrix poses =
      PoseMatrix::Zero(motion.values.rows(), skeleton.pose_size());
  if (num_bones == 0) return poses;
  const Bone& root = skeleton.bones[0];
  const Mat3& root_axis = root.axis;
  for (Eigen::Index f = 0; f < motion.values.rows(); ++f) {
    const double* values = motion.values.row(f).data();
    double* row = poses.row(f).data();
    for (int b = 0; b < num_bones; ++b) {
      const Bone& bone = skeleton.bones[b];
      Mat3 r_dof = Mat3::Identity();
      for (size_t d = 0; d < bone.dofs.size(); ++d) {
        const double v = values[offsets[b] + d];
        const DofKind kind = bone.dofs[d];
        if (kind == DofKind::kTx || kind == DofKind::kTy ||
            kind == DofKind::kTz) {
          // Only the root carries translations (ParseAsf rejects them on
          // bones).
          if (b == 0) {
            row[static_cast<int>(kind) - static_cast<int>(DofKind::kTx)] = v;
          }
        } else {
          // First listed is applied first: left-multiply.
          r_dof = AxisRotation(kind, v) * r_dof;
        }
      }
      if (b == 0) {
        const Vec3 position =
            Vec3(row[0], row[1], row[2]) * skeleton.length_to_metres +
            skeleton.root_position;
        row[0] = position.x();
        row[1] = position.y();
        row[2] = position.z();
        const Vec3 r =
            RotationToExpMap(root_axis * r_dof * root_axis.transpose());
        row[3] = r.x();
        row[4] = r.y();
        row[5] = r.z();
      } else {
        const Vec3 r = RotationToExpMap(r_dof);
        row[3 + 3 * b] = r.x();
        row[4 + 3 * b] = r.y();
        row[5 + 3 * b] = r.z();
      }
    }
  }
  return poses;
}

}  // namespace stylemotion::mocap
