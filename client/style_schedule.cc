#include "client/style_schedule.h"

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "absl/strings/strip.h"
#include "common/status_macros.h"

namespace stylemotion::client {
namespace {

absl::string_view ToAbsl(std::string_view s) {
  return absl::string_view(s.data(), s.size());
}

bool IsStyleNameChar(char c) {
  return absl::ascii_isalnum(static_cast<unsigned char>(c)) || c == '_' ||
         c == '-' || c == '.';
}

// "5s", "1.5s", "250ms".
std::string FormatSeconds(absl::Duration d) { return absl::FormatDuration(d); }

// True when `token` is `flag` itself or starts with "flag=".
bool MatchesFlag(absl::string_view token, absl::string_view flag,
                 absl::string_view* inline_value, bool* has_inline) {
  if (token == flag) {
    *has_inline = false;
    return true;
  }
  if (absl::StartsWith(token, flag) && token.size() > flag.size() &&
      token[flag.size()] == '=') {
    *has_inline = true;
    *inline_value = token.substr(flag.size() + 1);
    return true;
  }
  return false;
}

}  // namespace

absl::StatusOr<StyleWeights> ParseStyleWeights(std::string_view spec_in) {
  const absl::string_view spec = absl::StripAsciiWhitespace(ToAbsl(spec_in));
  if (spec.empty()) {
    return absl::InvalidArgumentError(
        "style weights are empty; expected e.g. march=0.5,quickwalk=0.5");
  }
  StyleWeights weights;
  for (absl::string_view item : absl::StrSplit(spec, ',')) {
    item = absl::StripAsciiWhitespace(item);
    if (item.empty()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "style weights '", spec, "' have an empty item (stray comma?)"));
    }
    absl::string_view name = item;
    float weight = 1.0f;
    const size_t eq = item.find('=');
    if (eq != absl::string_view::npos) {
      name = absl::StripAsciiWhitespace(item.substr(0, eq));
      const absl::string_view value =
          absl::StripAsciiWhitespace(item.substr(eq + 1));
      if (!absl::SimpleAtof(value, &weight)) {
        return absl::InvalidArgumentError(
            absl::StrCat("style weight '", item, "': '", value,
                         "' is not a number (expected NAME=WEIGHT)"));
      }
    }
    if (name.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("style weight '", item,
                       "' has no style name (expected NAME=WEIGHT)"));
    }
    for (char c : name) {
      if (!IsStyleNameChar(c)) {
        return absl::InvalidArgumentError(absl::StrCat(
            "style name '", name, "' has the character '", std::string(1, c),
            "'; names use letters, digits, '_', '-' and '.'"));
      }
    }
    if (!std::isfinite(weight) || weight < 0.0f) {
      return absl::InvalidArgumentError(
          absl::StrCat("style weight ", name, "=", item.substr(eq + 1),
                       " must be finite and >= 0"));
    }
    if (!weights.emplace(std::string(name), weight).second) {
      return absl::InvalidArgumentError(
          absl::StrCat("style '", name, "' is named twice in '", spec, "'"));
    }
  }
  RETURN_IF_ERROR(ValidateStyleWeights(weights));
  return weights;
}

absl::Status ValidateStyleWeights(const StyleWeights& weights) {
  if (weights.empty()) {
    return absl::InvalidArgumentError("style weights name no style");
  }
  double sum = 0.0;
  for (const auto& [name, weight] : weights) {
    if (name.empty()) {
      return absl::InvalidArgumentError("a style weight has an empty name");
    }
    if (!std::isfinite(weight) || weight < 0.0f) {
      return absl::InvalidArgumentError(absl::StrCat(
          "style weight ", name, "=", weight, " must be finite and >= 0"));
    }
    sum += weight;
  }
  if (!(sum > 0.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("style weights ", FormatStyleWeights(weights),
                     " are all zero; give at least one weight > 0"));
  }
  return absl::OkStatus();
}

absl::StatusOr<absl::Duration> ParseScheduleDuration(std::string_view text_in) {
  const absl::string_view text = absl::StripAsciiWhitespace(ToAbsl(text_in));
  absl::Duration d;
  double seconds = 0.0;
  if (text.empty()) {
    return absl::InvalidArgumentError("empty time; expected e.g. 5s or 500ms");
  }
  if (absl::SimpleAtod(text, &seconds)) {
    if (!std::isfinite(seconds)) {
      return absl::InvalidArgumentError(
          absl::StrCat("time '", text, "' is not finite"));
    }
    d = absl::Seconds(seconds);
  } else if (!absl::ParseDuration(std::string(text), &d)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "'", text, "' is not a time; expected e.g. 5s, 1.5s, 500ms, 1m30s"));
  }
  if (d < absl::ZeroDuration() || d == absl::InfiniteDuration()) {
    return absl::InvalidArgumentError(
        absl::StrCat("time '", text, "' must be finite and >= 0"));
  }
  return d;
}

namespace {

// One "--at T[+R] WEIGHTS" key; errors quote the time as given.
absl::StatusOr<StyleKeyframe> ParseAtKey(const std::string& time_text,
                                         const std::string& spec) {
  StyleKeyframe key;
  absl::string_view at_text = time_text;
  absl::string_view ramp_text;
  const size_t plus = at_text.find('+');
  const bool has_ramp = plus != absl::string_view::npos;
  if (has_ramp) {
    ramp_text = at_text.substr(plus + 1);
    at_text = at_text.substr(0, plus);
  }
  absl::StatusOr<absl::Duration> at =
      ParseScheduleDuration(std::string_view(at_text.data(), at_text.size()));
  if (!at.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("--at ", time_text, ": ", at.status().message()));
  }
  key.at = *at;
  if (has_ramp) {
    absl::StatusOr<absl::Duration> ramp = ParseScheduleDuration(
        std::string_view(ramp_text.data(), ramp_text.size()));
    if (!ramp.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--at ", time_text, ": transition: ", ramp.status().message()));
    }
    key.transition = *ramp;
  }
  absl::StatusOr<StyleWeights> weights = ParseStyleWeights(spec);
  if (!weights.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--at ", time_text, " ", spec, ": ", weights.status().message()));
  }
  key.weights = *std::move(weights);
  return key;
}

}  // namespace

absl::StatusOr<StyleSchedule> ParseStyleSchedule(
    const std::vector<std::string>& tokens) {
  StyleSchedule schedule;
  bool have_style = false;
  for (size_t i = 0; i < tokens.size();) {
    const absl::string_view token = tokens[i];
    absl::string_view inline_value;
    bool has_inline = false;
    if (MatchesFlag(token, "--style", &inline_value, &has_inline)) {
      std::string spec;
      if (has_inline) {
        spec = std::string(inline_value);
        i += 1;
      } else {
        if (i + 1 >= tokens.size() || absl::StartsWith(tokens[i + 1], "--")) {
          return absl::InvalidArgumentError(
              "--style needs weights, e.g. --style march=1");
        }
        spec = tokens[i + 1];
        i += 2;
      }
      if (have_style) {
        return absl::InvalidArgumentError(
            "--style given twice; use --at TIME WEIGHTS for later changes");
      }
      have_style = true;
      absl::StatusOr<StyleWeights> weights = ParseStyleWeights(spec);
      if (!weights.ok()) {
        return absl::InvalidArgumentError(
            absl::StrCat("--style ", spec, ": ", weights.status().message()));
      }
      if (!schedule.empty() && schedule.front().at == absl::ZeroDuration()) {
        return absl::InvalidArgumentError(
            "both --style and --at 0s set the starting weights; keep one");
      }
      schedule.insert(schedule.begin(),
                      StyleKeyframe{absl::ZeroDuration(), *std::move(weights),
                                    absl::ZeroDuration()});
      continue;
    }
    if (MatchesFlag(token, "--at", &inline_value, &has_inline)) {
      std::string time_text;
      size_t next = i + 1;
      if (has_inline) {
        time_text = std::string(inline_value);
      } else {
        if (next >= tokens.size() || absl::StartsWith(tokens[next], "--")) {
          return absl::InvalidArgumentError(
              "--at needs a time and weights, e.g. --at 5s quickwalk=1");
        }
        time_text = tokens[next++];
      }
      if (next >= tokens.size() || absl::StartsWith(tokens[next], "--")) {
        return absl::InvalidArgumentError(absl::StrCat(
            "--at ", time_text, " needs weights after the time, e.g. --at ",
            time_text, " quickwalk=1"));
      }
      const std::string& spec = tokens[next];
      i = next + 1;

      absl::StatusOr<StyleKeyframe> parsed = ParseAtKey(time_text, spec);
      if (!parsed.ok()) return parsed.status();
      StyleKeyframe key = *std::move(parsed);
      if (key.at == absl::ZeroDuration() && have_style) {
        return absl::InvalidArgumentError(
            "both --style and --at 0s set the starting weights; keep one");
      }
      if (!schedule.empty() && key.at <= schedule.back().at) {
        return absl::InvalidArgumentError(absl::StrCat(
            "--at ", time_text, " is not after the previous key at ",
            FormatSeconds(schedule.back().at),
            "; list --at keys in increasing time order"));
      }
      schedule.push_back(std::move(key));
      continue;
    }
    return absl::InvalidArgumentError(
        absl::StrCat("unexpected '", token,
                     "' in the style schedule; expected --style or --at"));
  }
  if (schedule.empty()) {
    return absl::InvalidArgumentError(
        "no style given; add --style NAME=WEIGHT[,NAME=WEIGHT...], e.g. "
        "--style march=1");
  }
  if (schedule.front().at != absl::ZeroDuration()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the schedule has no starting weights (the first --at is at ",
        FormatSeconds(schedule.front().at), "); add --style NAME=WEIGHT"));
  }
  if (schedule.front().transition != absl::ZeroDuration()) {
    return absl::InvalidArgumentError(
        "the starting weights cannot have a transition (--at 0s+R)");
  }
  RETURN_IF_ERROR(ValidateStyleSchedule(schedule));
  return schedule;
}

absl::Status ValidateStyleSchedule(const StyleSchedule& schedule) {
  if (schedule.empty()) {
    return absl::InvalidArgumentError("style schedule is empty");
  }
  if (schedule.front().at != absl::ZeroDuration()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "style schedule starts at ", FormatSeconds(schedule.front().at),
        "; the first key must be at 0"));
  }
  for (size_t k = 0; k < schedule.size(); ++k) {
    const StyleKeyframe& key = schedule[k];
    if (k > 0 && key.at <= schedule[k - 1].at) {
      return absl::InvalidArgumentError(
          absl::StrCat("style schedule key ", k, " at ", FormatSeconds(key.at),
                       " is not after key ", k - 1, " at ",
                       FormatSeconds(schedule[k - 1].at)));
    }
    // The server's limit (StyleUpdate.transition_seconds), checked here so
    // that a stream does not fail when it reaches the key.
    if (key.transition < absl::ZeroDuration() ||
        key.transition > absl::Seconds(3600)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "style schedule key ", k, ": transition ",
          FormatSeconds(key.transition), " must be in [0, 3600 s]"));
    }
    absl::Status status = ValidateStyleWeights(key.weights);
    if (!status.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat("style schedule key ", k, ": ", status.message()));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<SplitArgs> SplitScheduleArgs(int argc, char** argv) {
  SplitArgs split;
  if (argc > 0) split.rest.push_back(argv[0]);
  bool passthrough = false;
  for (int i = 1; i < argc; ++i) {
    const absl::string_view arg = argv[i];
    if (passthrough) {
      split.rest.push_back(argv[i]);
      continue;
    }
    if (arg == "--") {
      passthrough = true;
      split.rest.push_back(argv[i]);
      continue;
    }
    absl::string_view inline_value;
    bool has_inline = false;
    // absl also accepts a single dash ("-style"); so do we.
    std::string flag(arg);
    if (absl::StartsWith(arg, "-") && !absl::StartsWith(arg, "--")) {
      flag = absl::StrCat("-", arg);  // "-style" -> "--style"
    }
    if (MatchesFlag(flag, "--style", &inline_value, &has_inline)) {
      if (has_inline) {
        split.schedule_tokens.push_back(flag);
        continue;
      }
      if (i + 1 >= argc) {
        return absl::InvalidArgumentError(
            "--style needs weights, e.g. --style march=1");
      }
      split.schedule_tokens.push_back("--style");
      split.schedule_tokens.push_back(argv[++i]);
      continue;
    }
    if (MatchesFlag(flag, "--at", &inline_value, &has_inline)) {
      const int values = has_inline ? 1 : 2;
      if (i + values >= argc) {
        return absl::InvalidArgumentError(
            "--at needs a time and weights, e.g. --at 5s quickwalk=1");
      }
      split.schedule_tokens.push_back(has_inline ? flag : "--at");
      for (int v = 0; v < values; ++v) {
        split.schedule_tokens.push_back(argv[++i]);
      }
      continue;
    }
    split.rest.push_back(argv[i]);
  }
  return split;
}

std::string FormatStyleWeights(const StyleWeights& weights) {
  return absl::StrJoin(weights, ",", [](std::string* out, const auto& entry) {
    absl::StrAppendFormat(out, "%s=%.2f", entry.first, entry.second);
  });
}

std::string FormatStyleSchedule(const StyleSchedule& schedule) {
  std::vector<std::string> parts;
  for (size_t k = 0; k < schedule.size(); ++k) {
    const StyleKeyframe& key = schedule[k];
    if (k == 0) {
      parts.push_back(FormatStyleWeights(key.weights));
      continue;
    }
    std::string part = FormatSeconds(key.at);
    if (key.transition > absl::ZeroDuration()) {
      absl::StrAppend(&part, "+", FormatSeconds(key.transition));
    }
    absl::StrAppend(&part, " ", FormatStyleWeights(key.weights));
    parts.push_back(std::move(part));
  }
  return absl::StrJoin(parts, " | ");
}

}  // namespace stylemotion::client
