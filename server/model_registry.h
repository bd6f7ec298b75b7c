// The models a server hosts: every *.smm file of a directory. A registry is
// immutable once built, so any thread may read it without locks; a reload
// (SIGHUP) builds a new one from the directory and the old one, reusing every
// model whose file did not change, and the service swaps it in whole.
#ifndef STYLEMOTION_SERVER_MODEL_REGISTRY_H_
#define STYLEMOTION_SERVER_MODEL_REGISTRY_H_

#include <sys/types.h>

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "models/model/model.h"

namespace stylemotion::server {

// What identifies one version of a model file: an atomic replacement (write,
// then rename) changes the inode, and any write changes the ctime, which,
// unlike the mtime, no copy tool can set back (`cp -p` over the old file keeps
// its inode and may keep its size and mtime).
struct ModelFileIdentity {
  dev_t device = 0;
  ino_t inode = 0;
  int64_t size = -1;
  int64_t mtime_ns = 0;
  int64_t ctime_ns = 0;
  bool operator==(const ModelFileIdentity& other) const;
};

struct HostedModel {
  std::string id;    // file stem, e.g. "default_hfcrbm"
  std::string path;  // where it was loaded from
  std::shared_ptr<const StyleModel> model;
  ModelFileIdentity file;  // of the version loaded
};

// What a load did, by model id (each list sorted). `kept_after_error`: a file
// that failed to load where the previous registry hosted its id; the previous
// version is still served.
struct ModelLoadSummary {
  std::vector<std::string> added, replaced, unchanged, removed;
  std::vector<std::string> kept_after_error, skipped;
  // One line for the log, e.g. "2 models: added a; unchanged b".
  std::string ToString(int hosted) const;
};

class ModelRegistry {
 public:
  // Loads every regular file ending in ".smm" in `dir`, in name order. A file
  // that fails to load is logged and skipped. NOT_FOUND when `dir` is not a
  // directory; FAILED_PRECONDITION when it holds no loadable model.
  static absl::StatusOr<std::unique_ptr<ModelRegistry>> LoadDirectory(
      const std::string& dir);

  // Loads `dir` again on top of `previous`: a model whose file is unchanged
  // keeps its object (sessions on it go on batching with new ones); a file
  // that fails to load keeps the previous version of its id, if any; a model
  // whose fps exceeds `max_fps` (the scheduler's tick rate; 0: no limit) is
  // skipped. The same errors as LoadDirectory; `previous` is left as it was.
  static absl::StatusOr<std::unique_ptr<ModelRegistry>> Reload(
      const ModelRegistry& previous, const std::string& dir, double max_fps,
      ModelLoadSummary* summary);

  // A registry of models already in memory (tests). Ids must be unique.
  explicit ModelRegistry(std::vector<HostedModel> models);

  // nullptr for an unknown id.
  const HostedModel* Find(std::string_view id) const;
  // The model, or INVALID_ARGUMENT (empty id) / NOT_FOUND naming `field` and
  // listing the hosted ids.
  absl::StatusOr<const HostedModel*> Lookup(const std::string& id,
                                            const std::string& field) const;
  // Whether `model` is one of this registry's objects.
  bool Hosts(const StyleModel* model) const;
  const std::vector<HostedModel>& models() const { return models_; }
  // Highest model frame rate; the scheduler's tick.
  double max_fps() const;

 private:
  static absl::StatusOr<std::unique_ptr<ModelRegistry>> Load(
      const std::string& dir, const ModelRegistry* previous, double max_fps,
      ModelLoadSummary* summary);

  std::vector<HostedModel> models_;  // sorted by id
};

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_MODEL_REGISTRY_H_
