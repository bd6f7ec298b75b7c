// The C4 diagnostic: log-odds of two styles over a clip's moving windows, and
// the per-approach summary.
#include "models/evaluation/pair_separation.h"

#include <cmath>

#include "gtest/gtest.h"

namespace stylemotion::evaluation {
namespace {

ClassifiedWindow Window(bool moving, double p0, double p1, double p2) {
  ClassifiedWindow w;
  w.moving = moving;
  w.posterior = Eigen::Vector3d(p0, p1, p2);
  return w;
}

TEST(SeparatePair, MeasuresTheLogOddsOfTheMovingWindowsOnly) {
  const std::vector<ClassifiedWindow> windows = {
      Window(true, 0.8, 0.2, 0.0),   // log 4 towards style 0
      Window(true, 0.2, 0.8, 0.0),   // log 4 towards style 1
      Window(true, 0.5, 0.5, 0.0),   // on the boundary
      Window(false, 1.0, 0.0, 0.0),  // standing: left out
  };
  const PairSeparation s = SeparatePair(windows, 0, 1);
  EXPECT_EQ(s.windows, 3);
  EXPECT_NEAR(s.mean_log_odds, 0, 1e-12);
  EXPECT_NEAR(s.stddev_log_odds, std::log(4.0) * std::sqrt(2.0 / 3.0), 1e-12);
  EXPECT_NEAR(s.fraction_on_a, 1.0 / 3.0, 1e-12);
  // Swapping the styles flips the sign and the side.
  const PairSeparation swapped = SeparatePair(windows, 1, 0);
  EXPECT_NEAR(swapped.mean_log_odds, -s.mean_log_odds, 1e-12);
  EXPECT_NEAR(swapped.fraction_on_a, 1.0 / 3.0, 1e-12);
}

TEST(SeparatePair, CertainWindowsHaveFiniteLogOdds) {
  const PairSeparation s = SeparatePair(
      {Window(true, 1.0, 0.0, 0.0), Window(true, 0.0, 0.0, 1.0)}, 0, 1);
  ASSERT_EQ(s.windows, 2);
  EXPECT_TRUE(std::isfinite(s.mean_log_odds));
  // The first is floored to 1 / kPosteriorFloor, the second is 0 (both
  // floored).
  EXPECT_NEAR(s.mean_log_odds, -0.5 * std::log(kPosteriorFloor), 1e-9);
  EXPECT_EQ(s.fraction_on_a, 0.5);
}

TEST(SeparatePair, NoMovingWindowIsAnEmptyResult) {
  const PairSeparation s = SeparatePair({Window(false, 0.5, 0.5, 0.0)}, 0, 1);
  EXPECT_EQ(s.windows, 0);
  EXPECT_EQ(s.mean_log_odds, 0);
  EXPECT_EQ(s.fraction_on_a, 0);
}

TEST(PairSeparationToMarkdown, SummarisesEachApproachWithMedians) {
  auto row = [](const char* approach, double mean, double stddev, double on_a) {
    PairSeparationRow r;
    r.approach = approach;
    r.a = "march";
    r.b = "quickwalk";
    r.separation.windows = 10;
    r.separation.mean_log_odds = mean;
    r.separation.stddev_log_odds = stddev;
    r.separation.fraction_on_a = on_a;
    return r;
  };
  const std::string markdown = PairSeparationToMarkdown(
      {row("steady", -30, 5, 0.0), row("swinging", 2, 20, 0.5),
       row("steady", 10, 5, 1.0), row("swinging", -6, 30, 0.3),
       row("steady", 20, 10, 0.9)},
      0.15);
  // steady: offsets 30, 10, 20 -> 20; swings 5, 5, 10 -> 5; ratios 6, 2, 2 ->
  // 2; no clip with 15% of its windows on each side.
  EXPECT_NE(markdown.find("| steady | 3 | 20.0 | 5.0 | 2.00 | 0 |"),
            std::string::npos)
      << markdown;
  // swinging: offsets 2, 6 -> 4; swings 20, 30 -> 25; ratios 0.1, 0.2 -> 0.15.
  EXPECT_NE(markdown.find("| swinging | 2 | 4.0 | 25.0 | 0.15 | 2 |"),
            std::string::npos)
      << markdown;
  // In order of first appearance.
  EXPECT_LT(markdown.find("| steady"), markdown.find("| swinging"));
}

}  // namespace
}  // namespace stylemotion::evaluation
