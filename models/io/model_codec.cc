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
#include "common/status_macros.h"
#include "google/protobuf/io/coded_stream.h"
#include "google/protobuf/io/zero_copy_stream_impl_lite.h"
#include "models/io/model_checks.h"
#include "models/io/model_file.h"
#include "models/io/model_file.pb.h"

namespace stylemotion {
namespace {

using model_file_internal::CheckFinite;
using model_file_internal::CheckSizes;
using model_file_internal::ForEachTensor;
using model_file_internal::FormatShape;
using model_file_internal::InSection;
using model_file_internal::kLoading;
using model_file_internal::kMaxFileValues;
using model_file_internal::ResizeTo;
using model_file_internal::Shape;
using model_file_internal::ShapeOf;
using model_file_internal::Sizes;
using model_file_internal::SizesOf;
using model_file_internal::ValidateModelImpl;
namespace pb = ::stylemotion::model::v1;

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
  for (size_t style = 0; style < model.standing_poses.size(); ++style) {
    pb::StyleLocomotion* locomotion = file.add_style_locomotion();
    locomotion->set_style(static_cast<int>(style));
    locomotion->mutable_standing_pose()->Add(
        model.standing_poses[style].begin(), model.standing_poses[style].end());
    if (style < model.turn_degrees_per_second.size()) {
      locomotion->set_turn_degrees_per_second(
          model.turn_degrees_per_second[style]);
    }
  }
  file.set_fps(model.fps);
  file.mutable_defaults()->set_gibbs_iterations(
      model.defaults.gibbs_iterations.value());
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

// Sizes and values are checked with the rest (CheckStyleLocomotion); the
// entries must come in style order. Turn rates come with every entry or none.
absl::Status StyleLocomotionFromProto(const pb::ModelFile& file,
                                      StyleModel* model) {
  for (int i = 0; i < file.style_locomotion_size(); ++i) {
    const pb::StyleLocomotion& locomotion = file.style_locomotion(i);
    if (locomotion.style() != i) {
      return absl::InvalidArgumentError(absl::StrCat(
          "style_locomotion[", i, "] is of style ", locomotion.style(),
          "; the entries must come in style order"));
    }
    model->standing_poses.emplace_back(locomotion.standing_pose().begin(),
                                       locomotion.standing_pose().end());
    if (locomotion.turn_degrees_per_second() != 0) {
      model->turn_degrees_per_second.push_back(
          locomotion.turn_degrees_per_second());
    }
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

}  // namespace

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
  RETURN_IF_ERROR(InSection(kLoading, "style locomotion",
                            StyleLocomotionFromProto(file, &model)));
  model.fps = file.fps();
  absl::StatusOr<GibbsCount> gibbs = GibbsCount::Create(
      file.defaults().gibbs_iterations(), "defaults.gibbs_iterations");
  if (!gibbs.ok()) {
    return InSection(kLoading, "generation settings", gibbs.status());
  }
  model.defaults.gibbs_iterations = *gibbs;
  model.defaults.init_noise = file.defaults().init_noise();
  ProvenanceFromProto(file.provenance(), &model.provenance);

  RETURN_IF_ERROR(ValidateModelImpl(model, kLoading));
  PrepareForGeneration(&model);
  return model;
}

}  // namespace stylemotion
