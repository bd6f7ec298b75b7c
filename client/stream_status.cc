#include "client/stream_status.h"

#include <algorithm>

#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"

namespace stylemotion::client {

std::string FormatFrameStyle(const v1::Frame& frame) {
  return absl::StrJoin(
      frame.style(), ",", [](std::string* out, const v1::StyleWeight& w) {
        absl::StrAppendFormat(out, "%s=%.2f", w.style(), w.weight());
      });
}

double Percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  const size_t k = static_cast<size_t>(q * (values.size() - 1) + 0.5);
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
}

}  // namespace stylemotion::client
