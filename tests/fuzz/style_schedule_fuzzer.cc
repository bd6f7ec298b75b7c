// The CLI's style schedule (--style / --at tokens, one per input line): any
// tokens either give a schedule that passes its own validation, with finite
// weights >= 0 of positive sum in every key, or fail with a message.
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "absl/strings/str_split.h"
#include "client/style_schedule.h"
#include "tests/fuzz/fuzz_target.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) { return 0; }

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace client = stylemotion::client;
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::vector<std::string> tokens = absl::StrSplit(text, '\n');
  for (const std::string& token : tokens) {
    absl::StatusOr<absl::Duration> d = client::ParseScheduleDuration(token);
    if (d.ok()) FUZZ_CHECK(*d >= absl::ZeroDuration());
  }
  absl::StatusOr<client::StyleSchedule> schedule =
      client::ParseStyleSchedule(tokens);
  if (!schedule.ok()) {
    FUZZ_CHECK(!schedule.status().message().empty());
    return 0;
  }
  FUZZ_CHECK(client::ValidateStyleSchedule(*schedule).ok());
  for (const client::StyleKeyframe& key : *schedule) {
    double sum = 0;
    for (const auto& [name, weight] : key.weights) {
      FUZZ_CHECK(std::isfinite(weight) && weight >= 0);
      sum += weight;
    }
    FUZZ_CHECK(sum > 0);
  }
  return 0;
}
