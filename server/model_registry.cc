#include "server/model_registry.h"

#include <algorithm>
#include <filesystem>
#include <system_error>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "models/base/log.h"
#include "models/model_file.h"

namespace stylemotion::server {

absl::StatusOr<std::unique_ptr<ModelRegistry>> ModelRegistry::LoadDirectory(
    const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code error;
  if (!fs::is_directory(dir, error)) {
    return absl::NotFoundError(
        absl::StrCat("models_dir '", dir, "' is not a directory"));
  }
  std::vector<fs::path> files;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, error)) {
    if (entry.is_regular_file(error) && entry.path().extension() == ".smm") {
      files.push_back(entry.path());
    }
  }
  if (error) {
    return absl::NotFoundError(
        absl::StrCat("cannot list models_dir '", dir, "': ", error.message()));
  }
  std::sort(files.begin(), files.end());
  std::vector<HostedModel> models;
  for (const fs::path& file : files) {
    absl::StatusOr<StyleModel> loaded = ReadModelFile(file.string());
    if (!loaded.ok()) {
      LogWarning("skipping model file ",
                 file.string(),
                 ": ",
                 loaded.status().ToString());
      continue;
    }
    HostedModel hosted;
    hosted.id = file.stem().string();
    hosted.path = file.string();
    hosted.model = std::make_shared<const StyleModel>(*std::move(loaded));
    const StyleModel& m = *hosted.model;
    LogInfo("loaded model ",
            hosted.id,
            " (",
            ModelKindToString(m.kind),
            ", ",
            m.fps,
            " fps, ",
            m.skeleton.num_bones(),
            " joints, ",
            m.seed_clips.size(),
            " seed clips) styles: ",
            absl::StrJoin(m.style_names, ", "));
    models.push_back(std::move(hosted));
  }
  if (models.empty()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "models_dir '", dir, "' holds no loadable *.smm model file"));
  }
  return std::make_unique<ModelRegistry>(std::move(models));
}

ModelRegistry::ModelRegistry(std::vector<HostedModel> models)
    : models_(std::move(models)) {
  std::sort(
      models_.begin(),
      models_.end(),
      [](const HostedModel& a, const HostedModel& b) { return a.id < b.id; });
}

const HostedModel* ModelRegistry::Find(std::string_view id) const {
  for (const HostedModel& hosted : models_) {
    if (hosted.id == id) return &hosted;
  }
  return nullptr;
}

absl::StatusOr<const HostedModel*> ModelRegistry::Lookup(
    const std::string& id, const std::string& field) const {
  if (id.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, " is empty; use an id from ListModels"));
  }
  const HostedModel* hosted = Find(id);
  if (hosted == nullptr) {
    std::vector<std::string> ids;
    for (const HostedModel& m : models_) ids.push_back(m.id);
    return absl::NotFoundError(
        absl::StrCat(field,
                     " = '",
                     id,
                     "' is not a model of this server; it has: ",
                     absl::StrJoin(ids, ", ")));
  }
  return hosted;
}

double ModelRegistry::max_fps() const {
  double fps = 0;
  for (const HostedModel& hosted : models_)
    fps = std::max(fps, hosted.model->fps);
  return fps > 0 ? fps : 30;
}

}  // namespace stylemotion::server
