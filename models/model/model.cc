#include "models/model/model.h"

#include "common/mode_names.h"
#include "models/math/interaction_cache.h"
#include "models/motion/foot_contact.h"

namespace stylemotion {

const char* ModelKindToString(ModelKind kind) {
  return kind == ModelKind::kHfcrbm ? "hfcrbm" : "fcrbm";
}

std::optional<ModelKind> StringToModelKind(std::string_view name) {
  if (name == "fcrbm") return ModelKind::kFcrbm;
  if (name == "hfcrbm") return ModelKind::kHfcrbm;
  return std::nullopt;
}

const char* InterpolationModeToString(InterpolationMode mode) {
  return mode == InterpolationMode::kMultiPath ? kMultiPathModeName
                                               : kStyleLabelModeName;
}

std::optional<InterpolationMode> StringToInterpolationMode(
    std::string_view name) {
  const std::optional<bool> multi_path = ParseMultiPathModeName(name);
  if (!multi_path) return std::nullopt;
  return *multi_path ? InterpolationMode::kMultiPath
                     : InterpolationMode::kStyleLabel;
}

int StyleModel::FindStyle(std::string_view name) const {
  for (int i = 0; i < num_styles(); ++i) {
    if (style_names[i] == name) return i;
  }
  return -1;
}

const SeedClip* StyleModel::FindSeedClip(std::string_view name) const {
  for (const SeedClip& clip : seed_clips) {
    if (clip.name == name) return &clip;
  }
  return nullptr;
}

const SeedClip* StyleModel::DefaultSeedClip(
    const std::vector<float>& style) const {
  if (seed_clips.empty()) return nullptr;
  for (size_t s = 0; s < style.size(); ++s) {
    if (style[s] <= 0) continue;
    for (const SeedClip& clip : seed_clips) {
      if (clip.style == static_cast<int>(s)) return &clip;
    }
    break;
  }
  return &seed_clips.front();
}

void PrepareForGeneration(StyleModel* model) {
  model->interaction_cache = CollapsingPays(model->fcrbm)
                                 ? BuildInteractionCache(model->fcrbm)
                                 : nullptr;
  model->packed_fcrbm =
      PackFcrbmWeights(model->fcrbm, model->interaction_cache.get());
  absl::StatusOr<FootContactCalibration> foot_contact =
      CalibrateFootContact(*model);
  model->foot_contact =
      foot_contact.ok()
          ? std::make_shared<const FootContactCalibration>(*foot_contact)
          : nullptr;
  absl::StatusOr<mocap::HumanoidRig> rig =
      mocap::HumanoidRig::Create(model->skeleton);
  model->humanoid_rig =
      rig.ok() ? std::make_shared<const mocap::HumanoidRig>(*std::move(rig))
               : nullptr;
}

absl::StatusOr<FootContactCalibration> CalibrateFootContact(
    const StyleModel& model, const FootContactOptions& options) {
  std::vector<MatrixD> clips;
  clips.reserve(model.seed_clips.size());
  for (const SeedClip& clip : model.seed_clips) {
    clips.push_back(
        BodyCentredToPoses(DenormalizeFeatures(model.features, clip.frames)));
  }
  return CalibrateFootContact(model.skeleton, clips, model.fps, options);
}

}  // namespace stylemotion
