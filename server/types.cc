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

const char* ControlActionToString(ControlAction action) {
  switch (action) {
    case ControlAction::kPause:
      return "pause";
    case ControlAction::kResume:
      return "resume";
    case ControlAction::kClose:
      return "close";
  }
  return "close";
}

}  // namespace stylemotion::server
