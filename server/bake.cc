#include "server/bake.h"

#include <memory>

#include "absl/strings/str_cat.h"
#include "common/status_macros.h"
#include "server/monotonic_clock.h"

namespace stylemotion::server {
namespace {

constexpr int kCheckEvery = 8;  // frames between deadline / stop checks

}  // namespace

absl::Status RunBake(
    const BakeSpec& spec, absl::Time deadline,
    const std::function<absl::Status()>& stop,
    const std::function<absl::Status(const GeneratedFrame&)>& on_frame) {
  absl::StatusOr<std::unique_ptr<Generator>> created =
      Generator::Create(spec.model, spec.generator);
  if (!created.ok()) return created.status();
  Generator& generator = **created;
  GeneratedFrame frame;
  size_t next_key = 1;  // key 0 is the generator's starting style
  for (int64_t t = 0; t < spec.frames; ++t) {
    while (next_key < spec.keys.size() && spec.keys[next_key].frame <= t) {
      const StyleChange& change = spec.keys[next_key].change;
      if (absl::Status s =
              generator.SetStyle(change.weights, change.transition_seconds);
          !s.ok()) {
        return absl::Status(s.code(), absl::StrCat("schedule[", next_key, "]: ",
                                                   std::string(s.message())));
      }
      ++next_key;
    }
    if (t % kCheckEvery == 0) {
      if (MonotonicNow() > deadline) {
        return absl::DeadlineExceededError(absl::StrCat(
            "bake stopped after ", t, " of ", spec.frames,
            " frames: it ran longer than --max_bake_seconds; ask for a "
            "shorter duration_seconds or fewer gibbs_iterations"));
      }
      RETURN_IF_ERROR(stop());
    }
    generator.Step(&frame);
    RETURN_IF_ERROR(on_frame(frame));
  }
  return absl::OkStatus();
}

}  // namespace stylemotion::server
