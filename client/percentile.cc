#include "client/percentile.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace stylemotion::client {

double Percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0;
  const double n = static_cast<double>(values.size());
  const double rank = std::clamp(std::ceil(p / 100.0 * n - 1e-9), 1.0, n);
  const auto kth = values.begin() + (static_cast<size_t>(rank) - 1);
  std::nth_element(values.begin(), kth, values.end());
  return *kth;
}

}  // namespace stylemotion::client
