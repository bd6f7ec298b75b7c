// Acclaim AMC motion reader and its conversion to pose rows (see skeleton.h).
#ifndef STYLEMOTION_MODELS_MOCAP_AMC_H_
#define STYLEMOTION_MODELS_MOCAP_AMC_H_

#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "models/mocap/skeleton.h"

namespace stylemotion::mocap {

// Raw AMC values: per frame, per bone, the dof values as listed in the ASF
// (degrees; root translations in ASF units). values[f] has one entry per
// channel, in skeleton bone order, each bone's dofs in its ASF order.
struct AmcMotion {
  MatrixD values;  // frames x channels
};

// Parses AMC text against a skeleton (CRLF-safe). Rejects: empty input, unknown
// bones, wrong value counts, non-finite values, missing bones in a frame,
// frames out of order, truncated last frame. Messages name the frame and bone.
absl::StatusOr<AmcMotion> ParseAmc(std::string_view text,
                                   const Skeleton& skeleton);
absl::StatusOr<AmcMotion> ReadAmc(const std::string& path,
                                  const Skeleton& skeleton);

// Converts AMC values to pose rows (exp-maps, metres).
PoseMatrix AmcToPoses(const Skeleton& skeleton, const AmcMotion& motion);

}  // namespace stylemotion::mocap

#endif  // STYLEMOTION_MODELS_MOCAP_AMC_H_
