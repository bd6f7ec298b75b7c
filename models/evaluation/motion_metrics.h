// Measurements of walking motion used by the tests and the evaluation judge:
// the gait signal and its dominant period, and joint-angle spread.
#ifndef STYLEMOTION_MODELS_EVALUATION_MOTION_METRICS_H_
#define STYLEMOTION_MODELS_EVALUATION_MOTION_METRICS_H_

#include <string>
#include <vector>

#include "models/math/eigen_types.h"
#include "models/mocap/skeleton.h"

namespace stylemotion {

// Per frame, the forward offset of the left foot from the right one, in the
// body's heading frame (forward = perpendicular to the hip line on the ground).
// It swings with one period per gait cycle (two steps).
std::vector<double> GaitSignal(const mocap::Skeleton& skeleton,
                               const MatrixD& poses);

struct GaitPeriod {
  double seconds = 0;  // 0 when no peak lies in the lag range
  double peak = 0;     // normalised autocorrelation at that lag, in [-1, 1]
};

// The highest local maximum of the normalised (biased) autocorrelation at a lag
// in [min_seconds, max_seconds]; the bias makes the fundamental period win over
// its multiples.
GaitPeriod DominantGaitPeriod(const std::vector<double>& signal, double fps,
                              double min_seconds = 0.5,
                              double max_seconds = 2.5);

// Names of the leg bones whose exp-map channels measure leg motion.
const std::vector<std::string>& LegBoneNames();

// Mean over leg-bone exp-map channels of each channel's standard deviation
// (radians).
double LegJointStd(const mocap::Skeleton& skeleton, const MatrixD& poses);

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_EVALUATION_MOTION_METRICS_H_
