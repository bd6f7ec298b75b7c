#include "server/bake.h"

#include <memory>

#include "absl/strings/str_cat.h"
#include "common/status_macros.h"
#include "server/conversions.h"
#include "server/frame_output.h"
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
  size_t next_goal = 0;
  for (int64_t t = 0; t < spec.frames; ++t) {
    while (next_goal < spec.goals.size() && spec.goals[next_goal].frame <= t) {
      RETURN_IF_ERROR(generator.SetGoal(spec.goals[next_goal].goal));
      ++next_goal;
    }
    while (next_key < spec.keys.size() && spec.keys[next_key].frame <= t) {
      generator.SetStyle(spec.keys[next_key].change.target);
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

absl::Status BakeToResponse(const BakeSpec& spec, absl::Time deadline,
                            int64_t max_bytes,
                            const std::function<absl::Status()>& stop,
                            v1::BakeResponse* response) {
  response->set_model_id(spec.model_id);
  response->set_fps(spec.model->fps);
  response->set_rng_seed(spec.generator.rng_seed);
  response->set_foot_contact_cleanup(spec.generator.foot_contact_cleanup);
  response->set_hold_planted_feet(spec.generator.hold_planted_feet);
  FillSessionSkeleton(*spec.model, spec.frame, response->mutable_skeleton());
  response->mutable_frames()->Reserve(static_cast<int>(spec.frames));
  auto on_frame = [&](const GeneratedFrame& frame) -> absl::Status {
    FillFrame(*spec.model, frame, spec.frame, response->add_frames());
    if (frame.index == 0) {
      // Refuse early what the message size limit would refuse late.
      const int64_t estimate =
          static_cast<int64_t>(response->ByteSizeLong()) +
          static_cast<int64_t>(response->frames(0).ByteSizeLong() + 8) *
              (spec.frames - 1);
      if (estimate > max_bytes) {
        return absl::ResourceExhaustedError(absl::StrCat(
            "duration_seconds: the baked clip would be about ", estimate,
            " bytes, over the server's message limit of ", max_bytes,
            " (--max_message_bytes); bake a shorter clip or fewer extras"));
      }
    }
    return absl::OkStatus();
  };
  absl::Status status = RunBake(spec, deadline, stop, on_frame);
  // The estimate above is made from frame 0; this is the exact size, so the
  // client never meets gRPC's own "larger than max" instead.
  if (status.ok() &&
      static_cast<int64_t>(response->ByteSizeLong()) > max_bytes) {
    status = absl::ResourceExhaustedError(absl::StrCat(
        "duration_seconds: the baked clip is ", response->ByteSizeLong(),
        " bytes, over the server's message limit of ", max_bytes,
        " (--max_message_bytes); bake a shorter clip or fewer extras"));
  }
  if (!status.ok()) response->Clear();
  return status;
}

}  // namespace stylemotion::server
