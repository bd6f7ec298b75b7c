#include "models/io/model_checks.h"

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
#include "common/file_util.h"
#include "common/status_macros.h"
#include "google/protobuf/io/coded_stream.h"
#include "google/protobuf/io/zero_copy_stream_impl_lite.h"

namespace stylemotion::model_file_internal {
namespace {

absl::Status CheckPositive(absl::string_view field, int64_t value) {
  if (value >= 1) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat(field, " is ", value, "; must be at least 1"));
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

}  // namespace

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

// Protobuf refuses to parse string fields that are not UTF-8, so they must not
// be written.
absl::Status CheckUtf8(absl::string_view field, const std::string& value) {
  if (IsValidUtf8(value)) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(
      field, " \"", absl::CHexEscape(value), "\" is not valid UTF-8"));
}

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

absl::Status WrongShape(absl::string_view name, const Shape& expected,
                        const Shape& got) {
  return absl::InvalidArgumentError(
      absl::StrCat("tensor '", name, "' has wrong shape; expected ",
                   FormatShape(expected), ", got ", FormatShape(got)));
}

namespace {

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

absl::Status CheckTurnRates(const StyleModel& model) {
  const std::vector<double>& rates = model.turn_degrees_per_second;
  if (rates.empty()) return absl::OkStatus();
  if (rates.size() != model.standing_poses.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("the model has ", rates.size(), " turn rates for ",
                     model.standing_poses.size(),
                     " standing poses; expected one per style"));
  }
  for (size_t s = 0; s < rates.size(); ++s) {
    if (!(rates[s] > 0 && rates[s] <= 360)) {
      return absl::InvalidArgumentError(absl::StrCat("turn_degrees_per_second[",
                                                     s, "] = ", rates[s],
                                                     "; must be in (0, 360]"));
    }
  }
  return absl::OkStatus();
}

absl::Status CheckStyleLocomotion(const StyleModel& model) {
  RETURN_IF_ERROR(CheckTurnRates(model));
  const auto& poses = model.standing_poses;
  if (poses.empty()) return absl::OkStatus();
  if (static_cast<int>(poses.size()) != model.num_styles()) {
    return absl::InvalidArgumentError(
        absl::StrCat("the model has ", poses.size(), " standing poses for ",
                     model.num_styles(), " styles; expected one per style"));
  }
  for (size_t s = 0; s < poses.size(); ++s) {
    const std::string what = absl::StrCat("standing_poses[", s, "]");
    if (static_cast<int>(poses[s].size()) != model.features.channel_count) {
      return absl::InvalidArgumentError(absl::StrCat(
          what, " has ", poses[s].size(), " channels; expected channel_count ",
          model.features.channel_count));
    }
    for (size_t c = 0; c < poses[s].size(); ++c) {
      if (!std::isfinite(poses[s][c]) || std::abs(poses[s][c]) > 1e3) {
        return absl::InvalidArgumentError(
            absl::StrCat(what, " channel ", c, " = ", poses[s][c],
                         "; must be finite and within +-1000"));
      }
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

}  // namespace

absl::Status ValidateModelImpl(const StyleModel& model,
                               absl::string_view verb) {
  const Sizes s = SizesOf(model);
  RETURN_IF_ERROR(InSection(verb, "header", CheckHeader(model, s)));
  RETURN_IF_ERROR(InSection(verb, "tensors", CheckTensors(model, s)));
  RETURN_IF_ERROR(
      InSection(verb, "features", CheckFeatures(model.features, s)));
  RETURN_IF_ERROR(InSection(verb, "styles", CheckStyles(model, s)));
  RETURN_IF_ERROR(InSection(verb, "seed clips", CheckSeedClips(model)));
  RETURN_IF_ERROR(
      InSection(verb, "style locomotion", CheckStyleLocomotion(model)));
  RETURN_IF_ERROR(InSection(verb, "skeleton",
                            CheckSkeleton(model.skeleton, model.features)));
  RETURN_IF_ERROR(
      InSection(verb, "generation settings", CheckGeneration(model)));
  RETURN_IF_ERROR(
      InSection(verb, "provenance", CheckProvenance(model.provenance)));
  return absl::OkStatus();
}

}  // namespace stylemotion::model_file_internal
