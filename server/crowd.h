// Crowds: the characters a Session stream adds beside its own session
// (SessionRequest.add_character). Each is a session of its own in the
// scheduler, on the stream's outbox, under the id "<stream>/<character>"; this
// registry, one per stream and touched only by its reactor, checks the
// requests and says which model and coordinates a character's updates are
// read against.
#ifndef STYLEMOTION_SERVER_CROWD_H_
#define STYLEMOTION_SERVER_CROWD_H_

#include <map>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "server/model_registry.h"
#include "server/types.h"
#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::server {

inline constexpr int kMaxCharacterIdBytes = 64;

struct CharacterEntry {
  std::shared_ptr<const StyleModel> model;
  CoordinateSystem coordinates = CoordinateSystem::kNative;
  GoalAbility goal_ability;
};

class StreamCharacters {
 public:
  explicit StreamCharacters(int max_characters)
      : max_characters_(max_characters) {}

  // The character's session config (its pacing the stream's), or why it is
  // refused: a bad or taken id (INVALID_ARGUMENT, ALREADY_EXISTS), the
  // stream's limit (RESOURCE_EXHAUSTED), or its OpenSession's own errors.
  absl::StatusOr<SessionConfig> Add(const v1::AddCharacter& add,
                                    const ModelRegistry& models,
                                    int max_gibbs_iterations, Pacing pacing);
  // NOT_FOUND for an id the stream does not have.
  absl::Status Remove(const std::string& character_id);
  // Null for an id the stream does not have.
  const CharacterEntry* Find(const std::string& character_id) const;

  // The scheduler's id of a stream's character.
  static std::string SessionId(const std::string& stream_id,
                               const std::string& character_id) {
    return stream_id + "/" + character_id;
  }

 private:
  const int max_characters_;
  std::map<std::string, CharacterEntry> characters_;
};

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_CROWD_H_
