#include "server/crowd.h"

#include <memory>
#include <optional>
#include <string>

#include "absl/strings/str_cat.h"
#include "server/requests.h"

namespace stylemotion::server {

absl::StatusOr<SessionConfig> StreamCharacters::Add(const v1::AddCharacter& add,
                                                    const ModelRegistry& models,
                                                    int max_gibbs_iterations,
                                                    Pacing pacing) {
  const std::string& id = add.character_id();
  absl::MutexLock lock(&mu_);
  if (id.empty() || id.size() > kMaxCharacterIdBytes) {
    return absl::InvalidArgumentError(
        absl::StrCat("add_character.character_id has ", id.size(),
                     " bytes; must be 1-", kMaxCharacterIdBytes));
  }
  if (characters_.count(id) > 0) {
    return absl::AlreadyExistsError(absl::StrCat(
        "add_character.character_id '", id, "' is already on this stream"));
  }
  if (static_cast<int>(characters_.size()) >= max_characters_) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "this stream has ", characters_.size(), " characters, its limit ",
        "(--max_characters_per_stream); remove one or open another stream"));
  }
  absl::StatusOr<SessionConfig> config =
      SessionConfigFromProto(add.open(), models, max_gibbs_iterations);
  if (!config.ok()) return config.status();
  config->pacing = pacing;
  config->character_id = id;
  const uint64_t serial = next_serial_++;
  characters_[id] = CharacterEntry{
      config->model, config->frame.coordinates,
      GoalAbility::Of(*config->model, config->generator.foot_contact_cleanup),
      serial};
  config->on_character_end = [roster = weak_from_this(), id, serial] {
    if (std::shared_ptr<StreamCharacters> live = roster.lock()) {
      live->Forget(id, serial);
    }
  };
  return config;
}

absl::Status StreamCharacters::Remove(const std::string& character_id) {
  absl::MutexLock lock(&mu_);
  if (characters_.erase(character_id) == 0) {
    return absl::NotFoundError(
        absl::StrCat("remove_character.character_id '", character_id,
                     "' is not a character of this stream"));
  }
  return absl::OkStatus();
}

std::optional<CharacterEntry> StreamCharacters::Find(
    const std::string& character_id) const {
  absl::MutexLock lock(&mu_);
  auto it = characters_.find(character_id);
  if (it == characters_.end()) return std::nullopt;
  return it->second;
}

int StreamCharacters::size() const {
  absl::MutexLock lock(&mu_);
  return static_cast<int>(characters_.size());
}

void StreamCharacters::Forget(const std::string& character_id,
                              uint64_t serial) {
  absl::MutexLock lock(&mu_);
  auto it = characters_.find(character_id);
  if (it != characters_.end() && it->second.serial == serial) {
    characters_.erase(it);
  }
}

}  // namespace stylemotion::server
