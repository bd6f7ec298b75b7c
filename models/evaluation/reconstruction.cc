#include "models/evaluation/reconstruction.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "models/evaluation/motion_measures.h"
#include "models/math/crbm_math.h"
#include "models/motion/preprocessing.h"

namespace stylemotion::evaluation {

absl::StatusOr<std::vector<ReconstructionSkating>> MeasureBottomReconstruction(
    const StyleModel& hfcrbm, const Judge& judge) {
  if (hfcrbm.kind != ModelKind::kHfcrbm) {
    return absl::InvalidArgumentError(
        "the bottom-layer reconstruction needs an HFCRBM");
  }
  const CrbmWeights& bottom = hfcrbm.bottom;
  const MeasureSettings& settings = judge.measure_settings();
  std::vector<ReconstructionSkating> rows;
  for (const SeedClip& clip : hfcrbm.seed_clips) {
    const int frames = static_cast<int>(clip.frames.rows()) - bottom.order;
    if (frames < 2) continue;
    // The filtering distribution starts at frame `order`; compare from there.
    const Matrix data = clip.frames.bottomRows(frames);
    const Matrix hidden = CrbmFilteringDistribution(bottom, clip.frames);
    Matrix decoded = hidden * bottom.visible_hidden;
    decoded.rowwise() += bottom.visible_bias.transpose();
    const auto skating = [&](const Matrix& features) {
      const MatrixD poses =
          BodyCentredToPoses(DenormalizeFeatures(hfcrbm.features, features));
      return FootSkating(FootPoints(hfcrbm.skeleton, poses), hfcrbm.fps,
                         settings.foot_rest_heights);
    };
    // Features are in channel order, so the root's come first.
    const int root_features = static_cast<int>(
        std::count_if(hfcrbm.features.kept_channels.begin(),
                      hfcrbm.features.kept_channels.end(),
                      [](int channel) { return channel < kRootChannels; }));
    Matrix decoded_joints = decoded;
    decoded_joints.leftCols(root_features) = data.leftCols(root_features);
    Matrix decoded_root = data;
    decoded_root.leftCols(root_features) = decoded.leftCols(root_features);
    rows.push_back({clip.name, frames, skating(data), skating(decoded),
                    skating(decoded_joints), skating(decoded_root),
                    (decoded - data).squaredNorm() / frames});
  }
  return rows;
}

std::string ReconstructionToMarkdown(
    const std::vector<ReconstructionSkating>& rows) {
  std::string out =
      "| Style | Frames | Foot skating, data (m/s) | Foot skating, bottom "
      "layer's reconstruction (m/s) | Ratio | Decoded joints, data's root "
      "(m/s) | Data's joints, decoded root (m/s) | Reconstruction error per "
      "frame |\n|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const ReconstructionSkating& r : rows) {
    absl::StrAppend(
        &out,
        absl::StrFormat(
            "| %s | %d | %.3f | %.3f | %.1fx | %.3f | %.3f | %.2f |\n", r.style,
            r.frames, r.data_skating, r.reconstructed_skating,
            r.data_skating > 0 ? r.reconstructed_skating / r.data_skating : 0.0,
            r.decoded_joints_skating, r.decoded_root_skating,
            r.reconstruction_error));
  }
  return out;
}

}  // namespace stylemotion::evaluation
