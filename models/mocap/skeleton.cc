#include "models/mocap/skeleton.h"

#include <array>
#include <cmath>
#include <set>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/string_view.h"
#include "common/status_macros.h"
#include "models/mocap/text_util.h"

namespace stylemotion::mocap {
namespace {

using internal::ParseFiniteDouble;
using internal::Tokenize;

constexpr double kDegToRad = M_PI / 180.0;
constexpr double kInchesToMetres = 0.0254;

absl::Status AsfError(int line, absl::string_view what) {
  return absl::InvalidArgumentError(
      absl::StrCat("ASF line ", line, ": ", what));
}

bool ParseDofName(absl::string_view token, DofKind* kind) {
  static constexpr struct {
    const char* name;
    DofKind kind;
  } kDofs[] = {{"tx", DofKind::kTx}, {"ty", DofKind::kTy},
               {"tz", DofKind::kTz}, {"rx", DofKind::kRx},
               {"ry", DofKind::kRy}, {"rz", DofKind::kRz}};
  for (const auto& dof : kDofs) {
    if (absl::EqualsIgnoreCase(token, dof.name)) {
      *kind = dof.kind;
      return true;
    }
  }
  return false;
}

bool IsRotation(DofKind kind) {
  return kind == DofKind::kRx || kind == DofKind::kRy || kind == DofKind::kRz;
}

// `angles[i]` is about the axis named by order[i]; order[0] is applied first,
// so "XYZ" gives Rz(c) * Ry(b) * Rx(a).
absl::StatusOr<Mat3> AxisFromAngles(const double angles[3],
                                    absl::string_view order, int line) {
  const std::string upper = absl::AsciiStrToUpper(order);
  if (upper.size() != 3 || upper.find('X') == std::string::npos ||
      upper.find('Y') == std::string::npos ||
      upper.find('Z') == std::string::npos) {
    return AsfError(line, absl::StrCat("axis order '", order,
                                       "' is not a permutation of XYZ"));
  }
  Mat3 c = Mat3::Identity();
  for (int i = 0; i < 3; ++i) {
    const DofKind kind = upper[i] == 'X'   ? DofKind::kRx
                         : upper[i] == 'Y' ? DofKind::kRy
                                           : DofKind::kRz;
    c = AxisRotation(kind, angles[i]) * c;
  }
  return c;
}

// Parses tokens[first..first+count) as finite numbers into out[].
absl::Status ParseNumbers(const std::vector<absl::string_view>& tokens,
                          size_t first, size_t count, int line,
                          absl::string_view field, double* out) {
  if (tokens.size() < first + count) {
    return AsfError(
        line, absl::StrCat("'", field, "' needs ", count, " numbers, got ",
                           tokens.size() - first));
  }
  for (size_t i = 0; i < count; ++i) {
    if (!ParseFiniteDouble(tokens[first + i], &out[i])) {
      return AsfError(line, absl::StrCat("bad number '", tokens[first + i],
                                         "' in '", field, "'"));
    }
  }
  return absl::OkStatus();
}

// Parses every "(lo hi)" pair on one line. The Acclaim format allows "inf" for
// an unbounded side, so +-inf is accepted here (NaN is not).
absl::Status ParseLimitPairs(absl::string_view text, int line,
                             std::vector<std::array<double, 2>>* limits) {
  size_t pos = 0;
  while (true) {
    while (pos < text.size() && absl::ascii_isspace(text[pos])) ++pos;
    if (pos == text.size()) return absl::OkStatus();
    if (text[pos] != '(') {
      return AsfError(line, absl::StrCat("expected '(' in limits, got '",
                                         text.substr(pos), "'"));
    }
    const size_t close = text.find(')', pos);
    if (close == absl::string_view::npos) {
      return AsfError(line, absl::StrCat("missing ')' in limits '", text, "'"));
    }
    std::vector<absl::string_view> values =
        absl::StrSplit(text.substr(pos + 1, close - pos - 1),
                       absl::ByAnyChar(" \t"), absl::SkipEmpty());
    if (values.size() != 2) {
      return AsfError(
          line, absl::StrCat("limits pair '", text.substr(pos, close - pos + 1),
                             "' must hold 2 numbers"));
    }
    std::array<double, 2> pair;
    for (int i = 0; i < 2; ++i) {
      if (!absl::SimpleAtod(values[i], &pair[i]) || std::isnan(pair[i])) {
        return AsfError(line,
                        absl::StrCat("bad number '", values[i], "' in limits"));
      }
    }
    if (pair[0] > pair[1]) {
      return AsfError(line, absl::StrCat("limits (", values[0], " ", values[1],
                                         ") have min > max"));
    }
    limits->push_back(pair);
    pos = close + 1;
  }
}

struct RawBone {
  Bone bone;
  int line = 0;  // of its `begin`
  Vec3 direction = Vec3::Zero();
  double length = 0.0;
  bool has_direction = false;
  bool has_length = false;
  bool has_axis = false;
};

struct HierarchyLine {
  int line = 0;
  std::vector<absl::string_view> names;  // parent, then children
};

struct AsfLine {
  int number;
  absl::string_view text;
};

class AsfParser {
 public:
  explicit AsfParser(absl::string_view text) {
    internal::LineReader reader(text);
    absl::string_view line;
    while (reader.Next(&line)) {
      if (!line.empty()) lines_.push_back({reader.line_number(), line});
    }
  }

  absl::StatusOr<Skeleton> Parse() {
    if (lines_.empty()) {
      return absl::InvalidArgumentError("ASF is empty (no non-comment lines)");
    }
    while (i_ < lines_.size()) {
      const AsfLine& line = lines_[i_];
      if (line.text[0] != ':') {
        return AsfError(
            line.number,
            absl::StrCat("expected a ':section', got '", line.text, "'"));
      }
      Tokenize(line.text, &tokens_);
      const std::string section(tokens_[0]);
      if (!seen_sections_.insert(section).second) {
        return AsfError(line.number,
                        absl::StrCat("section ", section, " appears twice"));
      }
      ++i_;
      if (section == ":version") {
        if (tokens_.size() < 2) {
          return AsfError(line.number, ":version has no value");
        }
      } else if (section == ":name") {
        skeleton_.name = absl::StrJoin(tokens_.begin() + 1, tokens_.end(), " ");
      } else if (section == ":units") {
        RETURN_IF_ERROR(ParseUnits(line));
      } else if (section == ":documentation") {
        while (i_ < lines_.size() && lines_[i_].text[0] != ':') ++i_;
      } else if (section == ":root") {
        RETURN_IF_ERROR(ParseRoot(line));
      } else if (section == ":bonedata") {
        RETURN_IF_ERROR(ParseBonedata());
      } else if (section == ":hierarchy") {
        RETURN_IF_ERROR(ParseHierarchy(line.number));
      } else {
        return AsfError(line.number,
                        absl::StrCat("unknown section '", section, "'"));
      }
    }
    for (const char* required : {":root", ":bonedata", ":hierarchy"}) {
      if (seen_sections_.count(required) == 0) {
        return absl::InvalidArgumentError(
            absl::StrCat("ASF has no ", required, " section"));
      }
    }
    return Assemble();
  }

 private:
  // Lines of the current section: up to the next ':section'.
  bool NextSectionLine(AsfLine* line) {
    if (i_ >= lines_.size() || lines_[i_].text[0] == ':') return false;
    *line = lines_[i_++];
    return true;
  }

  absl::Status ParseUnits(const AsfLine& header) {
    // Key/value pairs may share the :units line or follow on their own lines.
    std::vector<std::pair<int, absl::string_view>> words;
    for (size_t t = 1; t < tokens_.size(); ++t) {
      words.push_back({header.number, tokens_[t]});
    }
    AsfLine line;
    while (NextSectionLine(&line)) {
      Tokenize(line.text, &tokens_);
      for (absl::string_view t : tokens_) words.push_back({line.number, t});
    }
    if (words.size() % 2 != 0) {
      return AsfError(
          words.back().first,
          absl::StrCat(":units key '", words.back().second, "' has no value"));
    }
    for (size_t w = 0; w < words.size(); w += 2) {
      const int number = words[w].first;
      const absl::string_view key = words[w].second;
      const absl::string_view value = words[w + 1].second;
      if (key == "mass") {
        double mass;
        if (!ParseFiniteDouble(value, &mass)) {
          return AsfError(number,
                          absl::StrCat("bad number '", value, "' in 'mass'"));
        }
      } else if (key == "length") {
        double length;
        if (!ParseFiniteDouble(value, &length) || !(length >= 1e-6) ||
            length > 1e6) {
          return AsfError(number,
                          absl::StrCat("'length' must be a number in [1e-6, "
                                       "1e6], got '",
                                       value, "'"));
        }
        // CMU's conversion: ASF units are inches / length.
        skeleton_.length_to_metres = kInchesToMetres / length;
      } else if (key == "angle") {
        if (absl::AsciiStrToLower(value) != "deg") {
          return AsfError(
              number,
              absl::StrCat("'angle ", value, "' is not supported (only deg)"));
        }
      } else {
        return AsfError(number, absl::StrCat("unknown :units key '", key, "'"));
      }
    }
    return absl::OkStatus();
  }

  absl::Status ParseRoot(const AsfLine& header) {
    if (tokens_.size() > 1) {
      return AsfError(header.number, ":root takes no values on its own line");
    }
    Bone root;
    root.name = "root";
    double orientation[3] = {0, 0, 0};
    double position[3] = {0, 0, 0};
    std::string axis_order = "XYZ";
    int axis_line = header.number;
    bool has_order = false;
    AsfLine line;
    while (NextSectionLine(&line)) {
      Tokenize(line.text, &tokens_);
      const absl::string_view key = tokens_[0];
      if (key == "order") {
        has_order = true;
        bool seen[6] = {false, false, false, false, false, false};
        for (size_t t = 1; t < tokens_.size(); ++t) {
          DofKind kind;
          if (!ParseDofName(tokens_[t], &kind)) {
            return AsfError(line.number, absl::StrCat("unknown root channel '",
                                                      tokens_[t], "'"));
          }
          if (seen[static_cast<int>(kind)]) {
            return AsfError(
                line.number,
                absl::StrCat("root channel '", tokens_[t], "' repeated"));
          }
          seen[static_cast<int>(kind)] = true;
          root.dofs.push_back(kind);
        }
        if (root.dofs.size() != 6) {
          return AsfError(
              line.number,
              absl::StrCat("root 'order' must list TX TY TZ RX RY RZ, got ",
                           root.dofs.size(), " channels"));
        }
      } else if (key == "axis") {
        if (tokens_.size() != 2) {
          return AsfError(line.number,
                          "root 'axis' needs one order such as XYZ");
        }
        axis_order = std::string(tokens_[1]);
        axis_line = line.number;
      } else if (key == "position") {
        RETURN_IF_ERROR(
            ParseNumbers(tokens_, 1, 3, line.number, "position", position));
        if (tokens_.size() != 4) {
          return AsfError(line.number, "'position' needs 3 numbers");
        }
      } else if (key == "orientation") {
        RETURN_IF_ERROR(ParseNumbers(tokens_, 1, 3, line.number, "orientation",
                                     orientation));
        if (tokens_.size() != 4) {
          return AsfError(line.number, "'orientation' needs 3 numbers");
        }
      } else {
        return AsfError(line.number,
                        absl::StrCat("unknown :root key '", key, "'"));
      }
    }
    if (!has_order) return AsfError(header.number, ":root has no 'order'");
    ASSIGN_OR_RETURN(root.axis,
                     AxisFromAngles(orientation, axis_order, axis_line));
    root_position_raw_ = Vec3(position[0], position[1], position[2]);
    skeleton_.root_orientation_deg =
        Vec3(orientation[0], orientation[1], orientation[2]);
    raw_bones_.insert(raw_bones_.begin(), RawBone{});
    raw_bones_[0].bone = std::move(root);
    raw_bones_[0].line = header.number;
    has_root_ = true;
    return absl::OkStatus();
  }

  absl::Status ParseBonedata() {
    AsfLine line;
    while (NextSectionLine(&line)) {
      if (line.text != "begin") {
        return AsfError(line.number,
                        absl::StrCat("expected 'begin' in :bonedata, got '",
                                     line.text, "'"));
      }
      RETURN_IF_ERROR(ParseBone(line.number));
    }
    return absl::OkStatus();
  }

  absl::Status ParseBone(int begin_line) {
    RawBone raw;
    raw.line = begin_line;
    bool has_limits = false;
    bool in_limits = false;  // continuation "(lo hi)" lines follow `limits`
    AsfLine line;
    while (true) {
      if (!NextSectionLine(&line)) {
        return AsfError(begin_line, "bone block has no 'end'");
      }
      if (line.text == "end") break;
      if (in_limits && line.text[0] == '(') {
        RETURN_IF_ERROR(
            ParseLimitPairs(line.text, line.number, &raw.bone.limits));
        continue;
      }
      in_limits = false;
      Tokenize(line.text, &tokens_);
      const absl::string_view key = tokens_[0];
      const std::string where =
          raw.bone.name.empty() ? std::string()
                                : absl::StrCat("bone '", raw.bone.name, "': ");
      if (key == "id") {
        // Ids are not used: bones are referred to by name.
      } else if (key == "name") {
        if (tokens_.size() != 2) {
          return AsfError(line.number, "'name' needs one value");
        }
        raw.bone.name = std::string(tokens_[1]);
      } else if (key == "direction") {
        double d[3];
        RETURN_IF_ERROR(ParseNumbers(tokens_, 1, 3, line.number,
                                     absl::StrCat(where, "direction"), d));
        if (tokens_.size() != 4) {
          return AsfError(line.number,
                          absl::StrCat(where, "'direction' needs 3 numbers"));
        }
        raw.direction = Vec3(d[0], d[1], d[2]);
        raw.has_direction = true;
      } else if (key == "length") {
        if (tokens_.size() != 2) {
          return AsfError(line.number,
                          absl::StrCat(where, "'length' needs one number"));
        }
        RETURN_IF_ERROR(ParseNumbers(tokens_, 1, 1, line.number,
                                     absl::StrCat(where, "length"),
                                     &raw.length));
        if (raw.length < 0) {
          return AsfError(line.number, absl::StrCat(where, "negative length"));
        }
        raw.has_length = true;
      } else if (key == "axis") {
        double a[3];
        RETURN_IF_ERROR(ParseNumbers(tokens_, 1, 3, line.number,
                                     absl::StrCat(where, "axis"), a));
        if (tokens_.size() != 5) {
          return AsfError(
              line.number,
              absl::StrCat(where, "'axis' needs 3 numbers and an order"));
        }
        ASSIGN_OR_RETURN(raw.bone.axis,
                         AxisFromAngles(a, tokens_[4], line.number));
        raw.has_axis = true;
      } else if (key == "dof") {
        for (size_t t = 1; t < tokens_.size(); ++t) {
          DofKind kind;
          if (!ParseDofName(tokens_[t], &kind)) {
            return AsfError(
                line.number,
                absl::StrCat(where, "unsupported dof '", tokens_[t], "'"));
          }
          // R_dof is a pure rotation; bone translation/stretch dofs are not
          // modelled.
          if (!IsRotation(kind)) {
            return AsfError(line.number,
                            absl::StrCat(where, "translation dof '", tokens_[t],
                                         "' on a bone is not supported"));
          }
          raw.bone.dofs.push_back(kind);
        }
      } else if (key == "limits") {
        has_limits = in_limits = true;
        RETURN_IF_ERROR(ParseLimitPairs(line.text.substr(key.size()),
                                        line.number, &raw.bone.limits));
      } else if (key == "bodymass" || key == "cofmass") {
        // Dynamics data, not used.
      } else {
        return AsfError(line.number,
                        absl::StrCat(where, "unknown bone key '", key, "'"));
      }
    }
    const int end_line = line.number;
    if (raw.bone.name.empty()) {
      return AsfError(begin_line, "bone has no 'name'");
    }
    const std::string where = absl::StrCat("bone '", raw.bone.name, "': ");
    if (raw.bone.name == "root") {
      return AsfError(begin_line,
                      "'root' is reserved and cannot be a bone name");
    }
    if (!raw.has_direction) {
      return AsfError(begin_line, where + "no 'direction'");
    }
    if (!raw.has_length) return AsfError(begin_line, where + "no 'length'");
    if (!raw.has_axis) return AsfError(begin_line, where + "no 'axis'");
    if (has_limits && raw.bone.limits.size() != raw.bone.dofs.size()) {
      return AsfError(
          end_line, absl::StrCat(where, raw.bone.limits.size(), " limits for ",
                                 raw.bone.dofs.size(), " dofs"));
    }
    raw_bones_.push_back(std::move(raw));
    return absl::OkStatus();
  }

  absl::Status ParseHierarchy(int header_line) {
    AsfLine line;
    if (!NextSectionLine(&line) || line.text != "begin") {
      return AsfError(header_line, ":hierarchy must start with 'begin'");
    }
    while (true) {
      if (!NextSectionLine(&line)) {
        return AsfError(header_line, ":hierarchy has no 'end'");
      }
      if (line.text == "end") break;
      HierarchyLine h;
      h.line = line.number;
      Tokenize(line.text, &h.names);
      hierarchy_.push_back(std::move(h));
    }
    AsfLine extra;
    if (NextSectionLine(&extra)) {
      return AsfError(extra.number, absl::StrCat("unexpected '", extra.text,
                                                 "' after :hierarchy end"));
    }
    return absl::OkStatus();
  }

  absl::StatusOr<Skeleton> Assemble() {
    if (!has_root_) {
      return absl::InvalidArgumentError("ASF has no :root section");
    }
    std::unordered_map<std::string, int> index;
    for (size_t b = 0; b < raw_bones_.size(); ++b) {
      if (!index.emplace(raw_bones_[b].bone.name, static_cast<int>(b)).second) {
        return AsfError(raw_bones_[b].line,
                        absl::StrCat("duplicate bone name '",
                                     raw_bones_[b].bone.name, "'"));
      }
    }
    const int n = static_cast<int>(raw_bones_.size());
    std::vector<std::vector<int>> children(n);
    std::vector<int> parent(n, -1);
    auto lookup = [&](absl::string_view name, int line) -> absl::StatusOr<int> {
      auto it = index.find(std::string(name));
      if (it == index.end()) {
        return AsfError(
            line, absl::StrCat(":hierarchy names unknown bone '", name, "'"));
      }
      return it->second;
    };
    for (const HierarchyLine& h : hierarchy_) {
      if (h.names.size() < 2) {
        return AsfError(h.line, absl::StrCat(":hierarchy line '", h.names[0],
                                             "' lists no children"));
      }
      ASSIGN_OR_RETURN(const int p, lookup(h.names[0], h.line));
      for (size_t c = 1; c < h.names.size(); ++c) {
        ASSIGN_OR_RETURN(const int child, lookup(h.names[c], h.line));
        if (child == 0) return AsfError(h.line, "root cannot be a child");
        if (parent[child] != -1) {
          return AsfError(
              h.line,
              absl::StrCat("bone '", h.names[c], "' already has parent '",
                           raw_bones_[parent[child]].bone.name, "'"));
        }
        parent[child] = p;
        children[p].push_back(child);
      }
    }
    // Pre-order DFS, children in listed order. Each bone has at most one parent
    // and the root none, so this cannot loop; cycles just leave bones
    // unreached.
    std::vector<int> order;
    std::vector<int> new_index(n, -1);
    std::vector<int> stack = {0};
    while (!stack.empty()) {
      const int b = stack.back();
      stack.pop_back();
      new_index[b] = static_cast<int>(order.size());
      order.push_back(b);
      for (auto it = children[b].rbegin(); it != children[b].rend(); ++it) {
        stack.push_back(*it);
      }
    }
    for (int b = 0; b < n; ++b) {
      if (new_index[b] < 0) {
        return AsfError(
            raw_bones_[b].line,
            absl::StrCat("bone '", raw_bones_[b].bone.name,
                         "' has no parent path to root in :hierarchy"));
      }
    }
    const double scale = skeleton_.length_to_metres;
    skeleton_.root_position = root_position_raw_ * scale;
    skeleton_.bones.reserve(n);
    for (int old : order) {
      RawBone& raw = raw_bones_[old];
      Bone bone = std::move(raw.bone);
      bone.parent = parent[old] < 0 ? -1 : new_index[parent[old]];
      if (old != 0) bone.bone_vector = raw.direction * raw.length * scale;
      if (!bone.bone_vector.allFinite()) {
        return AsfError(raw.line,
                        absl::StrCat("bone '", bone.name,
                                     "': direction x length overflows"));
      }
      skeleton_.bones.push_back(std::move(bone));
    }
    return std::move(skeleton_);
  }

  std::vector<AsfLine> lines_;
  size_t i_ = 0;
  std::vector<absl::string_view> tokens_;
  std::set<std::string> seen_sections_;
  Skeleton skeleton_;
  std::vector<RawBone> raw_bones_;  // [0] is the root once :root is parsed
  std::vector<HierarchyLine> hierarchy_;
  Vec3 root_position_raw_ = Vec3::Zero();
  bool has_root_ = false;
};

Mat3 Skew(const Vec3& v) {
  Mat3 k;
  k << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return k;
}

}  // namespace

int Skeleton::FindBone(std::string_view name) const {
  for (int b = 0; b < num_bones(); ++b) {
    if (bones[b].name == name) return b;
  }
  return -1;
}

absl::StatusOr<Skeleton> ParseAsf(std::string_view text) {
  return AsfParser(internal::ToAbsl(text)).Parse();
}

absl::StatusOr<Skeleton> ReadAsf(const std::string& path) {
  ASSIGN_OR_RETURN(const std::string text, internal::ReadTextFile(path));
  absl::StatusOr<Skeleton> skeleton = ParseAsf(text);
  if (!skeleton.ok()) return internal::WithPath(skeleton.status(), path);
  return skeleton;
}

Mat3 ExpMapToRotation(const Vec3& r) {
  const double theta = r.norm();
  if (theta < 1e-6) {
    // Rodrigues with Taylor-expanded coefficients; avoids dividing by ~0.
    const double t2 = theta * theta;
    const Mat3 k = Skew(r);
    return Mat3::Identity() + (1.0 - t2 / 6.0) * k + (0.5 - t2 / 24.0) * k * k;
  }
  return Eigen::AngleAxisd(theta, r / theta).toRotationMatrix();
}

Vec3 RotationToExpMap(const Mat3& R) {
  // Eigen picks the numerically best branch (trace or largest diagonal), which
  // stays accurate near pi where the axis-from-skew-part formula breaks down.
  Quat q(R);
  q.normalize();
  // w >= 0 keeps the angle in [0, pi] (quat2expmap's 2pi - angle wrap).
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const Vec3 v = q.vec();
  const double s = v.norm();
  // w ~ 1 here; first order is exact enough and avoids 0/0.
  if (s < 1e-15) return 2.0 * v / q.w();
  const double angle = 2.0 * std::atan2(s, q.w());
  return v * (angle / s);
}

Mat3 AxisRotation(DofKind axis, double degrees) {
  const double a = degrees * kDegToRad;
  const double c = std::cos(a);
  const double s = std::sin(a);
  Mat3 r = Mat3::Identity();
  switch (axis) {
    case DofKind::kRx:
      r << 1, 0, 0, 0, c, -s, 0, s, c;
      break;
    case DofKind::kRy:
      r << c, 0, s, 0, 1, 0, -s, 0, c;
      break;
    case DofKind::kRz:
      r << c, -s, 0, s, c, 0, 0, 0, 1;
      break;
    default:
      // Translation channels do not rotate.
      break;
  }
  return r;
}

Mat3 LocalRotation(const Skeleton& skeleton, int bone, const double* pose_row) {
  const Vec3 r(pose_row[3 + 3 * bone], pose_row[4 + 3 * bone],
               pose_row[5 + 3 * bone]);
  if (bone == 0) return ExpMapToRotation(r);
  const Mat3& c = skeleton.bones[bone].axis;
  return c * ExpMapToRotation(r) * c.transpose();
}

std::vector<Vec3> JointWorldPositions(const Skeleton& skeleton,
                                      const double* pose_row) {
  const int n = skeleton.num_bones();
  std::vector<Vec3> positions(n);
  std::vector<Mat3> world(n);
  positions[0] = Vec3(pose_row[0], pose_row[1], pose_row[2]);
  world[0] = LocalRotation(skeleton, 0, pose_row);
  for (int b = 1; b < n; ++b) {
    const Bone& bone = skeleton.bones[b];
    world[b] = world[bone.parent] * LocalRotation(skeleton, b, pose_row);
    positions[b] = positions[bone.parent] + world[b] * bone.bone_vector;
  }
  return positions;
}

}  // namespace stylemotion::mocap
