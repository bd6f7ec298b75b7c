#include "client/goal_schedule.h"

#include <optional>
#include <utility>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "client/locomotion_goals.h"
#include "client/style_schedule.h"
#include "client/style_sender.h"

namespace stylemotion::client {
namespace {

// The goal a key names, or nullopt for a style key.
std::optional<v1::LocomotionGoal> NamedGoal(const std::string& word) {
  if (word == "stop") return Stop();
  if (word == "start") return Start();
  return std::nullopt;
}

}  // namespace

absl::StatusOr<std::vector<GoalKeyframe>> TakeGoalKeys(
    std::vector<std::string>* tokens) {
  std::vector<GoalKeyframe> keys;
  std::vector<std::string> rest;
  for (size_t i = 0; i < tokens->size();) {
    const std::string& token = (*tokens)[i];
    std::string time_text;
    size_t value = i + 2;  // "--at T X"
    if (token == "--at" && i + 2 < tokens->size()) {
      time_text = (*tokens)[i + 1];
    } else if (absl::StartsWith(token, "--at=") && i + 1 < tokens->size()) {
      time_text = token.substr(5);
      value = i + 1;
    } else {
      rest.push_back(token);
      ++i;
      continue;
    }
    std::optional<v1::LocomotionGoal> goal = NamedGoal((*tokens)[value]);
    if (!goal.has_value()) {  // a style key: left for ParseStyleSchedule
      for (size_t k = i; k <= value; ++k) rest.push_back((*tokens)[k]);
      i = value + 1;
      continue;
    }
    absl::StatusOr<absl::Duration> at = ParseScheduleDuration(time_text);
    if (!at.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("--at ", time_text, " ",
                                                     (*tokens)[value], ": ",
                                                     at.status().message()));
    }
    if (!keys.empty() && *at <= keys.back().at) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--at ", time_text, " ", (*tokens)[value],
          " is not after the previous stop or start; list them in time order"));
    }
    keys.push_back({*at, (*tokens)[value], *std::move(goal)});
    i = value + 1;
  }
  *tokens = std::move(rest);
  return keys;
}

absl::StatusOr<std::vector<std::pair<const GoalKeyframe*, uint64_t>>>
ScheduledGoalSender::OnFrame(double frame_seconds, const SendFn& send) {
  std::vector<std::pair<const GoalKeyframe*, uint64_t>> sent;
  while (next_ < keys_.size() &&
         frame_seconds + absl::ToDoubleSeconds(lead_) >=
             absl::ToDoubleSeconds(keys_[next_].at) - 1e-9) {
    const GoalKeyframe& key = keys_[next_++];
    const uint64_t at_frame = FrameOfKey(key.at, fps_);
    if (absl::Status s = send(key.goal, at_frame); !s.ok()) return s;
    sent.emplace_back(&key, at_frame);
  }
  return sent;
}

}  // namespace stylemotion::client
