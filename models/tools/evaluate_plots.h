// The figures stylemotion-evaluate draws beside its tables: every pair's
// style position (--position_plot) and one pair's net speed and ankle lift
// against the blend weight (--weight_plot).
#ifndef STYLEMOTION_MODELS_TOOLS_EVALUATE_PLOTS_H_
#define STYLEMOTION_MODELS_TOOLS_EVALUATE_PLOTS_H_

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "models/evaluation/experiment.h"
#include "models/evaluation/judge.h"
#include "models/model/model.h"

namespace stylemotion::evaluation {

// C4's position t of every pair's seed-1 blend, pairs sorted by the real
// linear blend's, with the band that passes.
absl::Status WritePositionPlot(const ExperimentResult& result,
                               const std::string& path);

// "a:b", two different styles of `clips`, as indices; `flag` names the flag
// in the error.
absl::StatusOr<std::pair<int, int>> ParseStylePair(const RealClips& clips,
                                                   const std::string& flag,
                                                   const std::string& pair);

// Net speed and ankle lift of styles a and b blended at weights 0, 0.1, ... 1
// of b: the real linear blend and HFCRBM multi-path, raw and served
// (experiment.served_cleanup). Writes <prefix>_net_speed.png and
// <prefix>_ankle_lift.png and returns their paths.
absl::StatusOr<std::vector<std::string>> WriteWeightPlots(
    std::shared_ptr<const StyleModel> fcrbm,
    std::shared_ptr<const StyleModel> hfcrbm, const Judge& judge,
    const ExperimentOptions& experiment, int a, int b,
    const std::string& prefix);

}  // namespace stylemotion::evaluation

#endif  // STYLEMOTION_MODELS_TOOLS_EVALUATE_PLOTS_H_
