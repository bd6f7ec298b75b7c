// Style weights and style schedules as the CLI writes them.
//
// Weights:   "march=0.5,quickwalk=0.5"   (spaces allowed; a bare "march" means
//            march=1). Each weight is finite and >= 0, no style is named twice
//            and not all weights are zero. The server normalises them to sum
//            to 1.
// Schedule:  --style W  [--at T W]...
//   --style W       the weights the session opens with (time 0);
//   --at T W        switch to W at time T since the session start;
//   --at T+R W      ramp linearly from the weights in effect at T to W over R.
//   T and R are durations: "5s", "1.5s", "500ms", "1m30s", or plain seconds
//   "5". The `=` forms (--style=W, --at=T W) work too. Keys must come in
//   strictly increasing time order. "--at 0s W" may replace --style. A key that
//   starts during a ramp ramps on from the weights in effect at that moment.
//
// Example:
//   --style march=1 --at 5s+1s march=0.5,quickwalk=0.5 --at 10s quickwalk=1
#ifndef STYLEMOTION_CLIENT_STYLE_SCHEDULE_H_
#define STYLEMOTION_CLIENT_STYLE_SCHEDULE_H_

#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"

namespace stylemotion::client {

// Weight by style name; styles not named have weight 0.
using StyleWeights = std::map<std::string, float>;

struct StyleKeyframe {
  absl::Duration at = absl::ZeroDuration();  // since the session start
  StyleWeights weights;
  absl::Duration transition =
      absl::ZeroDuration();  // 0: switch on the next frame
};

// Keys in strictly increasing time order; keys[0].at == 0.
using StyleSchedule = std::vector<StyleKeyframe>;

// Parses "name=w,name=w" (see above). Errors quote the offending item.
absl::StatusOr<StyleWeights> ParseStyleWeights(std::string_view spec);

// Checks the weight rules above (for weights built in code).
absl::Status ValidateStyleWeights(const StyleWeights& weights);

// "5s", "1.5s", "250ms", "1m30s" or plain seconds ("5", "0.5"); must be >= 0.
absl::StatusOr<absl::Duration> ParseScheduleDuration(std::string_view text);

// Parses schedule tokens, e.g. {"--style", "march=1", "--at", "5s",
// "quickwalk=1"} or {"--style=march=1", "--at=5s", "quickwalk=1"}.
absl::StatusOr<StyleSchedule> ParseStyleSchedule(
    const std::vector<std::string>& tokens);

// Checks ordering, the key at 0 and every key's weights.
absl::Status ValidateStyleSchedule(const StyleSchedule& schedule);

// Absl flags cannot express repeated "--at T W" pairs, so the CLI takes the
// schedule out of argv before absl::ParseCommandLine: every "--style X",
// "--style=X", "--at T X" and "--at=T X" moves (with its values) into
// `schedule_tokens`, and the rest, argv[0] first, stays in `rest` (pointers
// into argv). Scanning stops at "--". Fails when a --style or --at lacks its
// values.
struct SplitArgs {
  std::vector<std::string> schedule_tokens;
  std::vector<char*> rest;
};
absl::StatusOr<SplitArgs> SplitScheduleArgs(int argc, char** argv);

// "march=0.50,quickwalk=0.50" (every weight named, as given).
std::string FormatStyleWeights(const StyleWeights& weights);
// "march=1.00 | 5s+1s march=0.50,quickwalk=0.50 | 10s quickwalk=1.00".
std::string FormatStyleSchedule(const StyleSchedule& schedule);

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_STYLE_SCHEDULE_H_
