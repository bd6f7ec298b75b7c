// ASF skeletons: any text either parses into a skeleton that forward
// kinematics can run on, or fails with a message.
#include <string_view>

#include "models/mocap/skeleton.h"
#include "tests/fuzz/fuzz_target.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) { return 0; }

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  absl::StatusOr<stylemotion::mocap::Skeleton> skeleton =
      stylemotion::mocap::ParseAsf(text);
  if (!skeleton.ok()) {
    FUZZ_CHECK(!skeleton.status().message().empty());
    return 0;
  }
  // The rest pose must run through forward kinematics.
  stylemotion::MatrixD rest =
      stylemotion::MatrixD::Zero(1, skeleton->pose_size());
  const auto positions =
      stylemotion::mocap::JointWorldPositions(*skeleton, rest.row(0).data());
  FUZZ_CHECK(static_cast<int>(positions.size()) == skeleton->num_bones());
  return 0;
}
