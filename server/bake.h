// Bake: a whole clip from a style schedule, generated off the gRPC reaction
// threads (on a WorkerPool) and bounded in elapsed (monotonic) time.
#ifndef STYLEMOTION_SERVER_BAKE_H_
#define STYLEMOTION_SERVER_BAKE_H_

#include <cstdint>
#include <functional>

#include "absl/status/status.h"
#include "absl/time/time.h"
#include "models/generate/generator.h"
#include "server/types.h"
#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::server {

// Generates spec.frames frames, applying each schedule key at its frame, and
// hands each one to `on_frame` (whose error stops the bake and is returned).
// DEADLINE_EXCEEDED past `deadline`; `stop()` returning a non-OK status stops
// it with that status.
absl::Status RunBake(
    const BakeSpec& spec, absl::Time deadline,
    const std::function<absl::Status()>& stop,
    const std::function<absl::Status(const GeneratedFrame&)>& on_frame);

// A BakeResponse of the whole clip: the session's settings and skeleton, then
// every frame (RunBake). RESOURCE_EXHAUSTED, with the response cleared, when
// the clip would exceed `max_bytes` (estimated from its first frame, then
// exactly); any other failure clears it too.
absl::Status BakeToResponse(const BakeSpec& spec, absl::Time deadline,
                            int64_t max_bytes,
                            const std::function<absl::Status()>& stop,
                            v1::BakeResponse* response);

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_BAKE_H_
