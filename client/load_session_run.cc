#include "client/load_session_run.h"

#include <algorithm>
#include <limits>
#include <string>

#include "absl/strings/match.h"
#include "absl/strings/string_view.h"
#include "absl/time/clock.h"

namespace stylemotion::client::loadtest::internal {
namespace {

// The status code a server message names: "RESOURCE_EXHAUSTED: why" (a
// rejected character) or "removed by the client (CANCELLED)" (an ended one).
absl::StatusCode CodeNamedIn(absl::string_view message) {
  for (int c = 0; c <= static_cast<int>(absl::StatusCode::kUnauthenticated);
       ++c) {
    const auto code = static_cast<absl::StatusCode>(c);
    const std::string name = absl::StatusCodeToString(code);
    if (absl::StartsWith(message, name + ":") ||
        absl::EndsWith(message, "(" + name + ")")) {
      return code;
    }
  }
  return absl::StatusCode::kUnknown;
}

}  // namespace

SessionRun* SessionRun::Route(const std::string& id) {
  if (id.empty()) return this;
  auto it = characters.find(id);
  return it == characters.end() ? this : it->second;
}

void SessionRun::NoteStyleSent(absl::Time when) {
  absl::MutexLock lock(&mu);
  ++styles_sent;
  style_sent = when;
  style_from.reset();
}

void SessionRun::NoteStyleNotSent() {
  absl::MutexLock lock(&mu);
  --styles_sent;
  style_sent.reset();
  style_from.reset();
}

void SessionRun::OnFrame(const v1::Frame& frame, double fps) {
  const absl::Time now = absl::Now();
  const double scheduled = static_cast<double>(frame.index()) / fps;
  absl::MutexLock lock(&mu);
  if (!got_first) {
    got_first = true;
    first_arrival = now;
    origin = std::numeric_limits<double>::infinity();
  }
  if (frame.index() > next_index) {
    missing += static_cast<int64_t>(frame.index() - next_index);
  }
  next_index = frame.index() + 1;
  ++frames;
  const double offset = absl::ToDoubleSeconds(now - first_arrival) - scheduled;
  offsets.push_back(offset);
  origin = std::min(origin, offset - frame.lateness_seconds());
  server_lateness.push_back(frame.lateness_seconds());
  if (style_sent.has_value() && style_from.has_value() &&
      frame.index() >= *style_from) {
    style_latency.push_back(absl::ToDoubleSeconds(now - *style_sent));
    style_sent.reset();
    style_from.reset();
  }
}

void SessionRun::OnEvent(const v1::SessionEvent& event) {
  absl::MutexLock lock(&mu);
  switch (event.kind()) {
    case v1::SessionEvent::KIND_BACKPRESSURE:
      ++backpressure_events;
      held_back = std::max<int64_t>(
          held_back, static_cast<int64_t>(event.frames_held_back()));
      break;
    case v1::SessionEvent::KIND_STYLE_UPDATED:
      ++style_acks;
      if (style_sent.has_value() && style_acks == styles_sent) {
        style_from = event.frame_index();
      }
      break;
    case v1::SessionEvent::KIND_CHARACTER_REJECTED:
    case v1::SessionEvent::KIND_CHARACTER_ENDED:
      if (is_character() && !character_end.has_value()) {
        const absl::StatusCode code = CodeNamedIn(event.message());
        character_end = absl::Status(code, event.message());
      }
      break;
    default:
      break;
  }
}

std::optional<absl::Status> SessionRun::CharacterEnd() const {
  absl::MutexLock lock(&mu);
  return character_end;
}

StyleWeights RandomStyle(const std::vector<std::string>& styles,
                         int styles_per_session, std::mt19937_64& rng) {
  std::vector<int> order(styles.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::shuffle(order.begin(), order.end(), rng);
  StyleWeights weights;
  if (styles_per_session <= 1 || styles.size() < 2) {
    weights[styles[order[0]]] = 1.0f;
    return weights;
  }
  std::uniform_real_distribution<double> split(0.2, 0.8);
  const float w = static_cast<float>(split(rng));
  weights[styles[order[0]]] = w;
  weights[styles[order[1]]] = 1.0f - w;
  return weights;
}

absl::Duration Uniform(std::mt19937_64& rng, absl::Duration lo,
                       absl::Duration hi) {
  std::uniform_real_distribution<double> u(absl::ToDoubleSeconds(lo),
                                           absl::ToDoubleSeconds(hi));
  return absl::Seconds(u(rng));
}

}  // namespace stylemotion::client::loadtest::internal
