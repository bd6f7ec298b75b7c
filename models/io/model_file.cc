#include "models/io/model_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/string_view.h"
#include "google/protobuf/io/coded_stream.h"
#include "google/protobuf/io/zero_copy_stream_impl_lite.h"
#include "common/file_util.h"
#include "common/status_macros.h"
#include "models/io/model_file.pb.h"

namespace stylemotion {
namespace {

namespace pb = ::stylemotion::model::v1;

using Shape = std::vector<int64_t>;

// Upper bound on the floats a file holds (tensors and seed clips): protobuf
// messages must stay under 2 GiB.
constexpr int64_t kMaxFileValues = kMaxModelValues;

constexpr char kLoading[] = "error loading";
constexpr char kValidating[] = "invalid";

// ---------------------------------------------------------------------------------
// Small helpers.

absl::Status InSection(absl::string_view verb, absl::string_view section,
                       const absl::Status& status) {
  if (status.ok()) return status;
  return absl::Status(status.code(), absl::StrCat(verb, " model ", section,
                                                  ": ", status.message()));
}

absl::Status WithPath(const std::string& path, const absl::Status& status) {
  if (status.ok()) return status;
  return absl::Status(status.code(),
                      absl::StrCat(path, ": ", status.message()));
}

std::string FormatShape(const Shape& shape) {
  return absl::StrCat("[", absl::StrJoin(shape, ", "), "]");
}

Shape ShapeOf(const Matrix& m) { return {m.rows(), m.cols()}; }
Shape ShapeOf(const Vector& v) { return {v.size()}; }

void ResizeTo(const Shape& shape, Matrix* m) { m->resize(shape[0], shape[1]); }
void ResizeTo(const Shape& shape, Vector* v) { v->resize(shape[0]); }

template <typename T>
absl::Status CheckFinite(absl::string_view what, const T* values,
                         int64_t size) {
  for (int64_t i = 0; i < size; ++i) {
    if (!std::isfinite(values[i])) {
      return absl::InvalidArgumentError(absl::StrCat(
          what, " has a non-finite value at index ", i, " (", values[i], ")"));
    }
  }
  return absl::OkStatus();
}

bool IsValidUtf8(absl::string_view s) {
  size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      ++i;
      continue;
    }
    size_t len;
    uint32_t code_point;
    if ((c & 0xE0) == 0xC0) {
      len = 2;
      code_point = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      len = 3;
      code_point = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      len = 4;
      code_point = c & 0x07;
    } else {
      return false;
    }
    if (i + len > s.size()) return false;
    for (size_t k = 1; k < len; ++k) {
      const unsigned char cc = static_cast<unsigned char>(s[i + k]);
      if ((cc & 0xC0) != 0x80) return false;
      code_point = (code_point << 6) | (cc & 0x3F);
    }
    if ((len == 2 && code_point < 0x80) || (len == 3 && code_point < 0x800) ||
        (len == 4 && (code_point < 0x10000 || code_point > 0x10FFFF)) ||
        (code_point >= 0xD800 && code_point <= 0xDFFF)) {
      return false;
    }
    i += len;
  }
  return true;
}

// Protobuf refuses to parse string fields that are not UTF-8, so they must not
// be written.
absl::Status CheckUtf8(absl::string_view field, const std::string& value) {
  if (IsValidUtf8(value)) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(
      field, " \"", absl::CHexEscape(value), "\" is not valid UTF-8"));
}

// CRC-32 (IEEE 802.3, reflected, as zlib's crc32).
uint32_t Crc32(absl::string_view data) {
  static const std::array<uint32_t, 256> kTable = [] {
    std::array<uint32_t, 256> table{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      table[i] = c;
    }
    return table;
  }();
  uint32_t crc = 0xFFFFFFFFu;
  for (const char byte : data) {
    crc = kTable[(crc ^ static_cast<unsigned char>(byte)) & 0xFF] ^ (crc >> 8);
  }
  return crc ^ 0xFFFFFFFFu;
}

// The last bytes of every file: field `checksum` (fixed32) holding `crc`.
std::string ChecksumTrailer(uint32_t crc) {
  std::string out;
  uint32_t tag =
      (static_cast<uint32_t>(pb::ModelFile::kChecksumFieldNumber) << 3) | 5;
  while (tag >= 0x80) {
    out.push_back(static_cast<char>((tag & 0x7F) | 0x80));
    tag >>= 7;
  }
  out.push_back(static_cast<char>(tag));
  for (int i = 0; i < 4; ++i)
    out.push_back(static_cast<char>((crc >> (8 * i)) & 0xFF));
  return out;
}

// ---------------------------------------------------------------------------------
// Header sizes and the tensors they imply.

struct Sizes {
  ModelKind kind = ModelKind::kFcrbm;
  // FCRBM / top layer.
  int64_t visible = 0;
  int64_t hidden = 0;
  int64_t order = 0;
  int64_t factors = 0;
  int64_t features = 0;
  int64_t labels = 0;
  bool binary_visible = false;
  // HFCRBM bottom layer.
  int64_t bottom_visible = 0;
  int64_t bottom_hidden = 0;
  int64_t bottom_order = 0;
  bool bottom_reduced = true;

  // Visible units the features feed.
  int64_t model_visible() const {
    return kind == ModelKind::kHfcrbm ? bottom_visible : visible;
  }
};

// Sizes implied by the weights of a model in memory.
Sizes SizesOf(const StyleModel& model) {
  Sizes s;
  s.kind = model.kind;
  const FcrbmWeights& w = model.fcrbm;
  s.visible = w.visible_factors.rows();
  s.hidden = w.hidden_factors.rows();
  s.order = w.order;
  s.factors = w.visible_factors.cols();
  s.features = w.feature_factors.rows();
  s.labels = w.label_features.rows();
  s.binary_visible = w.binary_visible;
  const CrbmWeights& b = model.bottom;
  s.bottom_visible = b.visible_hidden.cols();
  s.bottom_hidden = b.visible_hidden.rows();
  s.bottom_order = b.order;
  s.bottom_reduced = b.reduced();
  return s;
}

absl::Status CheckPositive(absl::string_view field, int64_t value) {
  if (value >= 1) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat(field, " is ", value, "; must be at least 1"));
}

absl::Status CheckSizes(const Sizes& s) {
  RETURN_IF_ERROR(CheckPositive("fcrbm.num_visible", s.visible));
  RETURN_IF_ERROR(CheckPositive("fcrbm.num_hidden", s.hidden));
  RETURN_IF_ERROR(CheckPositive("fcrbm.order", s.order));
  RETURN_IF_ERROR(CheckPositive("fcrbm.num_factors", s.factors));
  RETURN_IF_ERROR(CheckPositive("fcrbm.num_features", s.features));
  RETURN_IF_ERROR(CheckPositive("fcrbm.num_labels", s.labels));
  if (s.kind == ModelKind::kFcrbm) {
    if (s.binary_visible) {
      return absl::InvalidArgumentError(
          "fcrbm.binary_visible is true; an FCRBM model has Gaussian visible "
          "units");
    }
    return absl::OkStatus();
  }
  RETURN_IF_ERROR(CheckPositive("bottom.num_visible", s.bottom_visible));
  RETURN_IF_ERROR(CheckPositive("bottom.num_hidden", s.bottom_hidden));
  RETURN_IF_ERROR(CheckPositive("bottom.order", s.bottom_order));
  if (s.visible != s.bottom_hidden) {
    return absl::InvalidArgumentError(absl::StrCat(
        "top fcrbm.num_visible is ", s.visible, " but bottom.num_hidden is ",
        s.bottom_hidden,
        "; the HFCRBM top layer must see exactly the bottom's hidden units"));
  }
  if (!s.binary_visible) {
    return absl::InvalidArgumentError(
        "fcrbm.binary_visible is false; the HFCRBM top layer must have binary "
        "visible units");
  }
  return absl::OkStatus();
}

// Calls fn(name, expected_shape, tensor) for every tensor of a model with sizes
// `s`, stopping at the first error. `M` is StyleModel or const StyleModel.
template <typename M, typename Fn>
absl::Status ForEachTensor(const Sizes& s, M& model, Fn&& fn) {
  auto& w = model.fcrbm;
  const int64_t past = s.order * s.visible;
  RETURN_IF_ERROR(
      fn("visible_factors", Shape{s.visible, s.factors}, w.visible_factors));
  RETURN_IF_ERROR(
      fn("hidden_factors", Shape{s.hidden, s.factors}, w.hidden_factors));
  RETURN_IF_ERROR(
      fn("feature_factors", Shape{s.features, s.factors}, w.feature_factors));
  RETURN_IF_ERROR(
      fn("past_factors_a", Shape{past, s.factors}, w.past_factors_a));
  RETURN_IF_ERROR(fn("visible_factors_a", Shape{s.visible, s.factors},
                     w.visible_factors_a));
  RETURN_IF_ERROR(
      fn("past_factors_b", Shape{past, s.factors}, w.past_factors_b));
  RETURN_IF_ERROR(
      fn("hidden_factors_b", Shape{s.hidden, s.factors}, w.hidden_factors_b));
  RETURN_IF_ERROR(
      fn("label_features", Shape{s.labels, s.features}, w.label_features));
  RETURN_IF_ERROR(fn("visible_bias", Shape{s.visible}, w.visible_bias));
  RETURN_IF_ERROR(fn("hidden_bias", Shape{s.hidden}, w.hidden_bias));
  if (s.kind != ModelKind::kHfcrbm) return absl::OkStatus();
  auto& b = model.bottom;
  const int64_t bottom_past = s.bottom_order * s.bottom_visible;
  RETURN_IF_ERROR(fn("bottom.visible_hidden",
                     Shape{s.bottom_hidden, s.bottom_visible},
                     b.visible_hidden));
  RETURN_IF_ERROR(fn("bottom.past_to_hidden",
                     Shape{s.bottom_hidden, bottom_past}, b.past_to_hidden));
  if (!s.bottom_reduced) {
    RETURN_IF_ERROR(fn("bottom.past_to_visible",
                       Shape{s.bottom_visible, bottom_past},
                       b.past_to_visible));
  }
  RETURN_IF_ERROR(
      fn("bottom.visible_bias", Shape{s.bottom_visible}, b.visible_bias));
  RETURN_IF_ERROR(
      fn("bottom.hidden_bias", Shape{s.bottom_hidden}, b.hidden_bias));
  return absl::OkStatus();
}

absl::Status WrongShape(absl::string_view name, const Shape& expected,
                        const Shape& got) {
  return absl::InvalidArgumentError(
      absl::StrCat("tensor '", name, "' has wrong shape; expected ",
                   FormatShape(expected), ", got ", FormatShape(got)));
}

// ---------------------------------------------------------------------------------
// Validation of a model in memory (layers b to d).

absl::Status CheckHeader(const StyleModel& model, const Sizes& s) {
  if (model.kind != ModelKind::kFcrbm && model.kind != ModelKind::kHfcrbm) {
    return absl::InvalidArgumentError(absl::StrCat(
        "kind is ", static_cast<int>(model.kind), "; must be fcrbm or hfcrbm"));
  }
  if (model.kind == ModelKind::kFcrbm) {
    const CrbmWeights& b = model.bottom;
    const int64_t bottom_values =
        b.visible_hidden.size() + b.past_to_hidden.size() +
        b.past_to_visible.size() + b.visible_bias.size() + b.hidden_bias.size();
    if (b.order != 0 || bottom_values != 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "kind is fcrbm but the bottom layer is not empty (bottom.order ",
          b.order, ", ", bottom_values,
          " bottom weights); only an HFCRBM has a bottom layer"));
    }
  }
  return CheckSizes(s);
}

absl::Status CheckTensors(const StyleModel& model, const Sizes& s) {
  int64_t total = 0;
  RETURN_IF_ERROR(ForEachTensor(
      s, model,
      [&](const char* name, const Shape& expected, const auto& tensor) {
        if (ShapeOf(tensor) != expected) {
          return WrongShape(name, expected, ShapeOf(tensor));
        }
        total += tensor.size();
        return CheckFinite(absl::StrCat("tensor '", name, "'"), tensor.data(),
                           tensor.size());
      }));
  for (const SeedClip& clip : model.seed_clips) total += clip.frames.size();
  if (total > kMaxFileValues) {
    return absl::InvalidArgumentError(
        absl::StrCat("model has ", total,
                     " weights and seed-frame values; a "
                     "model file holds at most ",
                     kMaxFileValues));
  }
  return absl::OkStatus();
}

absl::Status CheckFeatures(const FeatureSpec& spec, const Sizes& s) {
  RETURN_IF_ERROR(CheckPositive("channel_count", spec.channel_count));
  const int64_t kept = spec.num_features();
  if (kept != s.model_visible()) {
    return absl::InvalidArgumentError(
        absl::StrCat("kept_channels has ", kept, " channels but ",
                     s.kind == ModelKind::kHfcrbm ? "bottom.num_visible"
                                                  : "fcrbm.num_visible",
                     " is ", s.model_visible(), "; they must be equal"));
  }
  for (int64_t i = 0; i < kept; ++i) {
    const int channel = spec.kept_channels[i];
    if (channel < 0 || channel >= spec.channel_count) {
      return absl::InvalidArgumentError(absl::StrCat(
          "kept_channels[", i, "] is ", channel,
          "; must be in [0, channel_count ", spec.channel_count, ")"));
    }
    if (i > 0 && channel <= spec.kept_channels[i - 1]) {
      return absl::InvalidArgumentError(absl::StrCat(
          "kept_channels[", i, "] is ", channel, " after kept_channels[", i - 1,
          "] ", spec.kept_channels[i - 1],
          "; kept_channels must be strictly ascending"));
    }
  }
  if (spec.mean.size() != kept) {
    return absl::InvalidArgumentError(
        absl::StrCat("mean has ", spec.mean.size(),
                     " values; expected one per kept channel, ", kept));
  }
  RETURN_IF_ERROR(CheckFinite("mean", spec.mean.data(), spec.mean.size()));
  if (spec.stddev.size() != kept) {
    return absl::InvalidArgumentError(
        absl::StrCat("stddev has ", spec.stddev.size(),
                     " values; expected one per kept channel, ", kept));
  }
  for (int64_t i = 0; i < kept; ++i) {
    const float sd = spec.stddev[i];
    if (!(sd > 0) || !std::isfinite(sd)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "stddev[", i, "] is ", sd, "; must be positive and finite"));
    }
  }
  if (static_cast<int64_t>(spec.fill_values.size()) != spec.channel_count) {
    return absl::InvalidArgumentError(
        absl::StrCat("fill_values has ", spec.fill_values.size(),
                     " values; expected one per channel, channel_count ",
                     spec.channel_count));
  }
  return CheckFinite("fill_values", spec.fill_values.data(),
                     spec.fill_values.size());
}

absl::Status CheckStyles(const StyleModel& model, const Sizes& s) {
  const std::vector<std::string>& names = model.style_names;
  if (names.empty()) {
    return absl::InvalidArgumentError(
        "style_names is empty; a model needs at least one style");
  }
  if (static_cast<int64_t>(names.size()) != s.labels) {
    return absl::InvalidArgumentError(absl::StrCat(
        "there are ", names.size(), " style_names but fcrbm.num_labels is ",
        s.labels, "; they must be equal"));
  }
  // Loading builds one visible x hidden matrix per style (the interaction
  // cache, interaction_cache.h): bound it as the file's own values are.
  const int64_t cache = s.labels * s.visible * s.hidden;
  if (s.visible > 0 && s.hidden > 0 &&
      (s.labels > kMaxFileValues / (s.visible * s.hidden) ||
       cache > kMaxFileValues)) {
    return absl::InvalidArgumentError(
        absl::StrCat(s.labels, " styles of ", s.visible, " x ", s.hidden,
                     " interactions would take more than ", kMaxFileValues,
                     " values to load"));
  }
  std::map<std::string, size_t> seen;
  for (size_t i = 0; i < names.size(); ++i) {
    const std::string field = absl::StrCat("style_names[", i, "]");
    if (names[i].empty())
      return absl::InvalidArgumentError(absl::StrCat(field, " is empty"));
    RETURN_IF_ERROR(CheckUtf8(field, names[i]));
    // A style is selected by name=weight lists (style_spec.h): a name with
    // ',' or '=' or surrounding spaces could never be selected.
    if (names[i].find_first_of(",=") != std::string::npos ||
        absl::StripAsciiWhitespace(names[i]) != names[i]) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, " '", names[i],
                       "' has ',', '=' or surrounding whitespace; no style "
                       "list could select it"));
    }
    const auto [it, inserted] = seen.emplace(names[i], i);
    if (!inserted) {
      return absl::InvalidArgumentError(absl::StrCat(
          field, " '", names[i], "' duplicates style_names[", it->second, "]"));
    }
  }
  return absl::OkStatus();
}

absl::Status CheckSeedClips(const StyleModel& model) {
  std::set<std::string> names;
  for (size_t i = 0; i < model.seed_clips.size(); ++i) {
    const SeedClip& clip = model.seed_clips[i];
    if (clip.name.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("seed_clips[", i, "] has an empty name"));
    }
    RETURN_IF_ERROR(
        CheckUtf8(absl::StrCat("seed_clips[", i, "].name"), clip.name));
    if (!names.insert(clip.name).second) {
      return absl::InvalidArgumentError(absl::StrCat(
          "seed clip name '", clip.name, "' appears more than once"));
    }
    const std::string what = absl::StrCat("seed clip '", clip.name, "'");
    if (clip.style < 0 || clip.style >= model.num_styles()) {
      return absl::InvalidArgumentError(
          absl::StrCat(what, " has style ", clip.style, "; must be in [0, ",
                       model.num_styles(), ")"));
    }
    if (clip.frames.cols() != model.features.num_features()) {
      return absl::InvalidArgumentError(absl::StrCat(
          what, " frames have ", clip.frames.cols(),
          " columns; expected num_features ", model.features.num_features()));
    }
    if (clip.frames.rows() < model.seed_frames()) {
      return absl::InvalidArgumentError(
          absl::StrCat(what, " has ", clip.frames.rows(),
                       " frames; the model needs at least "
                       "seed_frames() ",
                       model.seed_frames()));
    }
    RETURN_IF_ERROR(CheckFinite(absl::StrCat(what, " frames"),
                                clip.frames.data(), clip.frames.size()));
  }
  return absl::OkStatus();
}

absl::Status CheckSkeleton(const mocap::Skeleton& skeleton,
                           const FeatureSpec& features) {
  RETURN_IF_ERROR(CheckUtf8("name", skeleton.name));
  if (skeleton.bones.empty()) {
    return absl::InvalidArgumentError(
        "skeleton has no bones; it needs at least the root");
  }
  if (!(skeleton.length_to_metres > 0) ||
      !std::isfinite(skeleton.length_to_metres)) {
    return absl::InvalidArgumentError(
        absl::StrCat("length_to_metres is ", skeleton.length_to_metres,
                     "; must be positive and finite"));
  }
  RETURN_IF_ERROR(
      CheckFinite("root_position", skeleton.root_position.data(), 3));
  RETURN_IF_ERROR(CheckFinite("root_orientation_deg",
                              skeleton.root_orientation_deg.data(), 3));
  std::map<std::string, int> seen;
  for (int b = 0; b < skeleton.num_bones(); ++b) {
    const mocap::Bone& bone = skeleton.bones[b];
    const std::string what = absl::StrCat("bone ", b, " '", bone.name, "'");
    if (bone.name.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("bone ", b, " has an empty name"));
    }
    RETURN_IF_ERROR(CheckUtf8(absl::StrCat("bone ", b, " name"), bone.name));
    const auto [it, inserted] = seen.emplace(bone.name, b);
    if (!inserted) {
      return absl::InvalidArgumentError(
          absl::StrCat(what, " has the same name as bone ", it->second));
    }
    if (b == 0 && bone.parent != -1) {
      return absl::InvalidArgumentError(absl::StrCat(
          what, " is the root but has parent ", bone.parent, "; must be -1"));
    }
    if (b > 0 && (bone.parent < 0 || bone.parent >= b)) {
      return absl::InvalidArgumentError(
          absl::StrCat(what, " has parent ", bone.parent, "; must be in [0, ",
                       b, ") since bones are stored parents before children"));
    }
    RETURN_IF_ERROR(CheckFinite(absl::StrCat(what, " bone_vector"),
                                bone.bone_vector.data(), 3));
    RETURN_IF_ERROR(
        CheckFinite(absl::StrCat(what, " axis"), bone.axis.data(), 9));
    // What the ASF parser guarantees for the bones it reads.
    const double off_rotation =
        (bone.axis.transpose() * bone.axis - Mat3::Identity()).norm();
    if (off_rotation > 1e-6 || bone.axis.determinant() <= 0) {
      return absl::InvalidArgumentError(
          absl::StrCat(what, " axis is not a rotation matrix"));
    }
    std::set<mocap::DofKind> dofs;
    size_t rotations = 0;
    for (const mocap::DofKind dof : bone.dofs) {
      if (!dofs.insert(dof).second) {
        return absl::InvalidArgumentError(
            absl::StrCat(what, " lists a degree of freedom twice"));
      }
      rotations += dof == mocap::DofKind::kRx || dof == mocap::DofKind::kRy ||
                   dof == mocap::DofKind::kRz;
    }
    if (!bone.limits.empty() && bone.limits.size() != rotations) {
      return absl::InvalidArgumentError(
          absl::StrCat(what, " has ", bone.limits.size(), " limits for ",
                       rotations, " rotational degrees of freedom"));
    }
    for (const auto& [low, high] : bone.limits) {
      if (!std::isfinite(low) || !std::isfinite(high) || low > high) {
        return absl::InvalidArgumentError(
            absl::StrCat(what, " has a limit (", low, ", ", high,
                         "); need finite min <= max"));
      }
    }
  }
  if (skeleton.pose_size() != features.channel_count) {
    return absl::InvalidArgumentError(absl::StrCat(
        "pose_size() is ", skeleton.pose_size(), " (3 + 3 * ",
        skeleton.num_bones(), " bones) but features.channel_count is ",
        features.channel_count, "; they must be equal"));
  }
  return absl::OkStatus();
}

// The same bounds as GeneratorOptions (generator.h): a default the generator
// would refuse as an option must not hang it from the file.
absl::Status CheckGeneration(const StyleModel& model) {
  if (!(model.fps > 0 && model.fps <= 1000)) {
    return absl::InvalidArgumentError(
        absl::StrCat("fps is ", model.fps, "; must be in (0, 1000]"));
  }
  const int gibbs = model.defaults.gibbs_iterations;
  if (gibbs < 1 || gibbs > kMaxGibbsIterations) {
    return absl::InvalidArgumentError(
        absl::StrCat("defaults.gibbs_iterations is ", gibbs,
                     "; must be in [1, ", kMaxGibbsIterations, "]"));
  }
  const float noise = model.defaults.init_noise;
  if (!(noise >= 0 && noise <= 10)) {
    return absl::InvalidArgumentError(
        absl::StrCat("defaults.init_noise is ", noise, "; must be in [0, 10]"));
  }
  return absl::OkStatus();
}

absl::Status CheckProvenance(const Provenance& p) {
  RETURN_IF_ERROR(CheckUtf8("trainer_command", p.trainer_command));
  RETURN_IF_ERROR(CheckUtf8("created_utc", p.created_utc));
  RETURN_IF_ERROR(CheckUtf8("data_treatment", p.data_treatment));
  for (size_t i = 0; i < p.data_files.size(); ++i) {
    RETURN_IF_ERROR(
        CheckUtf8(absl::StrCat("data_files[", i, "]"), p.data_files[i]));
  }
  for (const auto& [key, value] : p.hyperparameters) {
    RETURN_IF_ERROR(CheckUtf8("hyperparameters key", key));
    RETURN_IF_ERROR(
        CheckUtf8(absl::StrCat("hyperparameters['", key, "']"), value));
  }
  return absl::OkStatus();
}

absl::Status ValidateModelImpl(const StyleModel& model,
                               absl::string_view verb) {
  const Sizes s = SizesOf(model);
  RETURN_IF_ERROR(InSection(verb, "header", CheckHeader(model, s)));
  RETURN_IF_ERROR(InSection(verb, "tensors", CheckTensors(model, s)));
  RETURN_IF_ERROR(
      InSection(verb, "features", CheckFeatures(model.features, s)));
  RETURN_IF_ERROR(InSection(verb, "styles", CheckStyles(model, s)));
  RETURN_IF_ERROR(InSection(verb, "seed clips", CheckSeedClips(model)));
  RETURN_IF_ERROR(InSection(verb, "skeleton",
                            CheckSkeleton(model.skeleton, model.features)));
  RETURN_IF_ERROR(
      InSection(verb, "generation settings", CheckGeneration(model)));
  RETURN_IF_ERROR(
      InSection(verb, "provenance", CheckProvenance(model.provenance)));
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------------
// StyleModel -> proto.

void FillTensor(absl::string_view name, const Shape& shape, const float* data,
                int64_t size, pb::Tensor* tensor) {
  tensor->set_name(std::string(name));
  for (const int64_t dim : shape) tensor->add_shape(dim);
  google::protobuf::RepeatedField<float>* values = tensor->mutable_values();
  values->Resize(static_cast<int>(size), 0.0f);
  if (size > 0) std::memcpy(values->mutable_data(), data, size * sizeof(float));
}

pb::DofKind DofToProto(mocap::DofKind dof) {
  switch (dof) {
    case mocap::DofKind::kTx:
      return pb::DOF_KIND_TX;
    case mocap::DofKind::kTy:
      return pb::DOF_KIND_TY;
    case mocap::DofKind::kTz:
      return pb::DOF_KIND_TZ;
    case mocap::DofKind::kRx:
      return pb::DOF_KIND_RX;
    case mocap::DofKind::kRy:
      return pb::DOF_KIND_RY;
    case mocap::DofKind::kRz:
      return pb::DOF_KIND_RZ;
  }
  return pb::DOF_KIND_UNSPECIFIED;
}

pb::ModelFile ToProto(const StyleModel& model) {
  pb::ModelFile file;
  file.set_magic(kModelFileMagic);
  file.set_format_version(kModelFileFormatVersion);
  const Sizes s = SizesOf(model);
  file.set_kind(model.kind == ModelKind::kHfcrbm ? pb::MODEL_KIND_HFCRBM
                                                 : pb::MODEL_KIND_FCRBM);
  pb::FcrbmHeader* top = file.mutable_fcrbm();
  top->set_num_visible(static_cast<int32_t>(s.visible));
  top->set_num_hidden(static_cast<int32_t>(s.hidden));
  top->set_order(static_cast<int32_t>(s.order));
  top->set_num_factors(static_cast<int32_t>(s.factors));
  top->set_num_features(static_cast<int32_t>(s.features));
  top->set_num_labels(static_cast<int32_t>(s.labels));
  top->set_binary_visible(s.binary_visible);
  if (model.kind == ModelKind::kHfcrbm) {
    pb::CrbmHeader* bottom = file.mutable_bottom();
    bottom->set_num_visible(static_cast<int32_t>(s.bottom_visible));
    bottom->set_num_hidden(static_cast<int32_t>(s.bottom_hidden));
    bottom->set_order(static_cast<int32_t>(s.bottom_order));
    bottom->set_reduced(s.bottom_reduced);
  }
  // Tensors keep their actual shapes, so a model that breaks ValidateModel
  // fails to load.
  ForEachTensor(s, model,
                [&](const char* name, const Shape&, const auto& tensor) {
                  FillTensor(name, ShapeOf(tensor), tensor.data(),
                             tensor.size(), file.add_tensors());
                  return absl::OkStatus();
                })
      .IgnoreError();

  const FeatureSpec& spec = model.features;
  pb::FeatureSpec* features = file.mutable_features();
  features->set_channel_count(spec.channel_count);
  for (const int channel : spec.kept_channels)
    features->add_kept_channels(channel);
  features->mutable_mean()->Add(spec.mean.data(),
                                spec.mean.data() + spec.mean.size());
  features->mutable_stddev()->Add(spec.stddev.data(),
                                  spec.stddev.data() + spec.stddev.size());
  features->mutable_fill_values()->Add(spec.fill_values.begin(),
                                       spec.fill_values.end());

  const mocap::Skeleton& sk = model.skeleton;
  pb::Skeleton* skeleton = file.mutable_skeleton();
  skeleton->set_name(sk.name);
  skeleton->set_length_to_metres(sk.length_to_metres);
  skeleton->mutable_root_position()->Add(sk.root_position.data(),
                                         sk.root_position.data() + 3);
  skeleton->mutable_root_orientation_deg()->Add(
      sk.root_orientation_deg.data(), sk.root_orientation_deg.data() + 3);
  for (const mocap::Bone& b : sk.bones) {
    pb::Bone* bone = skeleton->add_bones();
    bone->set_name(b.name);
    bone->set_parent(b.parent);
    bone->mutable_bone_vector()->Add(b.bone_vector.data(),
                                     b.bone_vector.data() + 3);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) bone->add_axis(b.axis(r, c));
    }
    for (const mocap::DofKind dof : b.dofs) bone->add_dofs(DofToProto(dof));
    for (const std::array<double, 2>& limit : b.limits) {
      pb::DofLimit* l = bone->add_limits();
      l->set_min_deg(limit[0]);
      l->set_max_deg(limit[1]);
    }
  }

  for (const std::string& name : model.style_names) file.add_style_names(name);
  for (const SeedClip& clip : model.seed_clips) {
    pb::SeedClip* seed = file.add_seed_clips();
    seed->set_name(clip.name);
    seed->set_style(clip.style);
    FillTensor("frames", ShapeOf(clip.frames), clip.frames.data(),
               clip.frames.size(), seed->mutable_frames());
  }
  file.set_fps(model.fps);
  file.mutable_defaults()->set_gibbs_iterations(
      model.defaults.gibbs_iterations);
  file.mutable_defaults()->set_init_noise(model.defaults.init_noise);

  const Provenance& p = model.provenance;
  pb::Provenance* provenance = file.mutable_provenance();
  provenance->set_trainer_command(p.trainer_command);
  provenance->set_created_utc(p.created_utc);
  provenance->set_training_seconds(p.training_seconds);
  for (const std::string& f : p.data_files) provenance->add_data_files(f);
  for (const auto& [key, value] : p.hyperparameters) {
    (*provenance->mutable_hyperparameters())[key] = value;
  }
  provenance->mutable_bottom_curve()->Add(p.bottom_curve.begin(),
                                          p.bottom_curve.end());
  provenance->mutable_top_curve()->Add(p.top_curve.begin(), p.top_curve.end());
  provenance->set_data_treatment(p.data_treatment);
  return file;
}

// ---------------------------------------------------------------------------------
// proto -> StyleModel (layers a to c; d is ValidateModelImpl).

absl::Status CheckContainer(const pb::ModelFile& file,
                            absl::string_view bytes) {
  if (file.magic() != kModelFileMagic) {
    return absl::InvalidArgumentError(absl::StrCat(
        "magic is \"", absl::CHexEscape(file.magic().substr(0, 40)),
        "\", expected \"", kModelFileMagic,
        "\"; not a StyleMotion model file"));
  }
  if (file.format_version() > static_cast<uint32_t>(kModelFileFormatVersion)) {
    return absl::InvalidArgumentError(
        absl::StrCat("model file is version ", file.format_version(),
                     " but this build reads up to ", kModelFileFormatVersion));
  }
  if (file.format_version() < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "format_version is ", file.format_version(), "; must be at least 1"));
  }
  // The trailer's bytes are checked directly, not through the parsed field, so
  // any change to the bytes before it is caught.
  const size_t trailer_size = ChecksumTrailer(0).size();
  const absl::string_view payload = bytes.substr(
      0, bytes.size() >= trailer_size ? bytes.size() - trailer_size : 0);
  const absl::string_view trailer = bytes.substr(payload.size());
  const std::string expected = ChecksumTrailer(Crc32(payload));
  if (trailer.size() != trailer_size ||
      trailer.substr(0, trailer_size - 4) !=
          absl::string_view(expected).substr(0, trailer_size - 4)) {
    return absl::DataLossError(
        "checksum is missing at the end of the file; the file is truncated or "
        "corrupted");
  }
  if (trailer != expected) {
    return absl::DataLossError(absl::StrCat(
        "checksum is ", absl::Hex(file.checksum(), absl::kZeroPad8),
        " but the contents hash to ",
        absl::Hex(Crc32(payload), absl::kZeroPad8), "; the file is corrupted"));
  }
  return absl::OkStatus();
}

absl::StatusOr<Sizes> HeaderFromProto(const pb::ModelFile& file) {
  Sizes s;
  switch (file.kind()) {
    case pb::MODEL_KIND_FCRBM:
      s.kind = ModelKind::kFcrbm;
      if (file.has_bottom()) {
        return absl::InvalidArgumentError(
            "bottom header is present but kind is MODEL_KIND_FCRBM; only an "
            "HFCRBM has a "
            "bottom layer");
      }
      break;
    case pb::MODEL_KIND_HFCRBM:
      s.kind = ModelKind::kHfcrbm;
      if (!file.has_bottom()) {
        return absl::InvalidArgumentError(
            "bottom header is missing; kind MODEL_KIND_HFCRBM needs one");
      }
      break;
    default:
      return absl::InvalidArgumentError(absl::StrCat(
          "kind is ", static_cast<int>(file.kind()),
          "; must be MODEL_KIND_FCRBM (1) or MODEL_KIND_HFCRBM (2)"));
  }
  if (!file.has_fcrbm())
    return absl::InvalidArgumentError("fcrbm header is missing");
  const pb::FcrbmHeader& top = file.fcrbm();
  s.visible = top.num_visible();
  s.hidden = top.num_hidden();
  s.order = top.order();
  s.factors = top.num_factors();
  s.features = top.num_features();
  s.labels = top.num_labels();
  s.binary_visible = top.binary_visible();
  if (s.kind == ModelKind::kHfcrbm) {
    s.bottom_visible = file.bottom().num_visible();
    s.bottom_hidden = file.bottom().num_hidden();
    s.bottom_order = file.bottom().order();
    s.bottom_reduced = file.bottom().reduced();
  }
  RETURN_IF_ERROR(CheckSizes(s));
  return s;
}

// Checks a tensor's shape and values before anything is allocated for it.
absl::Status CheckTensorProto(absl::string_view what, const pb::Tensor& tensor,
                              const Shape& expected) {
  const Shape shape(tensor.shape().begin(), tensor.shape().end());
  if (shape != expected) {
    return absl::InvalidArgumentError(
        absl::StrCat(what, " has wrong shape; expected ", FormatShape(expected),
                     ", got ", FormatShape(shape)));
  }
  // Element count, saturated so that absurd shapes cannot overflow.
  int64_t count = 1;
  for (const int64_t dim : shape) {
    if (dim < 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          what, " has negative dimension in shape ", FormatShape(shape)));
    }
    count = (dim != 0 && count > kMaxFileValues / dim) ? kMaxFileValues + 1
                                                       : count * dim;
  }
  if (count > kMaxFileValues) {
    return absl::InvalidArgumentError(
        absl::StrCat(what, " has shape ", FormatShape(shape), "; more than ",
                     kMaxFileValues, " values is too large for a model file"));
  }
  if (tensor.values_size() != count) {
    return absl::InvalidArgumentError(absl::StrCat(
        what, " has ", tensor.values_size(), " values but its shape ",
        FormatShape(shape), " needs ", count));
  }
  return CheckFinite(what, tensor.values().data(), tensor.values_size());
}

absl::Status TensorsFromProto(const pb::ModelFile& file, const Sizes& s,
                              StyleModel* model) {
  std::map<std::string, const pb::Tensor*> by_name;
  for (const pb::Tensor& tensor : file.tensors()) {
    if (!by_name.emplace(tensor.name(), &tensor).second) {
      return absl::InvalidArgumentError(
          absl::StrCat("tensor '", tensor.name(), "' appears more than once"));
    }
  }
  size_t used = 0;
  RETURN_IF_ERROR(ForEachTensor(
      s, *model, [&](const char* name, const Shape& expected, auto& target) {
        const auto it = by_name.find(name);
        if (it == by_name.end()) {
          return absl::InvalidArgumentError(
              absl::StrCat("tensor '", name, "' is missing"));
        }
        const pb::Tensor& tensor = *it->second;
        RETURN_IF_ERROR(CheckTensorProto(absl::StrCat("tensor '", name, "'"),
                                         tensor, expected));
        ResizeTo(expected, &target);
        if (target.size() > 0) {
          std::memcpy(target.data(), tensor.values().data(),
                      target.size() * sizeof(float));
        }
        ++used;
        return absl::OkStatus();
      }));
  if (used != by_name.size()) {
    std::set<std::string> expected_names;
    ForEachTensor(s, *model, [&](const char* name, const Shape&, const auto&) {
      expected_names.insert(name);
      return absl::OkStatus();
    }).IgnoreError();
    for (const auto& [name, tensor] : by_name) {
      if (expected_names.count(name) == 0) {
        return absl::InvalidArgumentError(
            absl::StrCat("unknown tensor '", absl::CHexEscape(name),
                         "' for kind ", ModelKindToString(s.kind)));
      }
    }
  }
  return absl::OkStatus();
}

absl::Status Vec3FromProto(
    absl::string_view field,
    const google::protobuf::RepeatedField<double>& values, Vec3* out) {
  if (values.size() != 3) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, " has ", values.size(), " values; expected 3"));
  }
  *out = Vec3(values[0], values[1], values[2]);
  return absl::OkStatus();
}

absl::Status SkeletonFromProto(const pb::Skeleton& proto,
                               mocap::Skeleton* skeleton) {
  skeleton->name = proto.name();
  skeleton->length_to_metres = proto.length_to_metres();
  RETURN_IF_ERROR(Vec3FromProto("root_position", proto.root_position(),
                                &skeleton->root_position));
  RETURN_IF_ERROR(Vec3FromProto("root_orientation_deg",
                                proto.root_orientation_deg(),
                                &skeleton->root_orientation_deg));
  skeleton->bones.clear();
  for (int b = 0; b < proto.bones_size(); ++b) {
    const pb::Bone& p = proto.bones(b);
    const std::string what = absl::StrCat("bone ", b, " '", p.name(), "'");
    mocap::Bone bone;
    bone.name = p.name();
    bone.parent = p.parent();
    RETURN_IF_ERROR(Vec3FromProto(absl::StrCat(what, " bone_vector"),
                                  p.bone_vector(), &bone.bone_vector));
    if (p.axis_size() != 9) {
      return absl::InvalidArgumentError(
          absl::StrCat(what, " axis has ", p.axis_size(),
                       " values; expected 9 (3x3 row-major)"));
    }
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) bone.axis(r, c) = p.axis(3 * r + c);
    }
    for (int d = 0; d < p.dofs_size(); ++d) {
      const int dof = p.dofs(d);
      if (dof < pb::DOF_KIND_TX || dof > pb::DOF_KIND_RZ) {
        return absl::InvalidArgumentError(
            absl::StrCat(what, " dofs[", d, "] is ", dof,
                         "; must be DOF_KIND_TX (1) to DOF_KIND_RZ (6)"));
      }
      static_assert(pb::DOF_KIND_RZ - pb::DOF_KIND_TX ==
                    static_cast<int>(mocap::DofKind::kRz) -
                        static_cast<int>(mocap::DofKind::kTx));
      bone.dofs.push_back(static_cast<mocap::DofKind>(dof - pb::DOF_KIND_TX));
    }
    for (const pb::DofLimit& limit : p.limits()) {
      bone.limits.push_back({limit.min_deg(), limit.max_deg()});
    }
    skeleton->bones.push_back(std::move(bone));
  }
  return absl::OkStatus();
}

absl::Status SeedClipsFromProto(const pb::ModelFile& file, StyleModel* model) {
  // Widths and lengths are checked with the rest of the context
  // (CheckSeedClips).
  for (int i = 0; i < file.seed_clips_size(); ++i) {
    const pb::SeedClip& proto = file.seed_clips(i);
    SeedClip clip;
    clip.name = proto.name();
    clip.style = proto.style();
    const std::string what = absl::StrCat("seed clip '", clip.name, "' frames");
    const pb::Tensor& frames = proto.frames();
    if (frames.shape_size() != 2 || frames.shape(0) < 0 ||
        frames.shape(1) < 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          what, " have shape ",
          FormatShape(Shape(frames.shape().begin(), frames.shape().end())),
          "; expected [frames, num_features]"));
    }
    const Shape shape = {frames.shape(0), frames.shape(1)};
    RETURN_IF_ERROR(CheckTensorProto(what, frames, shape));
    ResizeTo(shape, &clip.frames);
    if (clip.frames.size() > 0) {
      std::memcpy(clip.frames.data(), frames.values().data(),
                  clip.frames.size() * sizeof(float));
    }
    model->seed_clips.push_back(std::move(clip));
  }
  return absl::OkStatus();
}

void FeaturesFromProto(const pb::FeatureSpec& proto, FeatureSpec* spec) {
  spec->channel_count = proto.channel_count();
  spec->kept_channels.assign(proto.kept_channels().begin(),
                             proto.kept_channels().end());
  spec->mean = ConstVectorRef(proto.mean().data(), proto.mean_size());
  spec->stddev = ConstVectorRef(proto.stddev().data(), proto.stddev_size());
  spec->fill_values.assign(proto.fill_values().begin(),
                           proto.fill_values().end());
}

void ProvenanceFromProto(const pb::Provenance& proto, Provenance* p) {
  p->trainer_command = proto.trainer_command();
  p->created_utc = proto.created_utc();
  p->training_seconds = proto.training_seconds();
  p->data_files.assign(proto.data_files().begin(), proto.data_files().end());
  p->hyperparameters.clear();
  for (const auto& [key, value] : proto.hyperparameters())
    p->hyperparameters[key] = value;
  p->bottom_curve.assign(proto.bottom_curve().begin(),
                         proto.bottom_curve().end());
  p->top_curve.assign(proto.top_curve().begin(), proto.top_curve().end());
  p->data_treatment = proto.data_treatment();
}

// ---------------------------------------------------------------------------------
// Files.

// Removes the temporary file unless the write committed.
class TempFile {
 public:
  explicit TempFile(std::string path) : path_(std::move(path)) {}
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  ~TempFile() {
    if (fd_ >= 0) ::close(fd_);
    if (!committed_) ::unlink(path_.c_str());
  }
  const std::string& path() const { return path_; }
  int& fd() { return fd_; }
  void Commit() { committed_ = true; }

 private:
  std::string path_;
  int fd_ = -1;
  bool committed_ = false;
};

absl::Status WriteAll(int fd, absl::string_view bytes,
                      const std::string& path) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return absl::ErrnoToStatus(errno,
                                 absl::StrCat("cannot write '", path, "'"));
    }
    done += static_cast<size_t>(n);
  }
  return absl::OkStatus();
}

std::string DirectoryOf(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

}  // namespace

absl::Status ValidateModel(const StyleModel& model) {
  return ValidateModelImpl(model, kValidating);
}

std::string SerializeModelFile(const StyleModel& model) {
  const pb::ModelFile file = ToProto(model);
  std::string bytes;
  {
    google::protobuf::io::StringOutputStream stream(&bytes);
    google::protobuf::io::CodedOutputStream coded(&stream);
    coded.SetSerializationDeterministic(true);
    file.SerializeToCodedStream(&coded);
  }
  bytes += ChecksumTrailer(Crc32(bytes));
  return bytes;
}

absl::StatusOr<StyleModel> ParseModelFile(std::string_view std_bytes) {
  // Debian builds abseil with its own string_view type.
  const absl::string_view bytes(std_bytes.data(), std_bytes.size());
  pb::ModelFile file;
  if (bytes.size() > static_cast<size_t>(INT_MAX) ||
      !file.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    return absl::DataLossError(absl::StrCat(
        kLoading, " model file: not a StyleMotion model file or truncated (",
        bytes.size(),
        " bytes do not parse as a stylemotion.model.v1.ModelFile)"));
  }
  RETURN_IF_ERROR(InSection(kLoading, "file", CheckContainer(file, bytes)));

  const absl::StatusOr<Sizes> header = HeaderFromProto(file);
  if (!header.ok()) return InSection(kLoading, "header", header.status());
  const Sizes& sizes = *header;
  StyleModel model;
  model.kind = sizes.kind;
  model.fcrbm.order = static_cast<int>(sizes.order);
  model.fcrbm.binary_visible = sizes.binary_visible;
  if (sizes.kind == ModelKind::kHfcrbm)
    model.bottom.order = static_cast<int>(sizes.bottom_order);
  RETURN_IF_ERROR(
      InSection(kLoading, "tensors", TensorsFromProto(file, sizes, &model)));

  FeaturesFromProto(file.features(), &model.features);
  RETURN_IF_ERROR(
      InSection(kLoading, "skeleton",
                SkeletonFromProto(file.skeleton(), &model.skeleton)));
  model.style_names.assign(file.style_names().begin(),
                           file.style_names().end());
  RETURN_IF_ERROR(
      InSection(kLoading, "seed clips", SeedClipsFromProto(file, &model)));
  model.fps = file.fps();
  model.defaults.gibbs_iterations = file.defaults().gibbs_iterations();
  model.defaults.init_noise = file.defaults().init_noise();
  ProvenanceFromProto(file.provenance(), &model.provenance);

  RETURN_IF_ERROR(ValidateModelImpl(model, kLoading));
  PrepareForGeneration(&model);
  return model;
}

absl::Status WriteModelFile(const StyleModel& model, const std::string& path) {
  RETURN_IF_ERROR(WithPath(path, ValidateModel(model)));
  // Renaming onto a pipe or device would replace it (as root, even
  // /dev/null); a model file is a regular file.
  if (IsSpecialFile(path)) {
    return absl::InvalidArgumentError(absl::StrCat(
        path, ": not a regular file; a model file is written as one"));
  }
  const std::string bytes = SerializeModelFile(model);
  const std::string target = RenameTargetOf(path);  // through a symlink

  static std::atomic<uint64_t> counter{0};
  TempFile temp(absl::StrCat(target, ".tmp.", ::getpid(), ".", counter++));
  temp.fd() = ::open(temp.path().c_str(),
                     O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (temp.fd() < 0) {
    return absl::ErrnoToStatus(
        errno, absl::StrCat(path, ": cannot create temporary file '",
                            temp.path(), "'"));
  }
  RETURN_IF_ERROR(WithPath(path, WriteAll(temp.fd(), bytes, temp.path())));
  if (::fsync(temp.fd()) != 0) {
    return absl::ErrnoToStatus(
        errno, absl::StrCat(path, ": cannot sync '", temp.path(), "'"));
  }
  const int fd = temp.fd();
  temp.fd() = -1;
  if (::close(fd) != 0) {
    return absl::ErrnoToStatus(
        errno, absl::StrCat(path, ": cannot close '", temp.path(), "'"));
  }
  if (std::rename(temp.path().c_str(), target.c_str()) != 0) {
    return absl::ErrnoToStatus(errno, absl::StrCat(path, ": cannot rename '",
                                                   temp.path(), "' onto it"));
  }
  temp.Commit();
  // Best effort: make the rename itself durable.
  const int dir_fd =
      ::open(DirectoryOf(target).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
  return absl::OkStatus();
}

absl::StatusOr<StyleModel> ReadModelFile(const std::string& path) {
  if (path.empty()) {
    return absl::InvalidArgumentError("no model file given (empty path)");
  }
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0)
    return absl::ErrnoToStatus(errno,
                               absl::StrCat(path, ": cannot open model file"));
  std::string bytes;
  absl::Status status;
  struct stat info;
  if (::fstat(fd, &info) != 0) {
    status = absl::ErrnoToStatus(
        errno, absl::StrCat(path, ": cannot stat model file"));
  } else if (S_ISDIR(info.st_mode)) {
    status = absl::InvalidArgumentError(
        absl::StrCat(path, ": is a directory, not a model file"));
  } else if (S_ISREG(info.st_mode) && info.st_size > INT_MAX) {
    // Refused before reading: a sparse 100 GB file must not be allocated.
    status = absl::DataLossError(absl::StrCat(
        path, ": is larger than 2 GiB; not a StyleMotion model file"));
  } else {
    if (S_ISREG(info.st_mode) && info.st_size > 0) bytes.reserve(info.st_size);
    char buffer[1 << 16];
    while (true) {
      const ssize_t n = ::read(fd, buffer, sizeof(buffer));
      if (n < 0) {
        if (errno == EINTR) continue;
        status = absl::ErrnoToStatus(
            errno, absl::StrCat(path, ": cannot read model file"));
        break;
      }
      if (n == 0) break;
      bytes.append(buffer, static_cast<size_t>(n));
      if (bytes.size() > static_cast<size_t>(INT_MAX)) {
        status = absl::DataLossError(absl::StrCat(
            path, ": is larger than 2 GiB; not a StyleMotion model file"));
        break;
      }
    }
  }
  ::close(fd);
  RETURN_IF_ERROR(status);
  absl::StatusOr<StyleModel> model = ParseModelFile(bytes);
  if (!model.ok()) return WithPath(path, model.status());
  return model;
}

absl::StatusOr<std::shared_ptr<const StyleModel>> ReadSharedModelFile(
    const std::string& path) {
  absl::StatusOr<StyleModel> model = ReadModelFile(path);
  if (!model.ok()) return model.status();
  return std::make_shared<const StyleModel>(*std::move(model));
}

}  // namespace stylemotion
