// The models a server hosts: every *.smm file of a directory, loaded once at
// start and read-only afterwards, so any thread may use it without locks.
#ifndef STYLEMOTION_SERVER_MODEL_REGISTRY_H_
#define STYLEMOTION_SERVER_MODEL_REGISTRY_H_

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "models/model.h"

namespace stylemotion::server {

struct HostedModel {
  std::string id;    // file stem, e.g. "default_hfcrbm"
  std::string path;  // where it was loaded from
  std::shared_ptr<const StyleModel> model;
};

class ModelRegistry {
 public:
  // Loads every regular file ending in ".smm" in `dir`, in name order. A file
  // that fails to load is logged and skipped. NOT_FOUND when `dir` is not a
  // directory; FAILED_PRECONDITION when it holds no loadable model.
  static absl::StatusOr<std::unique_ptr<ModelRegistry>> LoadDirectory(
      const std::string& dir);

  // A registry of models already in memory (tests). Ids must be unique.
  explicit ModelRegistry(std::vector<HostedModel> models);

  // nullptr for an unknown id.
  const HostedModel* Find(std::string_view id) const;
  // The model, or INVALID_ARGUMENT (empty id) / NOT_FOUND naming `field` and
  // listing the hosted ids.
  absl::StatusOr<const HostedModel*> Lookup(const std::string& id,
                                            const std::string& field) const;
  const std::vector<HostedModel>& models() const { return models_; }
  // Highest model frame rate; the scheduler's tick.
  double max_fps() const;

 private:
  std::vector<HostedModel> models_;  // sorted by id
};

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_MODEL_REGISTRY_H_
