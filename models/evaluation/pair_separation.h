// A diagnostic for C4: how far a 50/50 blend's windows sit from the style
// classifier's boundary between its two styles, and how much they move about
// it. C4 needs windows on both sides; a clip passes that when its windows'
// log-odds swing wider than their offset from zero. Real linear blends and
// generated blends can then be compared on offset and swing separately.
#ifndef STYLEMOTION_MODELS_EVALUATION_PAIR_SEPARATION_H_
#define STYLEMOTION_MODELS_EVALUATION_PAIR_SEPARATION_H_

#include <string>
#include <vector>

#include "models/evaluation/style_classifier.h"

namespace stylemotion::evaluation {

// Posteriors are floored here before the log, so that a window the classifier
// is certain about has a finite log-odds.
inline constexpr double kPosteriorFloor = 1e-300;

// Over the moving windows of one clip (standing windows do not count for C4).
struct PairSeparation {
  int windows = 0;
  double mean_log_odds = 0;    // of log P(a) - log P(b)
  double stddev_log_odds = 0;  // over the windows (N denominator)
  double fraction_on_a = 0;    // windows with P(a) > P(b)
};

PairSeparation SeparatePair(const std::vector<ClassifiedWindow>& windows, int a,
                            int b);

// One labelled clip for the summary: an approach's blend of a and b.
struct PairSeparationRow {
  std::string approach;
  std::string a, b;
  PairSeparation separation;
};

// Per approach: clips, median |mean log-odds| (offset), median standard
// deviation (swing), median of their ratio, and the clips with at least
// `min_fraction` of their windows on each side of the a-b boundary.
std::string PairSeparationToMarkdown(const std::vector<PairSeparationRow>& rows,
                                     double min_fraction);

}  // namespace stylemotion::evaluation

#endif  // STYLEMOTION_MODELS_EVALUATION_PAIR_SEPARATION_H_
