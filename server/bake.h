// Bake: a whole clip from a style schedule, generated off the gRPC reaction
// threads (on a WorkerPool) and bounded in elapsed (monotonic) time.
#ifndef STYLEMOTION_SERVER_BAKE_H_
#define STYLEMOTION_SERVER_BAKE_H_

#include <functional>

#include "absl/status/status.h"
#include "absl/time/time.h"
#include "models/generate/generator.h"
#include "server/types.h"

namespace stylemotion::server {

// Generates spec.frames frames, applying each schedule key at its frame, and
// hands each one to `on_frame` (whose error stops the bake and is returned).
// DEADLINE_EXCEEDED past `deadline`; `stop()` returning a non-OK status stops
// it with that status.
absl::Status RunBake(
    const BakeSpec& spec, absl::Time deadline,
    const std::function<absl::Status()>& stop,
    const std::function<absl::Status(const GeneratedFrame&)>& on_frame);

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_BAKE_H_
