// stylemotion-evaluate --gibbs_sweep: the experiment at each Gibbs iteration
// count, for the quality-against-cost curve (docs/PERFORMANCE.md, "Gibbs
// iterations: quality against cost").
#ifndef STYLEMOTION_MODELS_TOOLS_EVALUATE_GIBBS_SWEEP_H_
#define STYLEMOTION_MODELS_TOOLS_EVALUATE_GIBBS_SWEEP_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "models/evaluation/experiment.h"
#include "models/evaluation/judge.h"
#include "models/model/model.h"

namespace stylemotion::evaluation {

// One experiment's summaries at one count.
struct GibbsSweepPoint {
  int gibbs_iterations = 0;
  std::vector<ApproachSummary> summaries;
};

// Runs `experiment` once per count of `counts` (each > 0), in that order.
absl::StatusOr<std::vector<GibbsSweepPoint>> RunGibbsSweep(
    std::shared_ptr<const StyleModel> fcrbm,
    std::shared_ptr<const StyleModel> hfcrbm, const Judge& judge,
    ExperimentOptions experiment, const std::vector<int>& counts);

// One row per count and approach: success, per seed, one-hot, the measures.
std::string GibbsSweepToMarkdown(const std::vector<GibbsSweepPoint>& points);

// Success (and one-hot success) of every approach against the count, the
// counts evenly spaced as labels; approaches at 0% at every count (raw
// output) are left out, the table has them.
absl::Status WriteGibbsSweepPlot(const std::vector<GibbsSweepPoint>& points,
                                 const std::string& path);

}  // namespace stylemotion::evaluation

#endif  // STYLEMOTION_MODELS_TOOLS_EVALUATE_GIBBS_SWEEP_H_
