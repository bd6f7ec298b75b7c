#include "server/types.h"

namespace stylemotion::server {

const char* PacingToString(Pacing pacing) {
  return pacing == Pacing::kRealTime ? "real_time" : "fast";
}

const char* CoordinateSystemToString(CoordinateSystem coordinates) {
  switch (coordinates) {
    case CoordinateSystem::kNative:
      return "native";
    case CoordinateSystem::kUnity:
      return "unity";
    case CoordinateSystem::kUnreal:
      return "unreal";
  }
  return "native";
}

}  // namespace stylemotion::server
