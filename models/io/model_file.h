// Versioned StyleMotion model files (schema: models/io/model_file.proto).
//
// Loading validates in layers, each error prefixed with the layer it failed in
// ("error loading model tensors: tensor 'past_factors_a' has wrong shape;
// ..."):
//   file: protobuf parse, magic, format version, checksum;
//   header: layer sizes positive and consistent;
//   tensors: every tensor present once with the shape the header implies,
//     finite;
//   features, styles, seed clips, skeleton, generation: agree with the weights
//     and with each other (see ValidateModel).
// The rules are in model_checks.{h,cc}, bytes <-> model in model_codec.cc and
// the file I/O in model_file.cc.
#ifndef STYLEMOTION_MODELS_IO_MODEL_FILE_H_
#define STYLEMOTION_MODELS_IO_MODEL_FILE_H_

#include <memory>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "models/model/model.h"

namespace stylemotion {

inline constexpr char kModelFileMagic[] = "STYLEMOTION-MODEL";
inline constexpr int kModelFileFormatVersion = 1;

// Checks everything a model file load checks, on a model in memory (e.g. right
// after training). OK means SerializeModelFile + ParseModelFile round-trips it
// exactly.
absl::Status ValidateModel(const StyleModel& model);

// The file bytes of `model`. Deterministic: the same model gives the same
// bytes. The model should pass ValidateModel; if it does not, parsing the bytes
// fails.
std::string SerializeModelFile(const StyleModel& model);

// Parses and validates file bytes. Errors: DataLoss for bytes that are not a
// model file, truncated or corrupted; InvalidArgument for a wrong magic, a
// newer format version or contents that break a rule.
absl::StatusOr<StyleModel> ParseModelFile(std::string_view bytes);

// Validates `model`, writes it to a temporary file next to `path`
// (path + ".tmp.<pid>.<n>"), syncs it and renames it onto `path`. On any
// failure the temporary file is removed and `path` is left as it was: never a
// partial file.
absl::Status WriteModelFile(const StyleModel& model, const std::string& path);

// Reads and parses `path`. NotFound when it does not exist; errors name the
// path.
absl::StatusOr<StyleModel> ReadModelFile(const std::string& path);
// The same, as the shared immutable model generators and servers hold.
absl::StatusOr<std::shared_ptr<const StyleModel>> ReadSharedModelFile(
    const std::string& path);

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_IO_MODEL_FILE_H_
