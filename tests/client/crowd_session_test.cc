// Crowds through the client library against the real server: characters
// added to one stream, each with its own model, style, seed and goal (and a
// timed style change), produce frame for frame, bit for bit, what their own
// sessions produce; their frames, starts and ends carry their ids; bad and
// excess characters are refused by event while the stream goes on.
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "client/client.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/client/test_util.h"

namespace stylemotion::client {
namespace {

using ::testing::HasSubstr;

LiveSession::Options Character(StyleWeights style, uint64_t seed,
                               uint64_t frames) {
  LiveSession::Options options;
  options.model_id = "default_hfcrbm";
  options.style = std::move(style);
  options.pacing = v1::PACING_AS_FAST_AS_READ;
  options.frame_limit = frames;
  options.rng_seed = seed;
  options.coordinates = v1::COORDINATE_SYSTEM_UNITY;
  return options;
}

// Every float of the pose, to compare bit for bit.
std::vector<float> Pose(const v1::Frame& f) {
  std::vector<float> out = {f.root_position().x(), f.root_position().y(),
                            f.root_position().z()};
  for (const v1::Quat& q : f.joint_rotations()) {
    out.insert(out.end(), {q.w(), q.x(), q.y(), q.z()});
  }
  return out;
}

class CrowdSessionTest : public testing::ServerTest {
 protected:
  // A session of its own, with the crowd's timed style change for "b".
  std::vector<std::vector<float>> Alone(const LiveSession::Options& options,
                                        bool change_style) {
    auto session = client_->OpenSession(options);
    EXPECT_TRUE(session.ok()) << session.status();
    std::vector<std::vector<float>> poses;
    if (!session.ok()) return poses;
    if (change_style) {
      EXPECT_TRUE((*session)
                      ->SetStyle({{"march", 1.0f}}, absl::ZeroDuration(), 30)
                      .ok());
    }
    v1::Frame frame;
    while (!(*session)->finished()) {
      if ((*session)->NextFrame(&frame, absl::Milliseconds(200)))
        poses.push_back(Pose(frame));
    }
    EXPECT_TRUE((*session)->Await().ok());
    return poses;
  }
};

TEST_F(CrowdSessionTest, EachCharacterMovesExactlyAsItsOwnSessionWould) {
  const LiveSession::Options own = Character({{"march", 1.0f}}, 3, 150);
  LiveSession::Options b = Character({{"sadwalk", 1.0f}}, 5, 60);
  b.goal = WalkTo(2, 0, 3);
  const LiveSession::Options c =
      Character({{"quickwalk", 0.5f}, {"march", 0.5f}}, 7, 60);
  auto stream = client_->OpenSession(own);
  ASSERT_TRUE(stream.ok()) << stream.status();
  ASSERT_TRUE((*stream)->WaitStarted(absl::Seconds(20)).ok());
  ASSERT_TRUE((*stream)->AddCharacter("b", b).ok());
  ASSERT_TRUE((*stream)->AddCharacter("c", c).ok());
  ASSERT_TRUE((*stream)
                  ->SetStyle({{"march", 1.0f}}, absl::ZeroDuration(), 30, "b")
                  .ok());
  ASSERT_TRUE((*stream)->AddCharacter("b", c).ok());  // taken: refused
  ASSERT_TRUE((*stream)->AddCharacter("", c).ok());   // empty: refused
  std::map<std::string, std::vector<std::vector<float>>> poses;
  std::vector<v1::SessionEvent> events;
  v1::Frame frame;
  while (!(*stream)->finished()) {
    if ((*stream)->NextFrame(&frame, absl::Milliseconds(200))) {
      poses[frame.character_id()].push_back(Pose(frame));
    }
    for (v1::SessionEvent& e : (*stream)->TakeEvents()) events.push_back(e);
  }
  EXPECT_TRUE((*stream)->Await().ok());
  for (v1::SessionEvent& e : (*stream)->TakeEvents()) events.push_back(e);
  std::vector<std::string> started;
  for (const v1::SessionStarted& s : (*stream)->TakeCharacterStarts()) {
    started.push_back(s.character_id());
    EXPECT_EQ(s.skeleton().joints_size(), 31);
  }
  EXPECT_THAT(started, ::testing::UnorderedElementsAre("b", "c"));
  ASSERT_EQ(poses[""].size(), 150u);
  ASSERT_EQ(poses["b"].size(), 60u);
  ASSERT_EQ(poses["c"].size(), 60u);
  EXPECT_EQ(poses[""], Alone(own, false));
  EXPECT_EQ(poses["b"], Alone(b, true));
  EXPECT_EQ(poses["c"], Alone(c, false));
  std::vector<std::string> rejected, ended;
  for (const v1::SessionEvent& e : events) {
    if (e.kind() == v1::SessionEvent::KIND_CHARACTER_REJECTED)
      rejected.push_back(e.message());
    if (e.kind() == v1::SessionEvent::KIND_CHARACTER_ENDED)
      ended.push_back(e.character_id());
  }
  ASSERT_EQ(rejected.size(), 2u);
  EXPECT_THAT(rejected[0],
              HasSubstr("ALREADY_EXISTS: add_character.character_id 'b'"));
  EXPECT_THAT(
      rejected[1],
      HasSubstr("INVALID_ARGUMENT: add_character.character_id has 0 bytes"));
  EXPECT_THAT(ended, ::testing::UnorderedElementsAre("b", "c"));
}

TEST_F(CrowdSessionTest, AStreamHoldsAtMostItsLimitOfCharacters) {
  auto stream = client_->OpenSession(Character({{"march", 1.0f}}, 3, 400));
  ASSERT_TRUE(stream.ok()) << stream.status();
  ASSERT_TRUE((*stream)->WaitStarted(absl::Seconds(20)).ok());
  for (int k = 0; k < 17; ++k) {  // the server's default limit is 16
    ASSERT_TRUE((*stream)
                    ->AddCharacter(absl::StrCat("npc", k),
                                   Character({{"sadwalk", 1.0f}}, k, 60))
                    .ok());
  }
  ASSERT_TRUE((*stream)->RemoveCharacter("nobody").ok());
  std::vector<v1::SessionEvent> events;
  v1::Frame frame;
  int own_frames = 0;
  std::map<std::string, int> character_frames;
  while (!(*stream)->finished()) {
    if ((*stream)->NextFrame(&frame, absl::Milliseconds(200))) {
      if (frame.character_id().empty()) {
        ++own_frames;
      } else {
        ++character_frames[frame.character_id()];
      }
    }
    for (v1::SessionEvent& e : (*stream)->TakeEvents()) events.push_back(e);
  }
  EXPECT_TRUE((*stream)->Await().ok());
  EXPECT_EQ(own_frames, 400);  // the stream went on
  EXPECT_EQ(character_frames.size(), 16u);
  std::vector<std::string> rejected;
  for (const v1::SessionEvent& e : events) {
    if (e.kind() == v1::SessionEvent::KIND_CHARACTER_REJECTED) {
      rejected.push_back(e.character_id() + ": " + e.message());
    }
  }
  ASSERT_EQ(rejected.size(), 2u);
  EXPECT_THAT(
      rejected[0],
      HasSubstr("npc16: RESOURCE_EXHAUSTED: this stream has 16 characters"));
  EXPECT_THAT(rejected[1], HasSubstr("nobody: NOT_FOUND"));
}

// A cancelled stream frees its characters: on a server of 3 sessions, a
// stream with 2 characters fills it; once it is cancelled, another stream can
// add 2 of its own.
TEST(CrowdLimits, ACancelledStreamFreesItsCharacters) {
  std::unique_ptr<testing::ServerProcess> server =
      testing::ServerProcess::Start({"--max_sessions=3"});
  ASSERT_NE(server, nullptr);
  StyleMotionClient client(server->address());
  const auto fill = [&client](std::vector<v1::SessionEvent>* rejected) {
    auto stream = client.OpenSession(Character({{"march", 1.0f}}, 3, 0));
    EXPECT_TRUE(stream.ok()) << stream.status();
    const auto started_stream = (*stream)->WaitStarted(absl::Seconds(20));
    EXPECT_TRUE(started_stream.ok()) << started_stream.status();
    for (const char* id : {"a", "b"}) {
      EXPECT_TRUE((*stream)
                      ->AddCharacter(id, Character({{"sadwalk", 1.0f}}, 5, 0))
                      .ok());
    }
    // Both characters start (or are refused) within a second.
    const absl::Time end = absl::Now() + absl::Seconds(5);
    size_t started = 0;
    v1::Frame frame;
    while (absl::Now() < end && started + rejected->size() < 2) {
      (*stream)->NextFrame(&frame, absl::Milliseconds(20));
      started += (*stream)->TakeCharacterStarts().size();
      for (v1::SessionEvent& e : (*stream)->TakeEvents()) {
        if (e.kind() == v1::SessionEvent::KIND_CHARACTER_REJECTED)
          rejected->push_back(e);
      }
    }
    return std::move(*stream);
  };
  std::vector<v1::SessionEvent> rejected;
  std::unique_ptr<LiveSession> first = fill(&rejected);
  EXPECT_TRUE(rejected.empty());
  first->Cancel();
  EXPECT_EQ(first->Await().code(), absl::StatusCode::kCancelled);
  absl::SleepFor(absl::Milliseconds(300));  // the server's release is async
  std::unique_ptr<LiveSession> second = fill(&rejected);
  for (const v1::SessionEvent& e : rejected) ADD_FAILURE() << e.message();
  second->Cancel();
}

// The events and character starts of `stream` until `done` says so (or 10 s).
void ReadUntil(LiveSession& stream, std::vector<v1::SessionEvent>* events,
               std::vector<v1::SessionStarted>* starts,
               const std::function<bool()>& done) {
  const absl::Time end = absl::Now() + absl::Seconds(10);
  v1::Frame frame;
  while (absl::Now() < end && !done()) {
    stream.NextFrame(&frame, absl::Milliseconds(20));
    for (v1::SessionEvent& e : stream.TakeEvents()) events->push_back(e);
    for (v1::SessionStarted& s : stream.TakeCharacterStarts())
      starts->push_back(s);
  }
}

bool Has(const std::vector<v1::SessionEvent>& events,
         v1::SessionEvent::Kind kind, const std::string& character) {
  for (const v1::SessionEvent& e : events) {
    if (e.kind() == kind && e.character_id() == character) return true;
  }
  return false;
}

// A character that ended (its frame limit) or was refused by the server's
// --max_sessions leaves its id and its slot free: the stream can add it
// again. An update for it in between is refused by event; the stream goes on.
TEST(CrowdLimits, AnEndedOrRefusedCharacterCanBeAddedAgain) {
  std::unique_ptr<testing::ServerProcess> server =
      testing::ServerProcess::Start({"--max_sessions=2"});
  ASSERT_NE(server, nullptr);
  StyleMotionClient client(server->address());
  LiveSession::Options own = Character({{"march", 1.0f}}, 3, 0);
  own.pacing = v1::PACING_REAL_TIME;
  auto stream = client.OpenSession(own);
  ASSERT_TRUE(stream.ok()) << stream.status();
  ASSERT_TRUE((*stream)->WaitStarted(absl::Seconds(20)).ok());
  std::vector<v1::SessionEvent> events;
  std::vector<v1::SessionStarted> starts;

  // "a" takes the server's second slot for 10 frames; "b" finds it full.
  ASSERT_TRUE(
      (*stream)->AddCharacter("a", Character({{"sadwalk", 1.0f}}, 5, 10)).ok());
  ASSERT_TRUE(
      (*stream)->AddCharacter("b", Character({{"sadwalk", 1.0f}}, 6, 0)).ok());
  ReadUntil(**stream, &events, &starts, [&] {
    return Has(events, v1::SessionEvent::KIND_CHARACTER_ENDED, "a") &&
           Has(events, v1::SessionEvent::KIND_CHARACTER_REJECTED, "b");
  });
  ASSERT_TRUE(Has(events, v1::SessionEvent::KIND_CHARACTER_ENDED, "a"));
  ASSERT_TRUE(Has(events, v1::SessionEvent::KIND_CHARACTER_REJECTED, "b"));
  for (const v1::SessionEvent& e : events) {
    if (e.character_id() == "b") {
      EXPECT_THAT(e.message(), HasSubstr("RESOURCE_EXHAUSTED"));
    }
  }

  // An update for the ended "a": refused by event, the stream goes on.
  events.clear();
  ASSERT_TRUE((*stream)
                  ->SetStyle({{"march", 1.0f}}, absl::ZeroDuration(), 0, "a")
                  .ok());
  ReadUntil(**stream, &events, &starts, [&] {
    return Has(events, v1::SessionEvent::KIND_CHARACTER_REJECTED, "a");
  });
  ASSERT_TRUE(Has(events, v1::SessionEvent::KIND_CHARACTER_REJECTED, "a"));
  EXPECT_THAT(events.back().message(),
              HasSubstr("NOT_FOUND: style.character_id 'a' is not a "
                        "character of this stream"));

  // Both ids are free again, and the slot "a" held: "b" starts now.
  events.clear();
  starts.clear();
  ASSERT_TRUE(
      (*stream)->AddCharacter("b", Character({{"sadwalk", 1.0f}}, 6, 0)).ok());
  ReadUntil(**stream, &events, &starts, [&] { return !starts.empty(); });
  ASSERT_EQ(starts.size(), 1u);
  EXPECT_EQ(starts[0].character_id(), "b");
  ASSERT_TRUE((*stream)->RemoveCharacter("b").ok());
  ReadUntil(**stream, &events, &starts, [&] {
    return Has(events, v1::SessionEvent::KIND_CHARACTER_ENDED, "b");
  });
  ASSERT_TRUE(
      (*stream)->AddCharacter("a", Character({{"sadwalk", 1.0f}}, 5, 10)).ok());
  ReadUntil(**stream, &events, &starts, [&] { return starts.size() == 2; });
  ASSERT_EQ(starts.size(), 2u);
  EXPECT_EQ(starts[1].character_id(), "a");
  for (const v1::SessionEvent& e : events) {
    EXPECT_NE(e.kind(), v1::SessionEvent::KIND_CHARACTER_REJECTED)
        << e.character_id() << ": " << e.message();
  }
  (*stream)->Cancel();
}

}  // namespace
}  // namespace stylemotion::client
