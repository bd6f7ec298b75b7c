// BVH clips (what `stylemotion-render` and the tests read back): any text
// either parses into a clip whose frames forward kinematics turns into finite
// positions, or fails with a message.
#include <string_view>

#include "models/mocap/bvh.h"
#include "tests/fuzz/fuzz_target.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) { return 0; }

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  absl::StatusOr<stylemotion::mocap::BvhClip> clip =
      stylemotion::mocap::ParseBvh(text);
  if (!clip.ok()) {
    FUZZ_CHECK(!clip.status().message().empty());
    return 0;
  }
  for (int t = 0; t < clip->frames.rows() && t < 4; ++t) {
    for (const stylemotion::Vec3& p :
         stylemotion::mocap::BvhJointWorldPositions(*clip, t)) {
      FUZZ_CHECK(p.allFinite());
    }
  }
  return 0;
}
