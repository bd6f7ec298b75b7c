// The capacity search (largest N that meets the latency target) and the
// sweep over fixed session counts, both built from probes of Run().
#include <algorithm>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/time/clock.h"
#include "client/load_driver.h"
#include "common/status_macros.h"

namespace stylemotion::client::loadtest {

namespace {

// One probe of the capacity search or the sweep: `sessions` sessions for
// `duration` (after `settle` when probes ran before; seeded by its position),
// judged against the latency target, appended to *probes and reported.
absl::Status RunProbe(const Options& base, absl::Duration duration,
                      absl::Duration settle, int sessions,
                      const std::function<void(int, const Report&, bool,
                                               const std::string&)>& on_probe,
                      std::vector<CapacityProbe>* probes) {
  if (!probes->empty()) absl::SleepFor(settle);
  Options o = base;
  o.sessions = sessions;
  o.duration = duration;
  o.seed = base.seed + probes->size();
  ASSIGN_OR_RETURN(Report report, Run(o));
  CapacityProbe p;
  p.sessions = sessions;
  p.passed = MeetsLatencyTarget(report, &p.reason);
  p.report = std::move(report);
  probes->push_back(std::move(p));
  const CapacityProbe& last = probes->back();
  if (on_probe) {
    on_probe(static_cast<int>(probes->size()), last.report, last.passed,
             last.reason);
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<CapacityReport> FindCapacity(const CapacityOptions& options) {
  RETURN_IF_ERROR(Validate(options));
  CapacityReport result;
  result.max_sessions_cap = options.max_sessions_cap;
  result.probe_seconds = absl::ToDoubleSeconds(options.probe_duration);

  // A server that crashes or cannot be reached is not a capacity limit: the
  // search stops, and the error says what the probes so far found.
  auto probes_so_far = [&result] {
    std::vector<std::string> parts;
    for (const CapacityProbe& p : result.probes) {
      parts.push_back(
          absl::StrCat("N=", p.sessions, p.passed ? " passed" : " failed"));
    }
    return parts.empty() ? std::string("none") : absl::StrJoin(parts, ", ");
  };
  auto probe = [&](int sessions) -> absl::StatusOr<bool> {
    const size_t before = result.probes.size();
    if (absl::Status s =
            RunProbe(options.base, options.probe_duration, options.settle,
                     sessions, options.on_probe, &result.probes);
        !s.ok()) {
      return absl::Status(
          s.code(),
          absl::StrCat("capacity search stopped at N=", sessions, ": ",
                       s.message(), " (probes so far: ", probes_so_far(), ")"));
    }
    const CapacityProbe& last = result.probes.back();
    if (result.probes.size() > before &&
        last.report.errors.count("UNAVAILABLE") > 0) {
      return absl::UnavailableError(
          absl::StrCat("capacity search stopped at N=", sessions,
                       ": the server became unavailable during the probe (",
                       last.report.errors.at("UNAVAILABLE"),
                       " sessions), which is not a "
                       "capacity limit (probes so far: ",
                       probes_so_far(), ")"));
    }
    if (result.target_seconds == 0 && last.report.fps > 0) {
      result.target_seconds = 1.0 / last.report.fps;
    }
    return last.passed;
  };
  ASSIGN_OR_RETURN(CapacitySearchResult search,
                   SearchCapacity(options.max_sessions_cap, options.max_probes,
                                  options.confirm_failures, probe));
  result.capacity = search.capacity;
  result.smallest_failing = search.smallest_failing;
  result.reached_cap = search.reached_cap;
  result.probes_exhausted = search.probes_exhausted;
  return result;
}

absl::StatusOr<CapacitySearchResult> SearchCapacity(
    int max_sessions_cap, int max_probes, int confirm_failures,
    const std::function<absl::StatusOr<bool>(int sessions)>& probe) {
  CapacitySearchResult result;
  auto budget_left = [&]() { return result.probes < max_probes; };
  // N passes on its first passing try; fails only when every try fails.
  auto passes = [&](int n) -> absl::StatusOr<bool> {
    for (int attempt = 0; attempt <= confirm_failures && budget_left();
         ++attempt) {
      ++result.probes;
      ASSIGN_OR_RETURN(bool passed, probe(n));
      if (passed) return true;
    }
    return false;
  };

  int pass = 0;  // largest passing N
  int fail = 0;  // smallest failing N
  int n = 1;
  while (budget_left()) {
    ASSIGN_OR_RETURN(bool passed, passes(n));
    if (!passed) {
      fail = n;
      break;
    }
    pass = n;
    if (n >= max_sessions_cap) {
      result.reached_cap = true;
      break;
    }
    n = std::min(2 * n, max_sessions_cap);
  }
  while (fail > 0 && fail - pass > 1 && budget_left()) {
    const int mid = pass + (fail - pass) / 2;
    ASSIGN_OR_RETURN(bool passed, passes(mid));
    if (passed) {
      pass = mid;
    } else {
      fail = mid;
    }
  }
  result.capacity = pass;
  result.smallest_failing = fail;
  result.probes_exhausted = fail > 0 ? fail - pass > 1 : !result.reached_cap;
  return result;
}

absl::StatusOr<std::vector<CapacityProbe>> Sweep(const SweepOptions& options) {
  RETURN_IF_ERROR(Validate(options));
  std::vector<CapacityProbe> probes;
  for (int n : options.sessions) {
    RETURN_IF_ERROR(RunProbe(options.base, options.probe_duration,
                             options.settle, n, options.on_probe, &probes));
  }
  return probes;
}

}  // namespace stylemotion::client::loadtest
