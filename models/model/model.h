// A trained StyleMotion model: weights plus everything needed to turn features
// back into motion on a skeleton, the style names, seed clips and provenance.
// This is what a model file holds (model_file.h) and what the generator runs.
#ifndef STYLEMOTION_MODELS_MODEL_MODEL_H_
#define STYLEMOTION_MODELS_MODEL_MODEL_H_

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "models/math/eigen_types.h"
#include "models/math/interaction_cache.h"
#include "models/math/packed_weights.h"
#include "models/math/weights.h"
#include "models/mocap/humanoid_rig.h"
#include "models/mocap/skeleton.h"
#include "models/model/gibbs_count.h"
#include "models/motion/foot_contact.h"
#include "models/motion/preprocessing.h"

namespace stylemotion {

enum class ModelKind { kFcrbm, kHfcrbm };
const char* ModelKindToString(ModelKind kind);  // "fcrbm", "hfcrbm"
std::optional<ModelKind> StringToModelKind(std::string_view name);

// How a fractional style vector is realised (paper section 4).
enum class InterpolationMode {
  kStyleLabel,  // one chain with the fractional label
  kMultiPath,   // one one-hot path per style with weight > 0, outputs averaged
};
const char* InterpolationModeToString(
    InterpolationMode mode);  // "label", "multipath"
std::optional<InterpolationMode> StringToInterpolationMode(
    std::string_view name);

// A clip of normalised training features that can seed generation.
struct SeedClip {
  std::string name;  // e.g. "march"
  int style = 0;     // index into StyleModel::style_names
  Matrix frames;     // T x num_features
};

struct GenerationDefaults {
  GibbsCount gibbs_iterations = GibbsCount::ReferenceDefault();
  float init_noise = 0.05f;  // v_t starts at v_{t-1} + init_noise * N(0, 1)
};

// Where a model came from.
struct Provenance {
  std::string trainer_command;
  std::string created_utc;
  double training_seconds = 0;
  // One line per clip: "105_19.amc bytes=... fnv1a64=... style=march ...".
  std::vector<std::string> data_files;
  std::map<std::string, std::string> hyperparameters;
  std::vector<double>
      bottom_curve;  // reconstruction error per epoch (HFCRBM bottom)
  std::vector<double> top_curve;  // per epoch of the FCRBM / top layer
  std::string data_treatment;     // how standing and turns were handled
};

struct StyleModel {
  ModelKind kind = ModelKind::kFcrbm;
  FcrbmWeights fcrbm;  // the FCRBM, or the HFCRBM's top layer
  CrbmWeights bottom;  // HFCRBM only: the reduced CRBM
  FeatureSpec features;
  mocap::Skeleton skeleton;
  std::vector<std::string> style_names;
  std::vector<SeedClip> seed_clips;
  // Per style (indexed like style_names), measured on its clip: its standing
  // pose in body-centred channels (features.channel_count, velocities 0),
  // what a served stop ends in (stop_start_blend.h), and its fastest turn
  // (deg/s), the pace its served walk turns at (steering.h). Empty when the
  // file has none: such a model serves no stops and turns at 60 deg/s.
  std::vector<std::vector<double>> standing_poses;
  std::vector<double> turn_degrees_per_second;
  double fps = 30;
  GenerationDefaults defaults;
  Provenance provenance;
  // Derived at load time by PrepareForGeneration (below); not in
  // the file.
  std::shared_ptr<const InteractionCache> interaction_cache;
  // Also derived: the chain's weights (and the interaction cache) packed for
  // the generator's products (packed_weights.h).
  std::shared_ptr<const PackedFcrbmWeights> packed_fcrbm;
  // Also derived at load time: where this skeleton's feet touch the ground,
  // for foot-contact cleanup (foot_contact.h); null when the skeleton has no
  // CMU foot bones.
  std::shared_ptr<const FootContactCalibration> foot_contact;
  // Also derived: the skeleton retargeted to a T-pose humanoid
  // (humanoid_rig.h); null when it has not the CMU joints.
  std::shared_ptr<const mocap::HumanoidRig> humanoid_rig;

  int num_styles() const { return static_cast<int>(style_names.size()); }
  // Frames of real motion a seed needs: the top order, plus the bottom order
  // whose filtering distribution feeds the top layer.
  int seed_frames() const {
    return kind == ModelKind::kHfcrbm ? bottom.order + fcrbm.order
                                      : fcrbm.order;
  }
  int FindStyle(std::string_view name) const;
  const SeedClip* FindSeedClip(std::string_view name) const;
  // The seed clip a generation starts from when none is named: the clip of the
  // first style with weight > 0, else the first clip; null without clips.
  const SeedClip* DefaultSeedClip(const std::vector<float>& style) const;
};

// Derived state for generation, computed once per loaded model and never stored
// in the file: the interaction cache when collapsing pays
// (interaction_cache.h), the packed chain weights (packed_weights.h), and the
// foot-contact calibration when the skeleton
// has feet (foot_contact.h).
void PrepareForGeneration(StyleModel* model);

// Foot contact calibrated on the model's seed clips (its training data,
// decoded to poses); fails when the skeleton lacks a foot bone or the model
// has no seed clip.
absl::StatusOr<FootContactCalibration> CalibrateFootContact(
    const StyleModel& model, const FootContactOptions& options = {});

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_MODEL_MODEL_H_
