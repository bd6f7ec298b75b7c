#include "models/train/training.h"

#include <limits>

#include "gtest/gtest.h"
#include "models/math/crbm_math.h"
#include "tests/models/test_util.h"

namespace stylemotion {
namespace {

using testing::TwoStyleData;

TEST(TrainCrbm, ContrastiveDivergenceLowersReconstructionErrorOnRealData) {
  const SequenceSet& data = TwoStyleData().sequences;
  CrbmTrainingOptions options;
  options.num_hidden = 60;
  options.order = 4;
  options.epochs = 1;
  auto first = TrainCrbm(data, options);
  ASSERT_TRUE(first.ok()) << first.status();
  std::vector<double> curve;
  options.epochs = 8;
  auto trained = TrainCrbm(data, options, [&](const EpochReport& r) {
    curve.push_back(r.reconstruction_error);
    return true;
  });
  ASSERT_TRUE(trained.ok()) << trained.status();
  ASSERT_EQ(curve.size(), 8u);
  EXPECT_LT(curve.back(), 0.7 * curve.front());
  EXPECT_LT(CrbmReconstructionError(*trained, data, 3),
            CrbmReconstructionError(*first, data, 3));
  EXPECT_TRUE(trained->reduced());
}

TEST(TrainCrbm, FullCrbmLearnsPastToVisibleLinks) {
  CrbmTrainingOptions options;
  options.reduced = false;
  options.num_hidden = 20;
  options.order = 3;
  options.epochs = 2;
  auto trained = TrainCrbm(TwoStyleData().sequences, options);
  ASSERT_TRUE(trained.ok()) << trained.status();
  EXPECT_FALSE(trained->reduced());
  EXPECT_EQ(trained->past_to_visible.cols(), 3 * trained->num_visible());
}

class TrainFcrbmBothVisibleTypes : public ::testing::TestWithParam<bool> {};

TEST_P(TrainFcrbmBothVisibleTypes,
       ContrastiveDivergenceLowersReconstructionErrorOnRealData) {
  const bool binary = GetParam();
  SequenceSet data = TwoStyleData().sequences;
  if (binary) {
    // The HFCRBM top layer sees a reduced CRBM's filtering distribution.
    CrbmTrainingOptions bottom;
    bottom.num_hidden = 50;
    bottom.order = 3;
    bottom.epochs = 3;
    auto w = TrainCrbm(data, bottom);
    ASSERT_TRUE(w.ok());
    for (Matrix& s : data.sequences) s = CrbmFilteringDistribution(*w, s);
  }
  FcrbmTrainingOptions options;
  options.binary_visible = binary;
  options.past_noise = binary ? 0 : 1;
  options.num_hidden = 60;
  options.num_factors = 30;
  options.num_features = 10;
  options.order = 4;
  options.cd_steps = 2;
  options.epochs = 6;
  std::vector<double> curve;
  auto trained = TrainFcrbm(data, options, [&](const EpochReport& r) {
    curve.push_back(r.reconstruction_error);
    return true;
  });
  ASSERT_TRUE(trained.ok()) << trained.status();
  EXPECT_LT(curve.back(), 0.8 * curve.front());
  EXPECT_EQ(trained->binary_visible, binary);
}

INSTANTIATE_TEST_SUITE_P(GaussianAndBinary, TrainFcrbmBothVisibleTypes,
                         ::testing::Bool());

TEST(TrainFcrbm, PastMixIsValidatedDeterministicAndChangesTraining) {
  FcrbmTrainingOptions options;
  options.num_hidden = 20;
  options.num_factors = 10;
  options.num_features = 4;
  options.order = 3;
  options.cd_steps = 1;
  options.epochs = 2;
  options.threads = 1;
  for (float bad : {-0.1f, 1.5f, std::numeric_limits<float>::quiet_NaN()}) {
    options.past_mix = bad;
    const absl::Status status = Validate(options);
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_NE(status.message().find("past_mix"), std::string::npos) << status;
  }
  const SequenceSet& data = TwoStyleData().sequences;
  options.past_mix = 0;
  auto plain = TrainFcrbm(data, options);
  options.past_mix = 0.5f;
  auto mixed = TrainFcrbm(data, options);
  auto again = TrainFcrbm(data, options);
  ASSERT_TRUE(plain.ok() && mixed.ok() && again.ok());
  EXPECT_EQ(mixed->past_factors_b, again->past_factors_b);
  EXPECT_NE(mixed->past_factors_b, plain->past_factors_b);
  EXPECT_TRUE(mixed->past_factors_b.allFinite());
}

TEST(MixPasts, EveryRowBlendsItselfWithAnotherRowByAtMostTheMaximum) {
  const int rows = 6, cols = 4;
  Matrix original(rows, cols);
  for (int r = 0; r < rows; ++r) original.row(r).setConstant(10.0f * r);
  Matrix past = original, scratch;
  Rng rng(3);
  MixPasts(0.5f, &rng, &past, &scratch);
  int mixed_rows = 0;
  for (int r = 0; r < rows; ++r) {
    // Rows are constant, so row r became (1 - m) 10 r + m 10 j for one j != r.
    const float value = past(r, 0);
    EXPECT_TRUE((past.row(r).array() == value).all()) << r;
    bool explained = false;
    for (int j = 0; j < rows && !explained; ++j) {
      if (j == r) continue;
      const float m = (value - 10.0f * r) / (10.0f * (j - r));
      explained = m >= 0 && m <= 0.5f + 1e-6f;
    }
    EXPECT_TRUE(explained) << "row " << r << " = " << value;
    mixed_rows += value != original(r, 0);
  }
  EXPECT_GT(mixed_rows, rows / 2);
}

TEST(Training, IsDeterministicGivenASeed) {
  CrbmTrainingOptions options;
  options.num_hidden = 10;
  options.order = 2;
  options.epochs = 2;
  options.threads = 1;
  auto a = TrainCrbm(TwoStyleData().sequences, options);
  auto b = TrainCrbm(TwoStyleData().sequences, options);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->visible_hidden, b->visible_hidden);
}

TEST(Training, CallbackCanCancel) {
  CrbmTrainingOptions options;
  options.num_hidden = 10;
  options.order = 2;
  options.epochs = 50;
  int calls = 0;
  auto result = TrainCrbm(TwoStyleData().sequences, options,
                          [&](const EpochReport&) { return ++calls < 2; });
  EXPECT_EQ(result.status().code(), absl::StatusCode::kCancelled);
  EXPECT_EQ(calls, 2);
}

TEST(Training, RejectsBadOptionsAndDataWithAMessage) {
  CrbmTrainingOptions crbm;
  crbm.learning_rate = -1;
  auto status = Validate(crbm);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(status.message().find("learning_rate"), std::string::npos)
      << status;
  FcrbmTrainingOptions fcrbm;
  fcrbm.cd_steps = 0;
  EXPECT_NE(Validate(fcrbm).message().find("cd_steps"), std::string::npos);

  SequenceSet data;
  EXPECT_FALSE(TrainCrbm(data, CrbmTrainingOptions{}).ok());
  data.sequences.push_back(Matrix::Ones(20, 3));
  data.sequences[0](5, 1) = std::numeric_limits<float>::quiet_NaN();
  data.labels.push_back(0);
  data.num_labels = 1;
  auto nan = TrainCrbm(data, CrbmTrainingOptions{});
  EXPECT_NE(nan.status().message().find("non-finite"), std::string::npos)
      << nan.status();
  data.sequences[0] = Matrix::Ones(3, 3);
  auto short_data = TrainCrbm(data, CrbmTrainingOptions{});
  EXPECT_NE(short_data.status().message().find("order"), std::string::npos);
}

// Sizes a typo makes huge are refused before anything is allocated.
TEST(Training, RejectsSizesBeyondWhatAModelCanHold) {
  FcrbmTrainingOptions fcrbm;
  fcrbm.num_hidden = 2000000000;
  EXPECT_NE(Validate(fcrbm).message().find("num_hidden = 2000000000"),
            std::string::npos);
  fcrbm = FcrbmTrainingOptions{};
  fcrbm.gate_init_scale = std::numeric_limits<float>::quiet_NaN();
  EXPECT_NE(Validate(fcrbm).message().find("gate_init_scale"),
            std::string::npos);
  // Each within its bound, together over a model's 400M values.
  fcrbm = FcrbmTrainingOptions{};
  fcrbm.num_hidden = 100000;
  fcrbm.num_factors = 100000;
  SequenceSet data;
  data.sequences.push_back(Matrix::Ones(20, 3));
  data.labels.push_back(0);
  data.num_labels = 1;
  const auto huge = TrainFcrbm(data, fcrbm);
  EXPECT_EQ(huge.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(huge.status().message().find("a model holds at most"),
            std::string::npos)
      << huge.status();
}

}  // namespace
}  // namespace stylemotion
