// AMC motion against a fixed 4-bone skeleton: any text either parses into
// finite poses or fails with a message.
#include <string_view>
#include <utility>

#include "models/mocap/amc.h"
#include "models/mocap/skeleton.h"
#include "tests/fuzz/fuzz_target.h"
#include "tests/models/mocap/mocap_test_util.h"

namespace {
const stylemotion::mocap::Skeleton* skeleton = nullptr;
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  absl::StatusOr<stylemotion::mocap::Skeleton> parsed =
      stylemotion::mocap::ParseAsf(stylemotion::mocap::testing::kMiniAsf);
  FUZZ_CHECK(parsed.ok());
  skeleton = new stylemotion::mocap::Skeleton(*std::move(parsed));
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  absl::StatusOr<stylemotion::mocap::AmcMotion> motion =
      stylemotion::mocap::ParseAmc(text, *skeleton);
  if (!motion.ok()) {
    FUZZ_CHECK(!motion.status().message().empty());
    return 0;
  }
  const stylemotion::mocap::PoseMatrix poses =
      stylemotion::mocap::AmcToPoses(*skeleton, *motion);
  FUZZ_CHECK(poses.allFinite());
  for (int t = 0; t < poses.rows(); ++t) {
    for (const stylemotion::Vec3& p : stylemotion::mocap::JointWorldPositions(
             *skeleton, poses.row(t).data())) {
      FUZZ_CHECK(p.allFinite());
    }
  }
  return 0;
}
