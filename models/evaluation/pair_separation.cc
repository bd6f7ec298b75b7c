#include "models/evaluation/pair_separation.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "models/evaluation/motion_measures.h"

namespace stylemotion::evaluation {

PairSeparation SeparatePair(const std::vector<ClassifiedWindow>& windows, int a,
                            int b) {
  PairSeparation out;
  double sum = 0, sum_squares = 0;
  int on_a = 0;
  for (const ClassifiedWindow& w : windows) {
    if (!w.moving) continue;
    const double log_odds =
        std::log(std::max(w.posterior[a], kPosteriorFloor)) -
        std::log(std::max(w.posterior[b], kPosteriorFloor));
    sum += log_odds;
    sum_squares += log_odds * log_odds;
    on_a += w.posterior[a] > w.posterior[b];
    ++out.windows;
  }
  if (out.windows == 0) return out;
  out.mean_log_odds = sum / out.windows;
  out.stddev_log_odds = std::sqrt(std::max(
      0.0, sum_squares / out.windows - out.mean_log_odds * out.mean_log_odds));
  out.fraction_on_a = static_cast<double>(on_a) / out.windows;
  return out;
}

std::string PairSeparationToMarkdown(const std::vector<PairSeparationRow>& rows,
                                     double min_fraction) {
  // Approaches in order of first appearance.
  std::vector<std::string> order;
  std::map<std::string, std::vector<const PairSeparation*>> by_approach;
  for (const PairSeparationRow& row : rows) {
    if (by_approach.find(row.approach) == by_approach.end())
      order.push_back(row.approach);
    by_approach[row.approach].push_back(&row.separation);
  }
  std::string out = absl::StrFormat(
      "| Approach | Clips | Median \\|mean log-odds\\| (offset) | Median std "
      "(swing) | Median offset / swing | Clips with >= %.0f%% of windows on "
      "each side |\n|---|---:|---:|---:|---:|---:|\n",
      100 * min_fraction);
  for (const std::string& approach : order) {
    std::vector<double> offsets, swings, ratios;
    int both_sides = 0;
    int clips = 0;
    for (const PairSeparation* s : by_approach[approach]) {
      if (s->windows == 0) continue;
      ++clips;
      offsets.push_back(std::abs(s->mean_log_odds));
      swings.push_back(s->stddev_log_odds);
      ratios.push_back(s->stddev_log_odds > 0
                           ? std::abs(s->mean_log_odds) / s->stddev_log_odds
                           : HUGE_VAL);
      both_sides += s->fraction_on_a >= min_fraction &&
                    1 - s->fraction_on_a >= min_fraction;
    }
    absl::StrAppend(
        &out, absl::StrFormat("| %s | %d | %.1f | %.1f | %.2f | %d |\n",
                              approach, clips, Median(offsets), Median(swings),
                              Median(ratios), both_sides));
  }
  return out;
}

}  // namespace stylemotion::evaluation
