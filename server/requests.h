// Requests: stylemotion.v1 messages -> the server's domain types
// (server/types.h), every field checked. The one place that validates what a
// client sends; responses go the other way in server/conversions.h.
#ifndef STYLEMOTION_SERVER_REQUESTS_H_
#define STYLEMOTION_SERVER_REQUESTS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "models/model/model.h"
#include "server/model_registry.h"
#include "server/types.h"
#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::server {

namespace v1 = ::stylemotion::v1;

// Every error names the offending field, e.g. "open.style[1].weight".
// open.gibbs_iterations above max_gibbs_iterations is OUT_OF_RANGE; bakes may
// ask for up to kMaxGibbsIterations (model.h).
absl::StatusOr<SessionConfig> SessionConfigFromProto(
    const v1::OpenSession& open, const ModelRegistry& registry,
    int max_gibbs_iterations = kMaxGibbsIterations);
absl::StatusOr<StyleChange> StyleChangeFromProto(const v1::StyleUpdate& update,
                                                 const StyleModel& model);
// A goal in the session's `coordinates`, to the native frame; `field` names
// it in errors ("open.goal"). FAILED_PRECONDITION for what `ability` lacks.
absl::StatusOr<LocomotionGoal> GoalFromProto(const v1::LocomotionGoal& goal,
                                             CoordinateSystem coordinates,
                                             GoalAbility ability,
                                             const std::string& field);
absl::StatusOr<GoalChange> GoalChangeFromProto(const v1::GoalUpdate& update,
                                               CoordinateSystem coordinates,
                                               GoalAbility ability);
// BakeRequest.goals, each at the first frame at or after its time.
absl::Status BakeGoalsFromProto(const v1::BakeRequest& request,
                                CoordinateSystem coordinates,
                                GoalAbility ability, double fps,
                                std::vector<BakeGoalKey>* out);
absl::StatusOr<ControlAction> ControlActionFromProto(
    const v1::Control& control);
// max_frames bounds duration_seconds * fps.
absl::StatusOr<BakeSpec> BakeSpecFromProto(const v1::BakeRequest& request,
                                           const ModelRegistry& registry,
                                           int64_t max_frames);

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_REQUESTS_H_
