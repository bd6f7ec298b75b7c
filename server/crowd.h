// Crowds: the characters a Session stream adds beside its own session
// (SessionRequest.add_character). Each is a session of its own in the
// scheduler, on the stream's outbox, under the id "<stream>/<character>"; this
// registry, one per stream, checks the requests and says which model and
// coordinates a character's updates are read against. The reactor adds and
// removes characters; the scheduler's threads forget one when it ends
// (SessionConfig::on_character_end), so it is locked.
#ifndef STYLEMOTION_SERVER_CROWD_H_
#define STYLEMOTION_SERVER_CROWD_H_

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "server/model_registry.h"
#include "server/types.h"
#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::server {

inline constexpr int kMaxCharacterIdBytes = 64;

struct CharacterEntry {
  std::shared_ptr<const StyleModel> model;
  CoordinateSystem coordinates = CoordinateSystem::kNative;
  GoalAbility goal_ability;
  uint64_t serial = 0;  // which add of the id this is
};

// Held in a shared_ptr (the configs' end callbacks hold weak ones).
class StreamCharacters : public std::enable_shared_from_this<StreamCharacters> {
 public:
  explicit StreamCharacters(int max_characters)
      : max_characters_(max_characters) {}

  // The character's session config (its pacing the stream's, its end
  // callback set), or why it is refused: a bad or taken id (INVALID_ARGUMENT,
  // ALREADY_EXISTS), the stream's limit (RESOURCE_EXHAUSTED), or its
  // OpenSession's own errors.
  absl::StatusOr<SessionConfig> Add(const v1::AddCharacter& add,
                                    const ModelRegistry& models,
                                    int max_gibbs_iterations, Pacing pacing)
      ABSL_LOCKS_EXCLUDED(mu_);
  // NOT_FOUND for an id the stream does not have.
  absl::Status Remove(const std::string& character_id) ABSL_LOCKS_EXCLUDED(mu_);
  // Empty for an id the stream does not have (any longer).
  std::optional<CharacterEntry> Find(const std::string& character_id) const
      ABSL_LOCKS_EXCLUDED(mu_);
  int size() const ABSL_LOCKS_EXCLUDED(mu_);

  // The scheduler's id of a stream's character.
  static std::string SessionId(const std::string& stream_id,
                               const std::string& character_id) {
    return stream_id + "/" + character_id;
  }

 private:
  // The end of the `serial`th add of the id; a later add of it is kept.
  void Forget(const std::string& character_id, uint64_t serial)
      ABSL_LOCKS_EXCLUDED(mu_);

  const int max_characters_;
  mutable absl::Mutex mu_;
  std::map<std::string, CharacterEntry> characters_ ABSL_GUARDED_BY(mu_);
  uint64_t next_serial_ ABSL_GUARDED_BY(mu_) = 1;
};

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_CROWD_H_
