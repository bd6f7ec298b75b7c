// The CLI's style schedule (--style / --at tokens, one per input line, a last
// newline ignored): any tokens either give a schedule that passes its own
// validation, with finite weights >= 0 of positive sum in every key, or fail
// with a message. The same tokens as a command line go through
// SplitScheduleArgs, which must keep every other argument in order.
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
  std::string text(reinterpret_cast<const char*>(data), size);
  if (!text.empty() && text.back() == '\n') text.pop_back();
  const std::vector<std::string> tokens = absl::StrSplit(text, '\n');

  std::vector<std::string> storage = tokens;
  std::vector<char*> argv = {const_cast<char*>("stylemotion")};
  for (std::string& token : storage) argv.push_back(token.data());
  absl::StatusOr<client::SplitArgs> split =
      client::SplitScheduleArgs(static_cast<int>(argv.size()), argv.data());
  if (split.ok()) {
    FUZZ_CHECK(!split->rest.empty() && split->rest[0] == argv[0]);
    FUZZ_CHECK(split->rest.size() + split->schedule_tokens.size() <=
               argv.size());
    size_t next = 1;  // rest keeps argv's order
    for (size_t i = 1; i < split->rest.size(); ++i) {
      while (next < argv.size() && argv[next] != split->rest[i]) ++next;
      FUZZ_CHECK(next < argv.size());
      ++next;
    }
  } else {
    FUZZ_CHECK(!split.status().message().empty());
  }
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
