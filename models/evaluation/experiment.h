// The paper's experiment (section 6) with the automatic judge: every
// interpolation approach on every ordered pair of styles at 50/50, seeded by
// the first style, for several RNG seeds, plus the one-hot reconstructions;
// summaries, JSON and markdown.
#ifndef STYLEMOTION_MODELS_EVALUATION_EXPERIMENT_H_
#define STYLEMOTION_MODELS_EVALUATION_EXPERIMENT_H_

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "models/evaluation/judge.h"
#include "models/model/model.h"
#include "models/motion/foot_contact.h"

namespace stylemotion::evaluation {

enum class Approach {
  kFcrbmLabel,
  kFcrbmMultiPath,
  kHfcrbmLabel,
  kHfcrbmMultiPath,
  kAnimationBlend,  // reference row, not in the paper
  // The model approaches' served output: the same clips after the server's
  // foot-contact cleanup (models/motion/foot_contact.h), judged in rows of
  // their own.
  kFcrbmLabelServed,
  kFcrbmMultiPathServed,
  kHfcrbmLabelServed,
  kHfcrbmMultiPathServed,
};
inline constexpr Approach kAllApproaches[] = {
    Approach::kFcrbmLabel, Approach::kFcrbmMultiPath, Approach::kHfcrbmLabel,
    Approach::kHfcrbmMultiPath, Approach::kAnimationBlend};
// The approaches a caller can ask for (served rows follow from `served`).
const char* ApproachToString(Approach approach);  // "fcrbm_label", ...
std::optional<Approach> StringToApproach(std::string_view name);
const char* ApproachTitle(Approach approach);  // "FCRBM style-label", ...
// The paper's success rate (percent), or a negative value for rows the paper
// did not have.
double PaperSuccessPercent(Approach approach);
bool IsServed(Approach approach);
// The served row of a model approach (itself for the blend and served rows).
Approach ServedOf(Approach approach);

// How the model approaches generate (the animation blend ignores it).
struct GenerationSettings {
  int gibbs_iterations = 0;  // per frame; 0: each model's default
  // Chains pass hidden probabilities instead of samples (no sampling noise).
  bool mean_field = false;
  // Where in style a's seed clip the seed window starts: 0 = its first frame
  // (the paper's "partial sequence of one motion"), 1 = as late as it fits.
  double seed_position = 0;
};

absl::Status Validate(const GenerationSettings& settings);

struct ExperimentOptions {
  std::vector<std::string> styles;  // empty: every style of the models
  std::vector<Approach> approaches = {std::begin(kAllApproaches),
                                      std::end(kAllApproaches)};
  int seeds = 3;                    // RNG seeds 1..seeds
  double seconds = kWindowSeconds;  // judged motion after the seed
  GenerationSettings generation;
  int threads = 2;
  bool one_hot = true;  // also the one-hot reconstructions
  // Also judges each model clip after foot-contact cleanup, as the server
  // streams it by default, in rows of their own.
  bool served = true;
  // The cleanup of the served rows (the server's default unless changed).
  FootContactOptions served_cleanup;
  // Called after every run (from a worker thread, serialised).
  std::function<void(int done, int total, const std::string& what)> progress;
};

absl::Status Validate(const ExperimentOptions& options);

// The raw clip of one run: `frames` pose rows blending the judge's styles a
// and b (indices into `clips`; a == b: one-hot) with weight_a on a, seeded by
// a. A model approach generates after a's seed clip with the model it uses,
// as `generation` says; the animation blend time-warps the
// two real clips, starting at gait cycle seed - 1.
absl::StatusOr<MatrixD> BlendClip(
    Approach approach, const RealClips& clips,
    const std::shared_ptr<const StyleModel>& fcrbm,
    const std::shared_ptr<const StyleModel>& hfcrbm, int a, int b,
    double weight_a, uint64_t seed, int frames,
    const GenerationSettings& generation);

bool UsesHfcrbm(Approach approach);
InterpolationMode ModeOf(Approach approach);

// One generated (or blended) clip and its verdict. Style indices are the
// judge's.
struct ExperimentRun {
  Approach approach = Approach::kHfcrbmMultiPath;
  int a = 0;
  int b = 0;  // == a for a one-hot run
  uint64_t seed = 1;
  Verdict verdict;
  bool one_hot() const { return a == b; }
};

struct ApproachSummary {
  Approach approach = Approach::kHfcrbmMultiPath;
  int blend_runs = 0;
  int blend_successes = 0;
  double success_rate = 0;                 // over all blend runs
  std::vector<double> seed_success_rates;  // per seed, over the blends
  double c1_rate = 0, c2_rate = 0, c3_rate = 0, c4_rate = 0,
         c5_rate = 0;     // blend pass rates
  double c4_v1_rate = 0;  // diagnostic: the issue-4 C4's pass rate
  std::map<std::string, double> check_pass_rates;  // per Check name
  // Diagnostic, not a success rate: blend runs whose only failed check is this
  // one.
  std::map<std::string, int> sole_failures;
  int one_hot_runs = 0;
  int one_hot_successes = 0;
  // [a][b] successes out of `seeds` over the experiment's styles; the diagonal
  // holds the one-hot runs (-1 when not run).
  Eigen::MatrixXi grid;
  // Measures over the blend runs (Verdict's reported measures).
  double median_heading_drift = 0;  // deg/s
  double max_heading_drift = 0;     // deg/s
  double median_foot_skating = 0;   // m/s
  double median_skating_ratio = 0;  // of root ground speed
  double median_net_speed_ratio = 0;
  double min_net_speed_ratio = 0;
  double median_jitter_ratio = 0;
  double max_jitter_ratio = 0;
};

struct ExperimentResult {
  std::vector<std::string> styles;  // the experiment's styles (judge order)
  std::vector<int> style_indices;   // into the judge's clips
  int seeds = 0;
  double seconds = 0;
  int fcrbm_gibbs = 0, hfcrbm_gibbs = 0;
  GenerationSettings generation;  // as asked (gibbs 0: the defaults above)
  std::vector<ExperimentRun> runs;
  std::vector<ApproachSummary> summaries;
  double real_median_foot_skating = 0;  // medians over the styles' references
  double real_median_heading_drift =
      0;                              // deg/s over steady (turn-free) walking
  double real_max_heading_drift = 0;  // deg/s, the style that drifts most
  double real_median_skating_ratio = 0;  // skating / root speed, references
  double wall_seconds = 0;
};

// Runs the experiment. Both models must have the judge's styles (by name).
absl::StatusOr<ExperimentResult> RunExperiment(
    std::shared_ptr<const StyleModel> fcrbm,
    std::shared_ptr<const StyleModel> hfcrbm, const Judge& judge,
    const ExperimentOptions& options);

// Heading drift (deg/s) of a real clip's steady walking: each steady range of
// at least 2 s, weighted by its length.
double SteadyHeadingDrift(const RealClip& clip, double fps);

std::string ExperimentToJson(const ExperimentResult& result,
                             const Judge& judge);
// The report's tables; `image_dir` (relative to the markdown file) names the
// heat maps "heatmap_<approach>.png" when not empty.
std::string ExperimentToMarkdown(const ExperimentResult& result,
                                 const Judge& judge,
                                 const std::string& image_dir);

}  // namespace stylemotion::evaluation

#endif  // STYLEMOTION_MODELS_EVALUATION_EXPERIMENT_H_
