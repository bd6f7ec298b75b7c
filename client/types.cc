#include "client/types.h"

#include <string>

#include "absl/strings/ascii.h"
#include "absl/strings/string_view.h"
#include "common/mode_names.h"

namespace stylemotion::client {
namespace {

std::string Lower(std::string_view name) {
  return absl::AsciiStrToLower(absl::string_view(name.data(), name.size()));
}

}  // namespace

const char* InterpolationModeToString(v1::InterpolationMode mode) {
  switch (mode) {
    case v1::INTERPOLATION_MODE_MULTI_PATH:
      return kMultiPathModeName;
    case v1::INTERPOLATION_MODE_STYLE_LABEL:
      return kStyleLabelModeName;
    default:
      return "default";
  }
}

std::optional<v1::InterpolationMode> StringToInterpolationMode(
    std::string_view name) {
  const std::optional<bool> multi_path = ParseMultiPathModeName(name);
  if (!multi_path) return std::nullopt;
  return *multi_path ? v1::INTERPOLATION_MODE_MULTI_PATH
                     : v1::INTERPOLATION_MODE_STYLE_LABEL;
}

const char* CoordinateSystemToString(v1::CoordinateSystem coordinates) {
  switch (coordinates) {
    case v1::COORDINATE_SYSTEM_NATIVE:
      return "native";
    case v1::COORDINATE_SYSTEM_UNITY:
      return "unity";
    case v1::COORDINATE_SYSTEM_UNREAL:
      return "unreal";
    default:
      return "default";
  }
}

std::optional<v1::CoordinateSystem> StringToCoordinateSystem(
    std::string_view name) {
  const std::string lower = Lower(name);
  if (lower == "native") return v1::COORDINATE_SYSTEM_NATIVE;
  if (lower == "unity") return v1::COORDINATE_SYSTEM_UNITY;
  if (lower == "unreal") return v1::COORDINATE_SYSTEM_UNREAL;
  return std::nullopt;
}

const char* PacingToString(v1::Pacing pacing) {
  switch (pacing) {
    case v1::PACING_REAL_TIME:
      return "realtime";
    case v1::PACING_AS_FAST_AS_READ:
      return "fast";
    default:
      return "default";
  }
}

const char* ModelKindToString(v1::ModelKind kind) {
  switch (kind) {
    case v1::MODEL_KIND_HFCRBM:
      return "HFCRBM";
    case v1::MODEL_KIND_FCRBM:
      return "FCRBM";
    default:
      return "unknown";
  }
}

}  // namespace stylemotion::client
