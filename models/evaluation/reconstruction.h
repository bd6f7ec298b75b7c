// Where the raw output's foot skating comes from: the HFCRBM's bottom layer
// alone. Each of the model's seed clips (its training data) is measured as it
// is and after the reduced CRBM encodes it (the filtering distribution the top
// layer is trained on) and decodes it (the mean, as generation does), with the
// judge's own skating measure. No top layer, no sampling: what is left is what
// any generated clip inherits from the decoder. Two mixed clips split the
// blame: the decoded joints with the data's root channels, and the data's
// joints with the decoded root channels.
#ifndef STYLEMOTION_MODELS_EVALUATION_RECONSTRUCTION_H_
#define STYLEMOTION_MODELS_EVALUATION_RECONSTRUCTION_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "models/evaluation/judge.h"
#include "models/model/model.h"

namespace stylemotion::evaluation {

struct ReconstructionSkating {
  std::string style;
  int frames = 0;                     // frames measured (after the first order)
  double data_skating = 0;            // m/s, the seed clip as it is
  double reconstructed_skating = 0;   // m/s, after encode + decode
  double decoded_joints_skating = 0;  // m/s, decoded joints, data's root
  double decoded_root_skating = 0;    // m/s, data's joints, decoded root
  double reconstruction_error = 0;    // sum of squared feature errors per frame
};

// One row per seed clip. Fails for a model that is not an HFCRBM.
absl::StatusOr<std::vector<ReconstructionSkating>> MeasureBottomReconstruction(
    const StyleModel& hfcrbm, const Judge& judge);

std::string ReconstructionToMarkdown(
    const std::vector<ReconstructionSkating>& rows);

}  // namespace stylemotion::evaluation

#endif  // STYLEMOTION_MODELS_EVALUATION_RECONSTRUCTION_H_
