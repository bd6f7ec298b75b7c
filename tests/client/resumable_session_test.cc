// ResumableSession against three real servers on loopback (issue 26, "drain
// and resume"): one drains on SIGTERM and another is killed with SIGKILL
// mid-stream; the stream goes on with no gap over 250 ms, frame indices
// continue, timed and ramping style changes survive both switches, and no
// joint moves across a switch more than the real clips' largest
// frame-to-frame change.
#include "client/resumable_session.h"

#include <signal.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "models/mocap/amc.h"
#include "models/mocap/skeleton.h"
#include "tests/client/test_util.h"

namespace stylemotion::client {
namespace {

using ::stylemotion::testing::ServerProcess;

std::string DataDir() {
  const char* dir = std::getenv("STYLEMOTION_DATA_DIR");
  EXPECT_NE(dir, nullptr)
      << "STYLEMOTION_DATA_DIR is not set (run through ctest)";
  return dir == nullptr ? std::string() : std::string(dir);
}

// The largest distance any joint end point moves from one frame to the next
// in the real clips of `trials`, at `fps` (metres).
double RealClipsLargestJointStep(const std::vector<std::string>& trials,
                                 double fps) {
  absl::StatusOr<mocap::Skeleton> skeleton =
      mocap::ReadAsf(DataDir() + "/105.asf");
  EXPECT_TRUE(skeleton.ok()) << skeleton.status();
  if (!skeleton.ok()) return 0;
  const int drop = static_cast<int>(std::lround(120.0 / fps));
  double largest = 0;
  for (const std::string& trial : trials) {
    absl::StatusOr<mocap::AmcMotion> motion =
        mocap::ReadAmc(DataDir() + "/" + trial + ".amc", *skeleton);
    EXPECT_TRUE(motion.ok()) << motion.status();
    if (!motion.ok()) continue;
    const mocap::PoseMatrix poses = mocap::AmcToPoses(*skeleton, *motion);
    std::vector<Vec3> previous;
    for (int t = 0; t < poses.rows(); t += drop) {
      std::vector<Vec3> now =
          mocap::JointWorldPositions(*skeleton, poses.row(t).data());
      for (size_t j = 0; j < previous.size(); ++j) {
        largest = std::max(largest, (now[j] - previous[j]).norm());
      }
      previous = std::move(now);
    }
  }
  return largest;
}

double LargestJointStep(const v1::Frame& a, const v1::Frame& b) {
  double largest = 0;
  for (int j = 0;
       j < std::min(a.world_positions_size(), b.world_positions_size()); ++j) {
    const v1::Vec3& p = a.world_positions(j);
    const v1::Vec3& q = b.world_positions(j);
    largest = std::max(largest,
                       std::hypot(double{p.x() - q.x()}, double{p.y() - q.y()},
                                  double{p.z() - q.z()}));
  }
  return largest;
}

float WeightOf(const v1::Frame& frame, const std::string& style) {
  for (const v1::StyleWeight& w : frame.style()) {
    if (w.style() == style) return w.weight();
  }
  return 0;
}

struct Received {
  v1::Frame frame;
  absl::Time arrival;
  int resumes = 0;  // ResumableSession::resumes() once it was taken
};

TEST(ResumableSessionTest, GoesOnThroughADrainAndAKill) {
  std::vector<std::unique_ptr<ServerProcess>> servers;
  ResumableSession::Options options;
  for (int i = 0; i < 3; ++i) {
    servers.push_back(ServerProcess::Start());
    ASSERT_NE(servers.back(), nullptr);
    options.servers.push_back(servers.back()->address());
  }
  auto process_of = [&](const std::string& address) -> ServerProcess* {
    for (auto& server : servers) {
      if (server->address() == address) return server.get();
    }
    return nullptr;
  };
  constexpr int kFrames = 360;
  options.session.model_id = "default_hfcrbm";
  options.session.style = {{"march", 1.0f}};
  options.session.include_world_positions = true;
  options.session.frame_limit = kFrames;
  options.session.rng_seed = 7;
  absl::StatusOr<std::unique_ptr<ResumableSession>> opened =
      ResumableSession::Open(options);
  ASSERT_TRUE(opened.ok()) << opened.status();
  ResumableSession& session = **opened;
  const double fps = session.started().fps();

  std::vector<Received> received;
  v1::Frame frame;
  while (session.NextFrame(&frame, absl::Seconds(5))) {
    received.push_back({frame, absl::Now(), session.resumes()});
    const uint64_t index = frame.index();
    if (index == 30) {  // timed: waits on the server across the drain
      ASSERT_TRUE(session
                      .SetStyle({{"march", 0.5f}, {"quickwalk", 0.5f}},
                                absl::ZeroDuration(), 150)
                      .ok());
    }
    if (index == 90) {
      ServerProcess* draining = process_of(session.server());
      ASSERT_NE(draining, nullptr);
      kill(draining->pid(), SIGTERM);
    }
    if (index == 200) {  // a ramp the kill interrupts
      ASSERT_TRUE(
          session.SetStyle({{"quickwalk", 1.0f}}, absl::Seconds(4)).ok());
    }
    if (index == 250) {
      ServerProcess* killed = process_of(session.server());
      ASSERT_NE(killed, nullptr);
      kill(killed->pid(), SIGKILL);
    }
  }
  ASSERT_TRUE(session.finished());
  EXPECT_TRUE(session.Await().ok()) << session.Await();
  EXPECT_EQ(session.resumes(), 2);
  ASSERT_EQ(received.size(), static_cast<size_t>(kFrames));

  const double real_step = RealClipsLargestJointStep(
      {"105_19", "105_17"}, fps);  // march, quickwalk (SOURCE.md)
  ASSERT_GT(real_step, 0.01);
  double largest_gap = 0, largest_switch_step = 0;
  for (size_t i = 0; i < received.size(); ++i) {
    EXPECT_EQ(received[i].frame.index(), i);
    EXPECT_NEAR(received[i].frame.time_seconds(), i / fps, 1e-9);
    if (i == 0) continue;
    largest_gap = std::max(
        largest_gap,
        absl::ToDoubleSeconds(received[i].arrival - received[i - 1].arrival));
    if (received[i].resumes != received[i - 1].resumes) {
      // The first frames from the next server.
      for (size_t k = i; k < std::min(i + 8, received.size()); ++k) {
        largest_switch_step = std::max(
            largest_switch_step,
            LargestJointStep(received[k - 1].frame, received[k].frame));
      }
    }
  }
  EXPECT_LT(largest_gap, 0.25);
  EXPECT_LE(largest_switch_step, real_step)
      << "the real clips' largest step is " << real_step << " m";
  std::cout << "largest arrival gap " << largest_gap * 1e3
            << " ms; largest joint step across a switch " << largest_switch_step
            << " m (real clips: " << real_step << " m)\n";

  // The timed update, sent to the first server, applied on the second.
  EXPECT_FLOAT_EQ(WeightOf(received[149].frame, "quickwalk"), 0.0f);
  EXPECT_FLOAT_EQ(WeightOf(received[150].frame, "quickwalk"), 0.5f);
  // The ramp goes on across the kill, without a step back, to its end.
  float previous = WeightOf(received[200].frame, "quickwalk");
  for (int i = 201; i < kFrames; ++i) {
    const float now = WeightOf(received[i].frame, "quickwalk");
    EXPECT_GE(now, previous - 1e-5f) << "frame " << i;
    EXPECT_LE(now - previous, 2.5f / (4 * fps)) << "frame " << i;
    previous = now;
  }
  EXPECT_FLOAT_EQ(WeightOf(received[kFrames - 1].frame, "quickwalk"), 1.0f);
}

}  // namespace
}  // namespace stylemotion::client
