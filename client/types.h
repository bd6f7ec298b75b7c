// Names of the proto enums the client library and the CLI accept and print, one
// ToString / StringTo pair per enum (style guide §1). Parsers are
// case-insensitive and return std::nullopt for names they do not know.
#ifndef STYLEMOTION_CLIENT_TYPES_H_
#define STYLEMOTION_CLIENT_TYPES_H_

#include <optional>
#include <string>
#include <string_view>

#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::client {

// "multipath", "label"; "default" for UNSPECIFIED.
const char* InterpolationModeToString(v1::InterpolationMode mode);
// "multipath" / "multi_path", "label" / "style_label".
std::optional<v1::InterpolationMode> StringToInterpolationMode(
    std::string_view name);

// "native", "unity", "unreal"; "default" for UNSPECIFIED.
const char* CoordinateSystemToString(v1::CoordinateSystem coordinates);
std::optional<v1::CoordinateSystem> StringToCoordinateSystem(
    std::string_view name);

// "realtime", "fast"; "default" for UNSPECIFIED.
const char* PacingToString(v1::Pacing pacing);

// "HFCRBM", "FCRBM", "unknown".
const char* ModelKindToString(v1::ModelKind kind);

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_TYPES_H_
