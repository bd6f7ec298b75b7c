#include "client/style_schedule.h"

#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace stylemotion::client {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::Pair;

MATCHER_P(StatusHasMessage, substring, "") {
  return !arg.ok() && std::string(arg.status().message()).find(substring) !=
                          std::string::npos;
}

TEST(ParseStyleWeights, ParsesNamesAndWeights) {
  auto weights = ParseStyleWeights(" march=0.5 , quickwalk = 0.5 ");
  ASSERT_TRUE(weights.ok()) << weights.status();
  EXPECT_THAT(*weights,
              ElementsAre(Pair("march", 0.5f), Pair("quickwalk", 0.5f)));
}

TEST(ParseStyleWeights, BareNameMeansWeightOne) {
  auto weights = ParseStyleWeights("march");
  ASSERT_TRUE(weights.ok()) << weights.status();
  EXPECT_THAT(*weights, ElementsAre(Pair("march", 1.0f)));
}

TEST(ParseStyleWeights, ZeroWeightsAreKeptWhenAnotherIsPositive) {
  auto weights = ParseStyleWeights("march=0,sadwalk=2");
  ASSERT_TRUE(weights.ok()) << weights.status();
  EXPECT_THAT(*weights,
              ElementsAre(Pair("march", 0.0f), Pair("sadwalk", 2.0f)));
}

TEST(ParseStyleWeights, RejectsBadInputWithClearMessages) {
  EXPECT_THAT(ParseStyleWeights(""), StatusHasMessage("empty"));
  EXPECT_THAT(ParseStyleWeights("march=abc"),
              StatusHasMessage("'abc' is not a number"));
  EXPECT_THAT(ParseStyleWeights("march=-1"), StatusHasMessage(">= 0"));
  EXPECT_THAT(ParseStyleWeights("march=nan"), StatusHasMessage("finite"));
  EXPECT_THAT(ParseStyleWeights("march=inf"), StatusHasMessage("finite"));
  EXPECT_THAT(ParseStyleWeights("march=1,march=2"),
              StatusHasMessage("named twice"));
  EXPECT_THAT(ParseStyleWeights("march=0,quickwalk=0"),
              StatusHasMessage("all zero"));
  EXPECT_THAT(ParseStyleWeights("march=1,,quickwalk=1"),
              StatusHasMessage("empty item"));
  EXPECT_THAT(ParseStyleWeights("=1"), StatusHasMessage("no style name"));
  EXPECT_THAT(ParseStyleWeights("ma rch=1"), StatusHasMessage("character ' '"));
}

TEST(ParseScheduleDuration, AcceptsUnitsAndPlainSeconds) {
  EXPECT_EQ(*ParseScheduleDuration("5s"), absl::Seconds(5));
  EXPECT_EQ(*ParseScheduleDuration("1.5s"), absl::Milliseconds(1500));
  EXPECT_EQ(*ParseScheduleDuration("250ms"), absl::Milliseconds(250));
  EXPECT_EQ(*ParseScheduleDuration("1m30s"), absl::Seconds(90));
  EXPECT_EQ(*ParseScheduleDuration("2"), absl::Seconds(2));
  EXPECT_EQ(*ParseScheduleDuration("0"), absl::ZeroDuration());
}

TEST(ParseScheduleDuration, RejectsNegativeAndGarbage) {
  EXPECT_THAT(ParseScheduleDuration("-1s"), StatusHasMessage(">= 0"));
  EXPECT_THAT(ParseScheduleDuration("soon"), StatusHasMessage("is not a time"));
  EXPECT_THAT(ParseScheduleDuration(""), StatusHasMessage("empty"));
  EXPECT_THAT(ParseScheduleDuration("inf"), StatusHasMessage("finite"));
}

TEST(ParseStyleSchedule, ParsesTheIssueExample) {
  auto schedule = ParseStyleSchedule({"--style", "march=1", "--at", "5s",
                                      "march=0.5,quickwalk=0.5", "--at", "10s",
                                      "quickwalk=1"});
  ASSERT_TRUE(schedule.ok()) << schedule.status();
  ASSERT_EQ(schedule->size(), 3u);
  EXPECT_EQ((*schedule)[0].at, absl::ZeroDuration());
  EXPECT_THAT((*schedule)[0].weights, ElementsAre(Pair("march", 1.0f)));
  EXPECT_EQ((*schedule)[1].at, absl::Seconds(5));
  EXPECT_EQ((*schedule)[1].transition, absl::ZeroDuration());
  EXPECT_THAT((*schedule)[1].weights,
              ElementsAre(Pair("march", 0.5f), Pair("quickwalk", 0.5f)));
  EXPECT_EQ((*schedule)[2].at, absl::Seconds(10));
  EXPECT_EQ(FormatStyleSchedule(*schedule),
            "march=1.00 | 5s march=0.50,quickwalk=0.50 | 10s quickwalk=1.00");
}

TEST(ParseStyleSchedule, ParsesTransitionsAndEqualsForms) {
  auto schedule =
      ParseStyleSchedule({"--style=march=1", "--at=5s+1.5s", "quickwalk=1",
                          "--at", "8+500ms", "sadwalk"});
  ASSERT_TRUE(schedule.ok()) << schedule.status();
  ASSERT_EQ(schedule->size(), 3u);
  EXPECT_EQ((*schedule)[1].at, absl::Seconds(5));
  EXPECT_EQ((*schedule)[1].transition, absl::Milliseconds(1500));
  EXPECT_EQ((*schedule)[2].at, absl::Seconds(8));
  EXPECT_EQ((*schedule)[2].transition, absl::Milliseconds(500));
  EXPECT_EQ(FormatStyleSchedule(*schedule),
            "march=1.00 | 5s+1.5s quickwalk=1.00 | 8s+500ms sadwalk=1.00");
}

TEST(ParseStyleSchedule, AtZeroMayReplaceStyle) {
  auto schedule =
      ParseStyleSchedule({"--at", "0s", "march=1", "--at", "2s", "quickwalk"});
  ASSERT_TRUE(schedule.ok()) << schedule.status();
  EXPECT_EQ(schedule->size(), 2u);
}

TEST(ParseStyleSchedule, RejectsBadSchedulesWithClearMessages) {
  EXPECT_THAT(ParseStyleSchedule({}), StatusHasMessage("no style given"));
  EXPECT_THAT(ParseStyleSchedule({"--style"}),
              StatusHasMessage("--style needs weights"));
  EXPECT_THAT(ParseStyleSchedule({"--style", "--at"}),
              StatusHasMessage("--style needs"));
  EXPECT_THAT(ParseStyleSchedule({"--style", "march", "--style", "quickwalk"}),
              StatusHasMessage("--style given twice"));
  EXPECT_THAT(ParseStyleSchedule({"--style", "march", "--at", "5s"}),
              StatusHasMessage("--at 5s needs weights"));
  EXPECT_THAT(ParseStyleSchedule({"--style", "march", "--at"}),
              StatusHasMessage("--at needs a time"));
  EXPECT_THAT(
      ParseStyleSchedule({"--style", "march", "--at", "later", "quickwalk"}),
      StatusHasMessage("--at later: 'later' is not a time"));
  EXPECT_THAT(
      ParseStyleSchedule({"--style", "march", "--at", "5s+x", "quickwalk"}),
      StatusHasMessage("transition"));
  EXPECT_THAT(ParseStyleSchedule({"--style", "march", "--at", "10s",
                                  "quickwalk", "--at", "5s", "march"}),
              StatusHasMessage("increasing time order"));
  EXPECT_THAT(ParseStyleSchedule({"--style", "march", "--at", "5s", "quickwalk",
                                  "--at", "5s", "march"}),
              StatusHasMessage("not after the previous key"));
  EXPECT_THAT(ParseStyleSchedule({"--at", "5s", "quickwalk"}),
              StatusHasMessage("no starting weights"));
  EXPECT_THAT(
      ParseStyleSchedule({"--style", "march", "--at", "0s", "quickwalk"}),
      StatusHasMessage("both --style and --at 0s"));
  EXPECT_THAT(ParseStyleSchedule({"--style", "march=-1"}),
              StatusHasMessage("--style march=-1: style weight"));
  EXPECT_THAT(ParseStyleSchedule({"--style", "march", "--at", "5s", "a=1,a=2"}),
              StatusHasMessage("--at 5s a=1,a=2: style 'a' is named twice"));
  EXPECT_THAT(ParseStyleSchedule({"--style", "march", "extra"}),
              StatusHasMessage("unexpected 'extra'"));
}

TEST(ValidateStyleSchedule, ChecksKeysBuiltInCode) {
  StyleSchedule schedule = {
      {absl::ZeroDuration(), {{"march", 1.0f}}, absl::ZeroDuration()},
      {absl::Seconds(1), {{"march", 0.0f}}, absl::ZeroDuration()}};
  EXPECT_THAT(ValidateStyleSchedule(schedule).message(), HasSubstr("key 1"));
  schedule[1].weights["quickwalk"] = 1.0f;
  EXPECT_TRUE(ValidateStyleSchedule(schedule).ok());
  schedule[1].transition = -absl::Seconds(1);
  EXPECT_THAT(ValidateStyleSchedule(schedule).message(),
              HasSubstr("transition"));
  EXPECT_FALSE(ValidateStyleSchedule({}).ok());
}

TEST(SplitScheduleArgs, MovesScheduleOutOfArgv) {
  std::vector<std::string> storage = {"stylemotion",
                                      "stream",
                                      "--model=default_hfcrbm",
                                      "--style",
                                      "march=1",
                                      "--at",
                                      "5s",
                                      "march=0.5,quickwalk=0.5",
                                      "--fast",
                                      "--at=10s+1s",
                                      "quickwalk=1",
                                      "-style=x",
                                      "--",
                                      "--at"};
  std::vector<char*> argv;
  for (std::string& s : storage) argv.push_back(s.data());
  auto split = SplitScheduleArgs(static_cast<int>(argv.size()), argv.data());
  ASSERT_TRUE(split.ok()) << split.status();
  EXPECT_THAT(
      split->schedule_tokens,
      ElementsAre("--style", "march=1", "--at", "5s", "march=0.5,quickwalk=0.5",
                  "--at=10s+1s", "quickwalk=1", "--style=x"));
  std::vector<std::string> rest(split->rest.begin(), split->rest.end());
  EXPECT_THAT(rest,
              ElementsAre("stylemotion", "stream", "--model=default_hfcrbm",
                          "--fast", "--", "--at"));
}

TEST(SplitScheduleArgs, FailsWhenValuesAreMissing) {
  std::vector<std::string> storage = {"stylemotion", "stream", "--at", "5s"};
  std::vector<char*> argv;
  for (std::string& s : storage) argv.push_back(s.data());
  auto split = SplitScheduleArgs(static_cast<int>(argv.size()), argv.data());
  EXPECT_THAT(split, StatusHasMessage("--at needs a time and weights"));
}

TEST(FormatStyleWeights, NamesEveryWeight) {
  EXPECT_EQ(FormatStyleWeights({{"march", 0.25f}, {"quickwalk", 0.75f}}),
            "march=0.25,quickwalk=0.75");
}

}  // namespace
}  // namespace stylemotion::client
