// Nearest-rank percentiles of latency samples, as load testers report them:
// the value at rank ceil(p / 100 * n), 1-based, so every figure is a sample
// that was measured. (The judge's thresholds use linear interpolation instead;
// models/evaluation/motion_measures.h.)
#ifndef STYLEMOTION_CLIENT_PERCENTILE_H_
#define STYLEMOTION_CLIENT_PERCENTILE_H_

#include <vector>

namespace stylemotion::client {

// p in (0, 100]; 0 for no samples. `values` need not be sorted.
double Percentile(std::vector<double> values, double p);

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_PERCENTILE_H_
