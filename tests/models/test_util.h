// Shared helpers for model tests: the data folder, real subject 105 clips, and
// small models trained on them in a few seconds.
#ifndef STYLEMOTION_TESTS_MODELS_TEST_UTIL_H_
#define STYLEMOTION_TESTS_MODELS_TEST_UTIL_H_

#include <cstdlib>
#include <memory>
#include <string>

#include "gtest/gtest.h"
#include "models/io/model_file.h"
#include "models/math/crbm_math.h"
#include "models/model/model.h"
#include "models/train/training.h"
#include "models/train/training_data.h"

namespace stylemotion::testing {

// STYLEMOTION_DATA_DIR is set by ctest; a test without it fails rather than
// skips.
inline std::string DataDir() {
  const char* dir = std::getenv("STYLEMOTION_DATA_DIR");
  EXPECT_NE(dir, nullptr)
      << "STYLEMOTION_DATA_DIR is not set (run through ctest)";
  return dir == nullptr ? std::string() : std::string(dir);
}

inline std::string SourceDir() {
  const char* dir = std::getenv("STYLEMOTION_SOURCE_DIR");
  EXPECT_NE(dir, nullptr)
      << "STYLEMOTION_SOURCE_DIR is not set (run through ctest)";
  return dir == nullptr ? std::string() : std::string(dir);
}

inline const TrainingData& TwoStyleData() {
  static const TrainingData* data = [] {
    auto clips = ParseStyleClips("105_19=march,105_17=quickwalk");
    auto loaded = LoadTrainingData(DataDir(), *clips);
    EXPECT_TRUE(loaded.ok()) << loaded.status();
    return new TrainingData(loaded.ok() ? *std::move(loaded) : TrainingData{});
  }();
  return *data;
}

// The committed default HFCRBM (models/trained), loaded once.
inline std::shared_ptr<const StyleModel> DefaultHfcrbm() {
  static const std::shared_ptr<const StyleModel> model = [] {
    auto loaded =
        ReadModelFile(SourceDir() + "/models/trained/default_hfcrbm.smm");
    EXPECT_TRUE(loaded.ok()) << loaded.status();
    return std::make_shared<const StyleModel>(loaded.ok() ? *std::move(loaded)
                                                          : StyleModel{});
  }();
  return model;
}

// A small model of either kind trained for a few epochs on March and QuickWalk.
inline std::shared_ptr<const StyleModel> SmallModel(ModelKind kind) {
  const TrainingData& data = TwoStyleData();
  auto model = std::make_shared<StyleModel>();
  model->kind = kind;
  model->features = data.features;
  model->skeleton = data.skeleton;
  model->style_names = data.style_names;
  model->seed_clips = data.seed_clips;
  model->fps = data.fps;
  model->defaults.gibbs_iterations = *GibbsCount::Create(10, "test");
  SequenceSet top = data.sequences;
  if (kind == ModelKind::kHfcrbm) {
    CrbmTrainingOptions bottom;
    bottom.num_hidden = 40;
    bottom.order = 4;
    bottom.epochs = 5;
    bottom.learning_rate =
        1e-2f;  // few epochs: learn fast enough to couple the layers
    model->bottom = *TrainCrbm(data.sequences, bottom);
    for (Matrix& s : top.sequences)
      s = CrbmFilteringDistribution(model->bottom, s);
  }
  FcrbmTrainingOptions options;
  options.binary_visible = kind == ModelKind::kHfcrbm;
  options.past_noise = options.binary_visible ? 0 : 1;
  options.num_hidden = 40;
  options.num_factors = 20;
  options.num_features = 10;
  options.order = 4;
  options.epochs = 5;
  options.cd_steps = 2;
  model->fcrbm = *TrainFcrbm(top, options);
  return model;
}

}  // namespace stylemotion::testing

#endif  // STYLEMOTION_TESTS_MODELS_TEST_UTIL_H_
