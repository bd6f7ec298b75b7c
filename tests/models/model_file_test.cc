#include "models/io/model_file.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "google/protobuf/stubs/logging.h"
#include "gtest/gtest.h"
#include "models/io/model_file.pb.h"
#include "models/model/model.h"

namespace stylemotion {
namespace {

namespace fs = std::filesystem;
namespace pb = ::stylemotion::model::v1;

using ::testing::HasSubstr;
using ::testing::StartsWith;

// absl::Status::message() is abseil's own string_view on Debian; gmock wants a
// string.
std::string Message(const absl::Status& status) {
  return std::string(status.message());
}

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();

// ---------------------------------------------------------------------------------
// A small random model: 9 pose channels (2 bones), 7 of them kept.

Matrix RandomMatrix(int rows, int cols, std::mt19937* rng) {
  std::uniform_real_distribution<float> dist(-1.0f, 1.0f);
  return Matrix::NullaryExpr(rows, cols, [&] { return dist(*rng); });
}

Vector RandomVector(int size, std::mt19937* rng) {
  std::uniform_real_distribution<float> dist(-1.0f, 1.0f);
  return Vector::NullaryExpr(size, [&] { return dist(*rng); });
}

FcrbmWeights RandomFcrbm(int visible, bool binary_visible, std::mt19937* rng) {
  const int hidden = 5, factors = 4, features = 3, labels = 2, order = 2;
  FcrbmWeights w;
  w.order = order;
  w.binary_visible = binary_visible;
  w.visible_factors = RandomMatrix(visible, factors, rng);
  w.hidden_factors = RandomMatrix(hidden, factors, rng);
  w.feature_factors = RandomMatrix(features, factors, rng);
  w.past_factors_a = RandomMatrix(order * visible, factors, rng);
  w.visible_factors_a = RandomMatrix(visible, factors, rng);
  w.past_factors_b = RandomMatrix(order * visible, factors, rng);
  w.hidden_factors_b = RandomMatrix(hidden, factors, rng);
  w.label_features = RandomMatrix(labels, features, rng);
  w.visible_bias = RandomVector(visible, rng);
  w.hidden_bias = RandomVector(hidden, rng);
  return w;
}

StyleModel MakeModel(ModelKind kind, bool reduced_bottom = true,
                     uint32_t seed = 7) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> dist(-1.0, 1.0);
  constexpr int kChannels = 9;
  constexpr int kVisible = 7;

  StyleModel model;
  model.kind = kind;
  if (kind == ModelKind::kHfcrbm) {
    const int bottom_hidden = 6, order = 2;
    CrbmWeights& b = model.bottom;
    b.order = order;
    b.visible_hidden = RandomMatrix(bottom_hidden, kVisible, &rng);
    b.past_to_hidden = RandomMatrix(bottom_hidden, order * kVisible, &rng);
    if (!reduced_bottom)
      b.past_to_visible = RandomMatrix(kVisible, order * kVisible, &rng);
    b.visible_bias = RandomVector(kVisible, &rng);
    b.hidden_bias = RandomVector(bottom_hidden, &rng);
    model.fcrbm = RandomFcrbm(bottom_hidden, /*binary_visible=*/true, &rng);
  } else {
    model.fcrbm = RandomFcrbm(kVisible, /*binary_visible=*/false, &rng);
  }

  FeatureSpec& spec = model.features;
  spec.channel_count = kChannels;
  spec.kept_channels = {0, 1, 2, 4, 5, 7, 8};
  spec.mean = RandomVector(kVisible, &rng);
  spec.stddev = RandomVector(kVisible, &rng).cwiseAbs().array() + 0.5f;
  for (int c = 0; c < kChannels; ++c) spec.fill_values.push_back(dist(rng));

  mocap::Skeleton& sk = model.skeleton;
  sk.name = "tiny";
  sk.length_to_metres = 0.0254 / 0.45;
  sk.root_position = Vec3(dist(rng), dist(rng), dist(rng));
  sk.root_orientation_deg =
      Vec3(10 * dist(rng), 10 * dist(rng), 10 * dist(rng));
  mocap::Bone root;
  root.name = "root";
  root.dofs = {mocap::DofKind::kTx, mocap::DofKind::kTy, mocap::DofKind::kTz,
               mocap::DofKind::kRx, mocap::DofKind::kRy, mocap::DofKind::kRz};
  mocap::Bone femur;
  femur.name = "lfemur";
  femur.parent = 0;
  femur.bone_vector = Vec3(dist(rng), dist(rng), dist(rng));
  femur.axis =
      Eigen::AngleAxisd(dist(rng), Vec3(dist(rng), dist(rng), 1).normalized())
          .toRotationMatrix();
  femur.dofs = {mocap::DofKind::kRx, mocap::DofKind::kRz};
  femur.limits = {{-160.0, 20.0}, {-70.0, 60.0}};
  sk.bones = {root, femur};

  model.style_names = {"march", "walk"};
  const int frames = model.seed_frames() + 1;
  model.seed_clips = {
      {"march_seed", 0, RandomMatrix(frames, kVisible, &rng)},
      {"walk_seed", 1, RandomMatrix(frames + 2, kVisible, &rng)}};
  model.standing_poses = {std::vector<double>(kChannels, 0.25),
                          std::vector<double>(kChannels, -0.5)};
  model.turn_degrees_per_second = {68, 60};
  model.fps = 30;
  model.defaults = {*GibbsCount::Create(50, "test"), 0.1f};

  Provenance& p = model.provenance;
  p.trainer_command = "stylemotion_train --model=hfcrbm --epochs=2";
  p.created_utc = "2024-05-01T12:00:00Z";
  p.training_seconds = 12.375;
  p.data_files = {"105_19.amc sha1=abc style=march",
                  "105_32.amc sha1=def style=walk"};
  p.hyperparameters = {
      {"learning_rate", "0.001"}, {"epochs", "2"}, {"momentum", "0.9"}};
  p.bottom_curve = {3.5, 2.25, 1.125};
  p.top_curve = {0.5, 0.25};
  p.data_treatment = "standing frames dropped; turns kept";
  return model;
}

// ---------------------------------------------------------------------------------
// Comparisons.

template <typename A, typename B>
void ExpectBitIdentical(const A& a, const B& b, const std::string& what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  if (a.size() == 0) return;
  EXPECT_EQ(std::memcmp(a.data(), b.data(), sizeof(*a.data()) * a.size()), 0)
      << what;
}

void ExpectSameModel(const StyleModel& a, const StyleModel& b) {
  EXPECT_EQ(a.kind, b.kind);
  const FcrbmWeights& f = a.fcrbm;
  const FcrbmWeights& g = b.fcrbm;
  EXPECT_EQ(f.order, g.order);
  EXPECT_EQ(f.binary_visible, g.binary_visible);
  ExpectBitIdentical(f.visible_factors, g.visible_factors, "visible_factors");
  ExpectBitIdentical(f.hidden_factors, g.hidden_factors, "hidden_factors");
  ExpectBitIdentical(f.feature_factors, g.feature_factors, "feature_factors");
  ExpectBitIdentical(f.past_factors_a, g.past_factors_a, "past_factors_a");
  ExpectBitIdentical(f.visible_factors_a, g.visible_factors_a,
                     "visible_factors_a");
  ExpectBitIdentical(f.past_factors_b, g.past_factors_b, "past_factors_b");
  ExpectBitIdentical(f.hidden_factors_b, g.hidden_factors_b,
                     "hidden_factors_b");
  ExpectBitIdentical(f.label_features, g.label_features, "label_features");
  ExpectBitIdentical(f.visible_bias, g.visible_bias, "visible_bias");
  ExpectBitIdentical(f.hidden_bias, g.hidden_bias, "hidden_bias");
  EXPECT_EQ(a.bottom.order, b.bottom.order);
  ExpectBitIdentical(a.bottom.visible_hidden, b.bottom.visible_hidden,
                     "bottom.visible_hidden");
  ExpectBitIdentical(a.bottom.past_to_hidden, b.bottom.past_to_hidden,
                     "bottom.past_to_hidden");
  ExpectBitIdentical(a.bottom.past_to_visible, b.bottom.past_to_visible,
                     "bottom.past_to_visible");
  ExpectBitIdentical(a.bottom.visible_bias, b.bottom.visible_bias,
                     "bottom.visible_bias");
  ExpectBitIdentical(a.bottom.hidden_bias, b.bottom.hidden_bias,
                     "bottom.hidden_bias");

  EXPECT_EQ(a.features.channel_count, b.features.channel_count);
  EXPECT_EQ(a.features.kept_channels, b.features.kept_channels);
  ExpectBitIdentical(a.features.mean, b.features.mean, "mean");
  ExpectBitIdentical(a.features.stddev, b.features.stddev, "stddev");
  EXPECT_EQ(a.features.fill_values, b.features.fill_values);

  const mocap::Skeleton& s = a.skeleton;
  const mocap::Skeleton& t = b.skeleton;
  EXPECT_EQ(s.name, t.name);
  EXPECT_EQ(s.length_to_metres, t.length_to_metres);
  EXPECT_EQ(s.root_position, t.root_position);
  EXPECT_EQ(s.root_orientation_deg, t.root_orientation_deg);
  ASSERT_EQ(s.num_bones(), t.num_bones());
  for (int i = 0; i < s.num_bones(); ++i) {
    EXPECT_EQ(s.bones[i].name, t.bones[i].name);
    EXPECT_EQ(s.bones[i].parent, t.bones[i].parent);
    EXPECT_EQ(s.bones[i].bone_vector, t.bones[i].bone_vector);
    EXPECT_EQ(s.bones[i].axis, t.bones[i].axis);
    EXPECT_EQ(s.bones[i].dofs, t.bones[i].dofs);
    EXPECT_EQ(s.bones[i].limits, t.bones[i].limits);
  }

  EXPECT_EQ(a.style_names, b.style_names);
  ASSERT_EQ(a.seed_clips.size(), b.seed_clips.size());
  for (size_t i = 0; i < a.seed_clips.size(); ++i) {
    EXPECT_EQ(a.seed_clips[i].name, b.seed_clips[i].name);
    EXPECT_EQ(a.seed_clips[i].style, b.seed_clips[i].style);
    ExpectBitIdentical(a.seed_clips[i].frames, b.seed_clips[i].frames,
                       "seed frames");
  }
  EXPECT_EQ(a.standing_poses, b.standing_poses);
  EXPECT_EQ(a.turn_degrees_per_second, b.turn_degrees_per_second);
  EXPECT_EQ(a.fps, b.fps);
  EXPECT_EQ(a.defaults.gibbs_iterations.value(),
            b.defaults.gibbs_iterations.value());
  EXPECT_EQ(a.defaults.init_noise, b.defaults.init_noise);

  const Provenance& p = a.provenance;
  const Provenance& q = b.provenance;
  EXPECT_EQ(p.trainer_command, q.trainer_command);
  EXPECT_EQ(p.created_utc, q.created_utc);
  EXPECT_EQ(p.training_seconds, q.training_seconds);
  EXPECT_EQ(p.data_files, q.data_files);
  EXPECT_EQ(p.hyperparameters, q.hyperparameters);
  EXPECT_EQ(p.bottom_curve, q.bottom_curve);
  EXPECT_EQ(p.top_curve, q.top_curve);
  EXPECT_EQ(p.data_treatment, q.data_treatment);
}

// ---------------------------------------------------------------------------------
// Editing file bytes through the proto.

// CRC-32 as zlib computes it, bit by bit (independent of the library's table).
uint32_t ReferenceCrc32(const std::string& data) {
  uint32_t crc = 0xFFFFFFFFu;
  for (const char byte : data) {
    crc ^= static_cast<unsigned char>(byte);
    for (int k = 0; k < 8; ++k)
      crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1)));
  }
  return ~crc;
}

pb::ModelFile ToProto(const std::string& bytes) {
  pb::ModelFile file;
  EXPECT_TRUE(file.ParseFromString(bytes));
  return file;
}

// File bytes for an edited proto, with a correct checksum trailer.
std::string Seal(pb::ModelFile file) {
  file.clear_checksum();
  std::string bytes = file.SerializeAsString();
  const uint32_t crc = ReferenceCrc32(bytes);
  bytes += "\xC5\x3E";  // tag of field 1000, wire type fixed32
  for (int i = 0; i < 4; ++i)
    bytes.push_back(static_cast<char>((crc >> (8 * i)) & 0xFF));
  return bytes;
}

pb::Tensor* FindTensor(pb::ModelFile* file, const std::string& name) {
  for (pb::Tensor& tensor : *file->mutable_tensors()) {
    if (tensor.name() == name) return &tensor;
  }
  ADD_FAILURE() << "no tensor " << name;
  return nullptr;
}

absl::Status ParseStatus(const std::string& bytes) {
  return ParseModelFile(bytes).status();
}

// Both ValidateModel and loading the serialized model reject `model` in
// `section` with a message containing `message`.
void ExpectRejected(const StyleModel& model, const std::string& section,
                    const std::string& message) {
  const absl::Status validated = ValidateModel(model);
  EXPECT_EQ(validated.code(), absl::StatusCode::kInvalidArgument) << validated;
  EXPECT_THAT(Message(validated),
              StartsWith(absl::StrCat("invalid model ", section, ": ")));
  EXPECT_THAT(Message(validated), HasSubstr(message));
  const absl::Status loaded = ParseStatus(SerializeModelFile(model));
  EXPECT_EQ(loaded.code(), absl::StatusCode::kInvalidArgument) << loaded;
  EXPECT_THAT(Message(loaded),
              StartsWith(absl::StrCat("error loading model ", section, ": ")));
  EXPECT_THAT(Message(loaded), HasSubstr(message));
}

std::string TempPath(const std::string& name) {
  return (fs::path(::testing::TempDir()) / name).string();
}

// A fresh, empty directory under the test temp dir.
fs::path FreshDir(const std::string& name) {
  const fs::path dir =
      fs::path(::testing::TempDir()) / ("model_file_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<std::string> DirEntries(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) {
    names.push_back(entry.path().filename().string());
  }
  return names;
}

// ---------------------------------------------------------------------------------
// Round trips.

TEST(ModelFileTest, TheTestModelsAreValid) {
  EXPECT_TRUE(ValidateModel(MakeModel(ModelKind::kFcrbm)).ok())
      << ValidateModel(MakeModel(ModelKind::kFcrbm));
  EXPECT_TRUE(ValidateModel(MakeModel(ModelKind::kHfcrbm)).ok())
      << ValidateModel(MakeModel(ModelKind::kHfcrbm));
}

TEST(ModelFileTest, AnFcrbmModelRoundTripsBitForBit) {
  const StyleModel model = MakeModel(ModelKind::kFcrbm);
  const absl::StatusOr<StyleModel> loaded =
      ParseModelFile(SerializeModelFile(model));
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  ExpectSameModel(model, *loaded);
}

TEST(ModelFileTest, AnHfcrbmModelRoundTripsBitForBit) {
  const StyleModel model = MakeModel(ModelKind::kHfcrbm);
  const absl::StatusOr<StyleModel> loaded =
      ParseModelFile(SerializeModelFile(model));
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  ExpectSameModel(model, *loaded);
  EXPECT_TRUE(loaded->bottom.reduced());
}

TEST(ModelFileTest, AnHfcrbmWithAFullBottomCrbmRoundTripsBitForBit) {
  const StyleModel model =
      MakeModel(ModelKind::kHfcrbm, /*reduced_bottom=*/false);
  const absl::StatusOr<StyleModel> loaded =
      ParseModelFile(SerializeModelFile(model));
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  ExpectSameModel(model, *loaded);
  EXPECT_FALSE(loaded->bottom.reduced());
}

TEST(ModelFileTest, WrittenFilesReadBackBitForBitAndLeaveNoTempFiles) {
  const fs::path dir = FreshDir("round_trip");
  const std::string path = (dir / "model.smm").string();
  for (const ModelKind kind : {ModelKind::kFcrbm, ModelKind::kHfcrbm}) {
    const StyleModel model = MakeModel(kind);
    ASSERT_TRUE(WriteModelFile(model, path).ok());
    const absl::StatusOr<StyleModel> loaded = ReadModelFile(path);
    ASSERT_TRUE(loaded.ok()) << loaded.status();
    ExpectSameModel(model, *loaded);
    EXPECT_THAT(DirEntries(dir), ::testing::ElementsAre("model.smm"));
  }
}

TEST(ModelFileTest, SerializationIsDeterministic) {
  EXPECT_EQ(SerializeModelFile(MakeModel(ModelKind::kHfcrbm)),
            SerializeModelFile(MakeModel(ModelKind::kHfcrbm)));
}

TEST(ModelFileTest, TheFileStartsWithTheMagicAndEndsWithAZlibCrc32) {
  const std::string bytes = SerializeModelFile(MakeModel(ModelKind::kFcrbm));
  EXPECT_NE(bytes.find(kModelFileMagic), std::string::npos);
  ASSERT_GT(bytes.size(), 6u);
  const std::string payload = bytes.substr(0, bytes.size() - 6);
  EXPECT_EQ(bytes.substr(bytes.size() - 6, 2),
            "\xC5\x3E");  // field 1000, fixed32
  EXPECT_EQ(ToProto(bytes).checksum(), ReferenceCrc32(payload));
}

// ---------------------------------------------------------------------------------
// Container layer.

TEST(ModelFileTest, ATruncatedFileIsRejectedAtEveryCutPoint) {
  // Protobuf logs every invalid UTF-8 string it meets; the statuses say enough.
  const google::protobuf::LogSilencer quiet;
  const std::string bytes = SerializeModelFile(MakeModel(ModelKind::kHfcrbm));
  for (size_t cut = 0; cut < bytes.size(); ++cut) {
    const absl::Status status = ParseStatus(bytes.substr(0, cut));
    ASSERT_FALSE(status.ok()) << "cut at " << cut << " of " << bytes.size();
    EXPECT_TRUE(status.code() == absl::StatusCode::kDataLoss ||
                status.code() == absl::StatusCode::kInvalidArgument)
        << status;
  }
  EXPECT_EQ(ParseStatus(bytes.substr(0, bytes.size() / 2)).code(),
            absl::StatusCode::kDataLoss);
}

TEST(ModelFileTest, AFileWithAnyFlippedByteIsRejectedWithoutCrashing) {
  // Protobuf logs every invalid UTF-8 string it meets; the statuses say enough.
  const google::protobuf::LogSilencer quiet;
  const std::string bytes = SerializeModelFile(MakeModel(ModelKind::kFcrbm));
  for (size_t i = 0; i < bytes.size(); ++i) {
    for (const unsigned char mask : {0x01, 0x80, 0xFF}) {
      std::string corrupted = bytes;
      corrupted[i] = static_cast<char>(corrupted[i] ^ mask);
      ASSERT_FALSE(ParseStatus(corrupted).ok())
          << "byte " << i << " mask " << int{mask};
    }
  }
}

TEST(ModelFileTest, BytesThatAreNotAProtobufAreDataLoss) {
  const absl::Status status =
      ParseStatus("hello, this is not a model\xff\xff\xff");
  EXPECT_EQ(status.code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(Message(status),
              HasSubstr("not a StyleMotion model file or truncated"));
}

TEST(ModelFileTest, AFileWithTheWrongMagicIsRejected) {
  pb::ModelFile file =
      ToProto(SerializeModelFile(MakeModel(ModelKind::kFcrbm)));
  file.set_magic("GGUF");
  const absl::Status status = ParseStatus(Seal(file));
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(Message(status),
              StartsWith("error loading model file: magic is \"GGUF\""));
}

TEST(ModelFileTest, AFileFromANewerFormatVersionIsRejected) {
  pb::ModelFile file =
      ToProto(SerializeModelFile(MakeModel(ModelKind::kFcrbm)));
  file.set_format_version(2);
  const absl::Status status = ParseStatus(Seal(file));
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(
      Message(status),
      HasSubstr("model file is version 2 but this build reads up to 1"));
}

TEST(ModelFileTest, AFileWithAWrongChecksumIsDataLoss) {
  std::string bytes = SerializeModelFile(MakeModel(ModelKind::kFcrbm));
  bytes.back() = static_cast<char>(bytes.back() ^ 0x10);
  const absl::Status status = ParseStatus(bytes);
  EXPECT_EQ(status.code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(Message(status),
              StartsWith("error loading model file: checksum is"));
}

// ---------------------------------------------------------------------------------
// Header and tensor layers.

TEST(ModelFileTest, AZeroSizeInTheHeaderIsRejected) {
  pb::ModelFile file =
      ToProto(SerializeModelFile(MakeModel(ModelKind::kFcrbm)));
  file.mutable_fcrbm()->set_num_factors(0);
  EXPECT_THAT(
      Message(ParseStatus(Seal(file))),
      StartsWith(
          "error loading model header: fcrbm.num_factors is 0; must be at "
          "least 1"));
}

TEST(ModelFileTest, AnHfcrbmWithoutABottomHeaderIsRejected) {
  pb::ModelFile file =
      ToProto(SerializeModelFile(MakeModel(ModelKind::kHfcrbm)));
  file.clear_bottom();
  EXPECT_THAT(
      Message(ParseStatus(Seal(file))),
      StartsWith("error loading model header: bottom header is missing"));
}

TEST(ModelFileTest, AnHfcrbmTopLayerMustSeeTheBottomHiddenUnits) {
  StyleModel model = MakeModel(ModelKind::kHfcrbm);
  model.bottom.visible_hidden = Matrix::Zero(4, 7);
  ExpectRejected(model, "header",
                 "top fcrbm.num_visible is 6 but bottom.num_hidden is 4");
}

TEST(ModelFileTest, AnHfcrbmTopLayerMustHaveBinaryVisibleUnits) {
  StyleModel model = MakeModel(ModelKind::kHfcrbm);
  model.fcrbm.binary_visible = false;
  ExpectRejected(model, "header", "fcrbm.binary_visible is false");
}

TEST(ModelFileTest, AnFcrbmModelMustNotCarryABottomLayer) {
  StyleModel model = MakeModel(ModelKind::kFcrbm);
  model.bottom = MakeModel(ModelKind::kHfcrbm).bottom;
  const absl::Status status = ValidateModel(model);
  EXPECT_THAT(Message(status),
              StartsWith("invalid model header: kind is fcrbm but the bottom "
                         "layer is not empty"));
}

TEST(ModelFileTest, AMissingTensorIsRejected) {
  pb::ModelFile file =
      ToProto(SerializeModelFile(MakeModel(ModelKind::kFcrbm)));
  auto* tensors = file.mutable_tensors();
  tensors->erase(tensors->begin() + 5);  // past_factors_b
  EXPECT_EQ(Message(ParseStatus(Seal(file))),
            "error loading model tensors: tensor 'past_factors_b' is missing");
}

TEST(ModelFileTest, AMissingBottomTensorIsRejected) {
  pb::ModelFile file =
      ToProto(SerializeModelFile(MakeModel(ModelKind::kHfcrbm)));
  file.mutable_tensors()->RemoveLast();  // bottom.hidden_bias
  EXPECT_EQ(
      Message(ParseStatus(Seal(file))),
      "error loading model tensors: tensor 'bottom.hidden_bias' is missing");
}

TEST(ModelFileTest, ADuplicateTensorIsRejected) {
  pb::ModelFile file =
      ToProto(SerializeModelFile(MakeModel(ModelKind::kFcrbm)));
  *file.add_tensors() = file.tensors(2);
  EXPECT_EQ(Message(ParseStatus(Seal(file))),
            "error loading model tensors: tensor 'feature_factors' appears "
            "more than once");
}

TEST(ModelFileTest, AnUnknownTensorIsRejected) {
  pb::ModelFile file =
      ToProto(SerializeModelFile(MakeModel(ModelKind::kFcrbm)));
  pb::Tensor* extra = file.add_tensors();
  extra->set_name("bottom.visible_hidden");
  EXPECT_EQ(Message(ParseStatus(Seal(file))),
            "error loading model tensors: unknown tensor "
            "'bottom.visible_hidden' for kind fcrbm");
}

TEST(ModelFileTest, ATensorWithTheWrongShapeIsRejected) {
  pb::ModelFile file =
      ToProto(SerializeModelFile(MakeModel(ModelKind::kFcrbm)));
  pb::Tensor* tensor = FindTensor(&file, "past_factors_a");
  ASSERT_NE(tensor, nullptr);
  tensor->set_shape(0, 4);
  tensor->set_shape(1, 14);
  EXPECT_EQ(Message(ParseStatus(Seal(file))),
            "error loading model tensors: tensor 'past_factors_a' has wrong "
            "shape; expected "
            "[14, 4], got [4, 14]");
}

TEST(ModelFileTest, AWeightMatrixOfTheWrongShapeInMemoryIsRejected) {
  StyleModel model = MakeModel(ModelKind::kFcrbm);
  model.fcrbm.past_factors_a = Matrix::Zero(12, 4);
  ExpectRejected(
      model, "tensors",
      "tensor 'past_factors_a' has wrong shape; expected [14, 4], got [12, 4]");
}

TEST(ModelFileTest, ATensorWithTooFewValuesIsRejected) {
  pb::ModelFile file =
      ToProto(SerializeModelFile(MakeModel(ModelKind::kFcrbm)));
  pb::Tensor* tensor = FindTensor(&file, "hidden_bias");
  ASSERT_NE(tensor, nullptr);
  tensor->mutable_values()->RemoveLast();
  EXPECT_EQ(Message(ParseStatus(Seal(file))),
            "error loading model tensors: tensor 'hidden_bias' has 4 values "
            "but its shape [5] "
            "needs 5");
}

TEST(ModelFileTest, ANanInAWeightIsRejected) {
  pb::ModelFile file =
      ToProto(SerializeModelFile(MakeModel(ModelKind::kFcrbm)));
  pb::Tensor* tensor = FindTensor(&file, "hidden_factors");
  ASSERT_NE(tensor, nullptr);
  tensor->set_values(3, kNan);
  EXPECT_THAT(
      Message(ParseStatus(Seal(file))),
      StartsWith("error loading model tensors: tensor 'hidden_factors' has a "
                 "non-finite value at index 3"));

  StyleModel model = MakeModel(ModelKind::kHfcrbm);
  model.bottom.past_to_hidden(1, 2) = std::numeric_limits<float>::infinity();
  ExpectRejected(
      model, "tensors",
      "tensor 'bottom.past_to_hidden' has a non-finite value at index 16");
}

// ---------------------------------------------------------------------------------
// Context layer.

TEST(ModelFileTest, AStyleCountThatDiffersFromTheLabelCountIsRejected) {
  StyleModel model = MakeModel(ModelKind::kFcrbm);
  model.style_names.push_back("jog");
  ExpectRejected(
      model, "styles",
      "there are 3 style_names but fcrbm.num_labels is 2; they must be equal");
}

TEST(ModelFileTest, DuplicateStyleNamesAreRejected) {
  StyleModel model = MakeModel(ModelKind::kFcrbm);
  model.style_names[1] = "march";
  ExpectRejected(model, "styles",
                 "style_names[1] 'march' duplicates style_names[0]");
}

TEST(ModelFileTest, StyleLocomotionMustFitTheStylesAndChannels) {
  StyleModel model = MakeModel(ModelKind::kFcrbm);
  model.standing_poses.pop_back();
  model.turn_degrees_per_second.pop_back();
  ExpectRejected(model, "style locomotion",
                 "1 standing poses for 2 styles; expected one per style");
  model = MakeModel(ModelKind::kFcrbm);
  model.standing_poses[1].pop_back();
  ExpectRejected(model, "style locomotion",
                 "standing_poses[1] has 8 channels; expected channel_count 9");
  model = MakeModel(ModelKind::kFcrbm);
  model.standing_poses[0][3] = kNan;
  ExpectRejected(model, "style locomotion", "standing_poses[0] channel 3");
  model = MakeModel(ModelKind::kFcrbm);
  model.turn_degrees_per_second[1] = 400;
  ExpectRejected(model, "style locomotion",
                 "turn_degrees_per_second[1] = 400; must be in (0, 360]");
  // A model without any (trained before stops were served) is valid.
  model = MakeModel(ModelKind::kFcrbm);
  model.standing_poses.clear();
  model.turn_degrees_per_second.clear();
  EXPECT_TRUE(ValidateModel(model).ok()) << ValidateModel(model);
}

TEST(ModelFileTest, ASeedClipWithAnInvalidStyleIsRejected) {
  StyleModel model = MakeModel(ModelKind::kFcrbm);
  model.seed_clips[1].style = 2;
  ExpectRejected(model, "seed clips",
                 "seed clip 'walk_seed' has style 2; must be in [0, 2)");
}

TEST(ModelFileTest, ASeedClipShorterThanTheSeedFramesIsRejected) {
  StyleModel model = MakeModel(ModelKind::kHfcrbm);
  model.seed_clips[0].frames.conservativeResize(3, Eigen::NoChange);
  ExpectRejected(model, "seed clips",
                 "seed clip 'march_seed' has 3 frames; the model needs at "
                 "least seed_frames() 4");
}

TEST(ModelFileTest, ASeedClipOfTheWrongWidthIsRejected) {
  StyleModel model = MakeModel(ModelKind::kFcrbm);
  model.seed_clips[0].frames = Matrix::Zero(5, 6);
  ExpectRejected(
      model, "seed clips",
      "seed clip 'march_seed' frames have 6 columns; expected num_features 7");
}

TEST(ModelFileTest, ASeedClipWithANanIsRejected) {
  StyleModel model = MakeModel(ModelKind::kFcrbm);
  model.seed_clips[1].frames(0, 1) = kNan;
  ExpectRejected(
      model, "seed clips",
      "seed clip 'walk_seed' frames has a non-finite value at index 1");
}

TEST(ModelFileTest, FeaturesMustMatchTheVisibleLayer) {
  StyleModel model = MakeModel(ModelKind::kHfcrbm);
  model.features.kept_channels.pop_back();
  ExpectRejected(model, "features",
                 "kept_channels has 6 channels but bottom.num_visible is 7; "
                 "they must be equal");
}

TEST(ModelFileTest, KeptChannelsMustBeStrictlyAscending) {
  StyleModel model = MakeModel(ModelKind::kFcrbm);
  model.features.kept_channels[3] = 2;
  ExpectRejected(
      model, "features",
      "kept_channels[3] is 2 after kept_channels[2] 2; kept_channels must be "
      "strictly ascending");
}

TEST(ModelFileTest, KeptChannelsMustBeBelowTheChannelCount) {
  StyleModel model = MakeModel(ModelKind::kFcrbm);
  model.features.kept_channels.back() = 9;
  ExpectRejected(model, "features",
                 "kept_channels[6] is 9; must be in [0, channel_count 9)");
}

TEST(ModelFileTest, AZeroStddevIsRejected) {
  StyleModel model = MakeModel(ModelKind::kFcrbm);
  model.features.stddev[4] = 0;
  ExpectRejected(model, "features",
                 "stddev[4] is 0; must be positive and finite");
}

TEST(ModelFileTest, FillValuesMustCoverEveryChannel) {
  StyleModel model = MakeModel(ModelKind::kFcrbm);
  model.features.fill_values.pop_back();
  ExpectRejected(
      model, "features",
      "fill_values has 8 values; expected one per channel, channel_count 9");
}

TEST(ModelFileTest,
     ASkeletonWhosePoseSizeDiffersFromTheChannelCountIsRejected) {
  StyleModel model = MakeModel(ModelKind::kFcrbm);
  model.skeleton.bones.push_back(model.skeleton.bones[1]);
  model.skeleton.bones.back().name = "ltibia";
  ExpectRejected(
      model, "skeleton",
      "pose_size() is 12 (3 + 3 * 3 bones) but features.channel_count is 9");
}

TEST(ModelFileTest, ABoneWhoseParentComesAfterItIsRejected) {
  StyleModel model = MakeModel(ModelKind::kFcrbm);
  model.skeleton.bones[1].parent = 1;
  ExpectRejected(model, "skeleton",
                 "bone 1 'lfemur' has parent 1; must be in [0, 1)");
}

// The field checks a file of any origin goes through, one corruption each: the
// message names the section and what is wrong, on validation and on loading.
TEST(ModelFileTest, EveryFieldCheckNamesWhatIsWrong) {
  struct Case {
    std::function<void(StyleModel*)> edit;
    std::string section;
    std::string message;
  };
  for (const Case& c : std::vector<Case>{
           {[](StyleModel* m) { m->fcrbm.binary_visible = true; }, "header",
            "fcrbm.binary_visible is true; an FCRBM model has Gaussian "
            "visible units"},
           {[](StyleModel* m) { m->features.mean.conservativeResize(6); },
            "features", "mean has 6 values; expected one per kept channel, 7"},
           {[](StyleModel* m) { m->features.stddev.conservativeResize(6); },
            "features",
            "stddev has 6 values; expected one per kept channel, 7"},
           {[](StyleModel* m) { m->features.mean[2] = kNan; }, "features",
            "mean has a non-finite value at index 2"},
           {[](StyleModel* m) { m->style_names[1] = ""; }, "styles",
            "style_names[1] is empty"},
           {[](StyleModel* m) { m->seed_clips[1].name = ""; }, "seed clips",
            "seed_clips[1] has an empty name"},
           {[](StyleModel* m) {
              m->seed_clips[1].name = m->seed_clips[0].name;
            },
            "seed clips", "seed clip name 'march_seed' appears more than once"},
           {[](StyleModel* m) { m->skeleton.length_to_metres = 0; }, "skeleton",
            "length_to_metres is 0; must be positive and finite"},
           {[](StyleModel* m) { m->skeleton.root_position.y() = kNan; },
            "skeleton", "root_position has a non-finite value at index 1"},
           {[](StyleModel* m) { m->skeleton.bones[1].name = ""; }, "skeleton",
            "bone 1 has an empty name"},
           {[](StyleModel* m) { m->skeleton.bones[1].name = "root"; },
            "skeleton", "bone 1 'root' has the same name as bone 0"},
           {[](StyleModel* m) { m->skeleton.bones[0].parent = 0; }, "skeleton",
            "bone 0 'root' is the root but has parent 0; must be -1"},
       }) {
    StyleModel model = MakeModel(ModelKind::kFcrbm);
    c.edit(&model);
    SCOPED_TRACE(c.message);
    ExpectRejected(model, c.section, c.message);
  }
}

// Names that are not UTF-8 (an overlong '/' here) fail validation, so such a
// model is never written; protobuf refuses such a file when it is read.
TEST(ModelFileTest, NamesThatAreNotUtf8AreRejected) {
  StyleModel model = MakeModel(ModelKind::kFcrbm);
  model.style_names[1] = "walk\xc0\xaf";
  EXPECT_THAT(Message(ValidateModel(model)), HasSubstr("style_names[1]"));
  EXPECT_FALSE(ParseStatus(SerializeModelFile(model)).ok());
  model = MakeModel(ModelKind::kFcrbm);
  model.seed_clips[1].name = "\xff";
  EXPECT_THAT(Message(ValidateModel(model)), HasSubstr("seed_clips[1].name"));
  EXPECT_FALSE(ParseStatus(SerializeModelFile(model)).ok());
}

TEST(ModelFileTest, ASkeletonWithoutBonesIsRejected) {
  StyleModel model = MakeModel(ModelKind::kFcrbm);
  model.skeleton.bones.clear();
  ExpectRejected(model, "skeleton", "skeleton has no bones");
}

TEST(ModelFileTest, ABoneAxisWithTheWrongSizeIsRejected) {
  pb::ModelFile file =
      ToProto(SerializeModelFile(MakeModel(ModelKind::kFcrbm)));
  file.mutable_skeleton()->mutable_bones(1)->mutable_axis()->RemoveLast();
  EXPECT_EQ(Message(ParseStatus(Seal(file))),
            "error loading model skeleton: bone 1 'lfemur' axis has 8 values; "
            "expected 9 "
            "(3x3 row-major)");
}

// What the ASF parser guarantees holds for a skeleton from a file too.
TEST(ModelFileTest, BoneAxesDofsAndLimitsMustBeWhatAnAsfCouldGive) {
  StyleModel model = MakeModel(ModelKind::kFcrbm);
  model.skeleton.bones[1].axis = Mat3::Zero();
  EXPECT_THAT(Message(ValidateModel(model)),
              HasSubstr("bone 1 'lfemur' axis is not a rotation matrix"));
  model = MakeModel(ModelKind::kFcrbm);
  model.skeleton.bones[1].dofs = {mocap::DofKind::kRx, mocap::DofKind::kRx};
  EXPECT_THAT(Message(ValidateModel(model)),
              HasSubstr("lists a degree of freedom twice"));
  model = MakeModel(ModelKind::kFcrbm);
  model.skeleton.bones[1].limits.pop_back();
  EXPECT_THAT(Message(ValidateModel(model)),
              HasSubstr("has 1 limits for 2 rotational degrees of freedom"));
  model = MakeModel(ModelKind::kFcrbm);
  model.skeleton.bones[1].limits[0] = {20.0, -160.0};
  EXPECT_THAT(Message(ValidateModel(model)),
              HasSubstr("need finite min <= max"));
}

TEST(ModelFileTest, AnUnknownDofIsRejected) {
  pb::ModelFile file =
      ToProto(SerializeModelFile(MakeModel(ModelKind::kFcrbm)));
  file.mutable_skeleton()->mutable_bones(1)->set_dofs(
      0, static_cast<pb::DofKind>(9));
  EXPECT_THAT(
      Message(ParseStatus(Seal(file))),
      StartsWith("error loading model skeleton: bone 1 'lfemur' dofs[0] is 9"));
}

TEST(ModelFileTest, ANonPositiveFpsIsRejected) {
  StyleModel model = MakeModel(ModelKind::kFcrbm);
  model.fps = 0;
  ExpectRejected(model, "generation settings",
                 "fps is 0; must be in (0, 1000]");
  model.fps = 1e8;  // finite, but frame buffers of seconds x fps would not be
  ExpectRejected(model, "generation settings",
                 "fps is 1e+08; must be in (0, 1000]");
}

// The defaults must lie within what GeneratorOptions accepts: a model file
// must not be able to hang the generator.
TEST(ModelFileTest, GenerationDefaultsOutsideTheGeneratorsLimitsAreRejected) {
  // A GibbsCount cannot hold an out-of-range count, so only a file can.
  for (int gibbs : {0, 2000000000}) {
    pb::ModelFile file =
        ToProto(SerializeModelFile(MakeModel(ModelKind::kFcrbm)));
    file.mutable_defaults()->set_gibbs_iterations(gibbs);
    EXPECT_EQ(Message(ParseStatus(Seal(file))),
              absl::StrCat("error loading model generation settings: "
                           "defaults.gibbs_iterations = ",
                           gibbs, "; must be in [1, 10000]"));
  }
  StyleModel model = MakeModel(ModelKind::kFcrbm);
  model.defaults.init_noise = 1e30f;
  ExpectRejected(model, "generation settings",
                 "defaults.init_noise is 1e+30; must be in [0, 10]");
}

TEST(ModelFileTest, StyleNamesThatNoStyleListCouldSelectAreRejected) {
  for (const std::string name : {" march", "march ", "a,b", "a=b"}) {
    StyleModel model = MakeModel(ModelKind::kFcrbm);
    model.style_names[0] = name;
    EXPECT_THAT(Message(ValidateModel(model)),
                HasSubstr("no style list could select it"))
        << "'" << name << "'";
  }
}

// A small file must not make loading build gigabytes of per-style caches.
TEST(ModelFileTest, TooManyStylesForTheLoadTimeCacheAreRejected) {
  StyleModel model = MakeModel(ModelKind::kFcrbm);
  FcrbmWeights& w = model.fcrbm;
  const int hidden = 100000, factors = w.num_factors();
  w.hidden_factors = Matrix::Zero(hidden, factors);
  w.hidden_factors_b = Matrix::Zero(hidden, factors);
  w.hidden_bias = Vector::Zero(hidden);
  const int64_t per_style = int64_t{w.num_visible()} * hidden;
  const int labels = static_cast<int>(kMaxModelValues / per_style) + 1;
  w.label_features = Matrix::Zero(labels, w.num_features());
  model.style_names.clear();
  for (int i = 0; i < labels; ++i)
    model.style_names.push_back(absl::StrCat("s", i));
  EXPECT_THAT(Message(ValidateModel(model)), HasSubstr("values to load"));
}

TEST(ModelFileTest, ProvenanceThatIsNotUtf8CannotBeWritten) {
  StyleModel model = MakeModel(ModelKind::kFcrbm);
  model.provenance.data_files.push_back("caf\xe9.amc");
  EXPECT_THAT(
      Message(ValidateModel(model)),
      StartsWith(
          "invalid model provenance: data_files[2] \"caf\\xe9.amc\" is not "
          "valid UTF-8"));
}

// ---------------------------------------------------------------------------------
// Files.

TEST(ModelFileTest, WritingIntoAMissingDirectoryFailsAndCreatesNothing) {
  const fs::path dir = FreshDir("missing_dir");
  const std::string path = (dir / "no_such_dir" / "model.smm").string();
  const absl::Status status =
      WriteModelFile(MakeModel(ModelKind::kFcrbm), path);
  EXPECT_EQ(status.code(), absl::StatusCode::kNotFound) << status;
  EXPECT_THAT(Message(status), StartsWith(path));
  EXPECT_TRUE(DirEntries(dir).empty());
}

TEST(ModelFileTest, WritingOntoADirectoryFailsAndLeavesNoTempFiles) {
  const fs::path dir = FreshDir("onto_dir");
  const fs::path target = dir / "model.smm";
  fs::create_directory(target);
  const absl::Status status =
      WriteModelFile(MakeModel(ModelKind::kFcrbm), target.string());
  EXPECT_FALSE(status.ok());
  EXPECT_THAT(Message(status), HasSubstr("cannot rename"));
  EXPECT_TRUE(fs::is_directory(target));
  EXPECT_THAT(DirEntries(dir), ::testing::ElementsAre("model.smm"));
}

// A pipe or device is refused, not replaced by a renamed file.
TEST(ModelFileTest, WritingOntoAPipeIsRefusedAndLeavesItAPipe) {
  const fs::path dir = FreshDir("onto_pipe");
  const fs::path fifo = dir / "model.smm";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  const absl::Status status =
      WriteModelFile(MakeModel(ModelKind::kFcrbm), fifo.string());
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(Message(status), HasSubstr("not a regular file"));
  EXPECT_TRUE(fs::is_fifo(fifo));
  EXPECT_THAT(DirEntries(dir), ::testing::ElementsAre("model.smm"));
}

// A symlink (models/trained/latest.smm -> run7.smm) stays a link; the file it
// names gets the model.
TEST(ModelFileTest, WritingThroughASymlinkReplacesItsTarget) {
  const fs::path dir = FreshDir("through_link");
  const StyleModel model = MakeModel(ModelKind::kFcrbm);
  ASSERT_TRUE(WriteModelFile(model, (dir / "run7.smm").string()).ok());
  fs::create_symlink("run7.smm", dir / "latest.smm");
  StyleModel other = MakeModel(ModelKind::kFcrbm);
  other.provenance.trainer_command = "retrained";
  ASSERT_TRUE(WriteModelFile(other, (dir / "latest.smm").string()).ok());
  EXPECT_TRUE(fs::is_symlink(dir / "latest.smm"));
  absl::StatusOr<StyleModel> read = ReadModelFile((dir / "run7.smm").string());
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_EQ(read->provenance.trainer_command, "retrained");
  EXPECT_THAT(DirEntries(dir),
              ::testing::UnorderedElementsAre("latest.smm", "run7.smm"));
}

TEST(ModelFileTest, WritingIntoAReadOnlyDirectoryFailsAndCreatesNothing) {
  const fs::path dir = FreshDir("read_only");
  fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec);
  if (::access(dir.c_str(), W_OK) == 0) {
    fs::permissions(dir, fs::perms::owner_all);
    GTEST_SKIP() << "running with privileges that ignore directory permissions";
  }
  const std::string path = (dir / "model.smm").string();
  const absl::Status status =
      WriteModelFile(MakeModel(ModelKind::kFcrbm), path);
  fs::permissions(dir, fs::perms::owner_all);
  EXPECT_EQ(status.code(), absl::StatusCode::kPermissionDenied) << status;
  EXPECT_TRUE(DirEntries(dir).empty());
}

TEST(ModelFileTest, AFailedWriteLeavesTheExistingFileUntouched) {
  const fs::path dir = FreshDir("keeps_old");
  const std::string path = (dir / "model.smm").string();
  const StyleModel model = MakeModel(ModelKind::kHfcrbm);
  ASSERT_TRUE(WriteModelFile(model, path).ok());
  StyleModel invalid = MakeModel(ModelKind::kFcrbm);
  invalid.fps = -1;
  const absl::Status status = WriteModelFile(invalid, path);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(Message(status),
              StartsWith(path + ": invalid model generation settings"));
  const absl::StatusOr<StyleModel> loaded = ReadModelFile(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  ExpectSameModel(model, *loaded);
  EXPECT_THAT(DirEntries(dir), ::testing::ElementsAre("model.smm"));
}

TEST(ModelFileTest, ReadingAMissingFileIsNotFound) {
  const std::string path = TempPath("model_file_test_does_not_exist.smm");
  const absl::StatusOr<StyleModel> loaded = ReadModelFile(path);
  EXPECT_EQ(loaded.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(Message(loaded.status()), StartsWith(path));
}

TEST(ModelFileTest, ReadingAnEmptyPathSaysSo) {
  EXPECT_EQ(Message(ReadModelFile("").status()),
            "no model file given (empty path)");
}

// Refused from its size alone: a sparse 100 GB file is never allocated.
TEST(ModelFileTest, AFileOver2GiBIsRejectedBeforeItIsRead) {
  const std::string path = TempPath("model_file_test_sparse.smm");
  {
    std::ofstream f(path, std::ios::binary);
    f << "x";
  }
  fs::resize_file(path, uintmax_t{100} << 30);
  const absl::StatusOr<StyleModel> loaded = ReadModelFile(path);
  EXPECT_EQ(loaded.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(Message(loaded.status()), HasSubstr("larger than 2 GiB"));
  fs::remove(path);
}

TEST(ModelFileTest, ReadingADirectoryIsAnError) {
  const fs::path dir = FreshDir("read_dir");
  const absl::StatusOr<StyleModel> loaded = ReadModelFile(dir.string());
  EXPECT_EQ(loaded.status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(ModelFileTest, ReadErrorsNameThePathAndTheLayer) {
  const fs::path dir = FreshDir("read_errors");
  const std::string path = (dir / "model.smm").string();
  pb::ModelFile file =
      ToProto(SerializeModelFile(MakeModel(ModelKind::kFcrbm)));
  file.mutable_tensors()->erase(file.mutable_tensors()->begin());
  std::ofstream(path, std::ios::binary) << Seal(file);
  const absl::StatusOr<StyleModel> loaded = ReadModelFile(path);
  EXPECT_EQ(
      Message(loaded.status()),
      path +
          ": error loading model tensors: tensor 'visible_factors' is missing");
}

}  // namespace
}  // namespace stylemotion
