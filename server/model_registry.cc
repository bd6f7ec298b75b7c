#include "server/model_registry.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "common/log.h"
#include "models/io/model_file.h"

namespace stylemotion::server {

namespace {

namespace fs = std::filesystem;

absl::StatusOr<ModelFileIdentity> IdentityOf(const fs::path& file) {
  struct stat st;
  if (::stat(file.c_str(), &st) != 0) {
    return absl::NotFoundError(absl::StrCat("cannot stat ", file.string(), ": ",
                                            std::strerror(errno)));
  }
  ModelFileIdentity id;
  id.device = st.st_dev;
  id.inode = st.st_ino;
  id.size = static_cast<int64_t>(st.st_size);
  id.mtime_ns =
      static_cast<int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
  id.ctime_ns =
      static_cast<int64_t>(st.st_ctim.tv_sec) * 1000000000 + st.st_ctim.tv_nsec;
  return id;
}

// The model in `file`, or why it cannot be hosted.
absl::StatusOr<std::shared_ptr<const StyleModel>> LoadModel(
    const fs::path& file, double max_fps) {
  absl::StatusOr<StyleModel> loaded = ReadModelFile(file.string());
  if (!loaded.ok()) return loaded.status();
  if (max_fps > 0 && loaded->fps > max_fps * (1 + 1e-9)) {
    return absl::FailedPreconditionError(absl::StrCat(
        "its ", loaded->fps, " fps is above the ", max_fps,
        " fps the running scheduler ticks at; restart the server to host it"));
  }
  return std::make_shared<const StyleModel>(*std::move(loaded));
}

void LogLoaded(const HostedModel& hosted) {
  const StyleModel& m = *hosted.model;
  LogInfo("loaded model ", hosted.id, " (", ModelKindToString(m.kind), ", ",
          m.fps, " fps, ", m.skeleton.num_bones(), " joints, ",
          m.seed_clips.size(),
          " seed clips) styles: ", absl::StrJoin(m.style_names, ", "));
}

}  // namespace

bool ModelFileIdentity::operator==(const ModelFileIdentity& other) const {
  return device == other.device && inode == other.inode && size == other.size &&
         mtime_ns == other.mtime_ns && ctime_ns == other.ctime_ns;
}

std::string ModelLoadSummary::ToString(int hosted) const {
  std::string line = absl::StrCat(hosted, hosted == 1 ? " model" : " models");
  const auto add = [&line](const char* what,
                           const std::vector<std::string>& ids) {
    if (!ids.empty())
      absl::StrAppend(&line, "; ", what, " ", absl::StrJoin(ids, ", "));
  };
  add("added", added);
  add("replaced", replaced);
  add("unchanged", unchanged);
  add("removed", removed);
  add("kept the previous version after an error:", kept_after_error);
  add("skipped", skipped);
  return line;
}

absl::StatusOr<std::unique_ptr<ModelRegistry>> ModelRegistry::LoadDirectory(
    const std::string& dir) {
  ModelLoadSummary summary;
  return Load(dir, /*previous=*/nullptr, /*max_fps=*/0, &summary);
}

absl::StatusOr<std::unique_ptr<ModelRegistry>> ModelRegistry::Reload(
    const ModelRegistry& previous, const std::string& dir, double max_fps,
    ModelLoadSummary* summary) {
  *summary = ModelLoadSummary();
  return Load(dir, &previous, max_fps, summary);
}

absl::StatusOr<std::unique_ptr<ModelRegistry>> ModelRegistry::Load(
    const std::string& dir, const ModelRegistry* previous, double max_fps,
    ModelLoadSummary* summary) {
  std::error_code error;
  if (!fs::is_directory(dir, error)) {
    return absl::NotFoundError(
        absl::StrCat("models_dir '", dir, "' is not a directory"));
  }
  // Error codes, not exceptions: a listing that fails half way (on SIGHUP, in
  // a running server) is an error status. An entry that cannot be stat'ed (a
  // dangling *.smm link) is left out, as any other non-file.
  std::vector<fs::path> files;
  fs::directory_iterator it(dir, error);
  for (; !error && it != fs::directory_iterator(); it.increment(error)) {
    std::error_code entry_error;
    if (it->is_regular_file(entry_error) && it->path().extension() == ".smm") {
      files.push_back(it->path());
    }
  }
  if (error) {
    return absl::NotFoundError(
        absl::StrCat("cannot list models_dir '", dir, "': ", error.message()));
  }
  std::sort(files.begin(), files.end());
  std::vector<HostedModel> models;
  for (const fs::path& file : files) {
    const std::string id = file.stem().string();
    const HostedModel* before =
        previous == nullptr ? nullptr : previous->Find(id);
    // Stat before reading: a file replaced in between is read new and loaded
    // again at the next reload, never served stale.
    absl::StatusOr<ModelFileIdentity> identity = IdentityOf(file);
    if (before != nullptr && identity.ok() && *identity == before->file) {
      models.push_back(*before);
      summary->unchanged.push_back(id);
      continue;
    }
    absl::StatusOr<std::shared_ptr<const StyleModel>> model =
        identity.ok() ? LoadModel(file, max_fps)
                      : absl::StatusOr<std::shared_ptr<const StyleModel>>(
                            identity.status());
    if (!model.ok()) {
      if (before != nullptr) {
        LogWarning("cannot reload model file ", file.string(), ": ",
                   model.status().ToString(),
                   "; still serving the version loaded before");
        models.push_back(*before);
        summary->kept_after_error.push_back(id);
      } else {
        LogWarning("skipping model file ", file.string(), ": ",
                   model.status().ToString());
        summary->skipped.push_back(id);
      }
      continue;
    }
    HostedModel hosted;
    hosted.id = id;
    hosted.path = file.string();
    hosted.file = *identity;
    hosted.model = *std::move(model);
    LogLoaded(hosted);
    (before == nullptr ? summary->added : summary->replaced).push_back(id);
    models.push_back(std::move(hosted));
  }
  if (models.empty()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "models_dir '", dir, "' holds no loadable *.smm model file"));
  }
  if (previous != nullptr) {
    for (const HostedModel& hosted : previous->models()) {
      const bool still_there =
          std::any_of(models.begin(), models.end(),
                      [&](const HostedModel& m) { return m.id == hosted.id; });
      if (!still_there) summary->removed.push_back(hosted.id);
    }
  }
  return std::make_unique<ModelRegistry>(std::move(models));
}

ModelRegistry::ModelRegistry(std::vector<HostedModel> models)
    : models_(std::move(models)) {
  std::sort(
      models_.begin(), models_.end(),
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
    return absl::NotFoundError(absl::StrCat(
        field, " = '", id,
        "' is not a model of this server; it has: ", absl::StrJoin(ids, ", ")));
  }
  return hosted;
}

bool ModelRegistry::Hosts(const StyleModel* model) const {
  return std::any_of(models_.begin(), models_.end(),
                     [model](const HostedModel& hosted) {
                       return hosted.model.get() == model;
                     });
}

double ModelRegistry::max_fps() const {
  double fps = 0;
  for (const HostedModel& hosted : models_)
    fps = std::max(fps, hosted.model->fps);
  return fps > 0 ? fps : 30;
}

}  // namespace stylemotion::server
