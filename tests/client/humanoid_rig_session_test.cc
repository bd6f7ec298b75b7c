// RIG_HUMANOID through the client library against the real server: the
// session's skeleton is the T-pose humanoid, and forward kinematics of its
// frames (done here, from the frames' quaternions and the skeleton's rest
// offsets, in Unity coordinates) puts the feet, hands and head where a
// session of the model's own rig with the same seed has them. Bad requests
// are refused with the field named.
#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "client/client.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/client/test_util.h"

namespace stylemotion::client {
namespace {

using ::testing::HasSubstr;

struct V {
  double x = 0, y = 0, z = 0;
};
struct Q {
  double w = 1, x = 0, y = 0, z = 0;
};
Q Mul(const Q& a, const Q& b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
          a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
          a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}
V Rot(const Q& q, const V& v) {
  const Q p = Mul(Mul(q, {0, v.x, v.y, v.z}), {q.w, -q.x, -q.y, -q.z});
  return {p.x, p.y, p.z};
}

// Every joint's pivot, by forward kinematics of the frame.
std::vector<V> Pivots(const v1::Skeleton& s, const v1::Frame& f) {
  std::vector<V> pivot(s.joints_size());
  std::vector<Q> world(s.joints_size());
  for (int j = 0; j < s.joints_size(); ++j) {
    const v1::Quat& r = f.joint_rotations(j);
    const Q local{r.w(), r.x(), r.y(), r.z()};
    const int p = s.joints(j).parent();
    if (p < 0) {
      pivot[j] = {f.root_position().x(), f.root_position().y(),
                  f.root_position().z()};
      world[j] = local;
      continue;
    }
    const v1::Vec3& o = s.joints(j).rest_offset();
    const V d = Rot(world[p], {o.x(), o.y(), o.z()});
    pivot[j] = {pivot[p].x + d.x, pivot[p].y + d.y, pivot[p].z + d.z};
    world[j] = Mul(world[p], local);
  }
  return pivot;
}

class HumanoidRigSessionTest : public testing::ServerTest {
 protected:
  std::vector<v1::Frame> Stream(v1::Rig rig, v1::Skeleton* skeleton) {
    LiveSession::Options options;
    options.model_id = "default_hfcrbm";
    options.style = {{"march", 0.5f}, {"quickwalk", 0.5f}};
    options.pacing = v1::PACING_AS_FAST_AS_READ;
    options.frame_limit = 90;
    options.rng_seed = 11;
    options.coordinates = v1::COORDINATE_SYSTEM_UNITY;
    options.include_world_positions = true;
    options.rig = rig;
    auto session = client_->OpenSession(options);
    EXPECT_TRUE(session.ok()) << session.status();
    std::vector<v1::Frame> frames;
    if (!session.ok()) return frames;
    auto started = (*session)->WaitStarted(absl::Seconds(20));
    EXPECT_TRUE(started.ok()) << started.status();
    if (started.ok()) *skeleton = started->skeleton();
    v1::Frame frame;
    while (!(*session)->finished()) {
      if ((*session)->NextFrame(&frame, absl::Milliseconds(200)))
        frames.push_back(frame);
    }
    EXPECT_TRUE((*session)->Await().ok());
    return frames;
  }
};

TEST_F(HumanoidRigSessionTest, FramesPoseTheHumanoidWhereTheModelRigIs) {
  v1::Skeleton model_skeleton, rig_skeleton;
  const std::vector<v1::Frame> model = Stream(v1::RIG_MODEL, &model_skeleton);
  const std::vector<v1::Frame> rig = Stream(v1::RIG_HUMANOID, &rig_skeleton);
  ASSERT_EQ(model.size(), 90u);
  ASSERT_EQ(rig.size(), 90u);
  ASSERT_EQ(rig_skeleton.joints_size(), 22);
  EXPECT_EQ(rig_skeleton.joints(0).name(), "Hips");
  std::map<std::string, int> cmu;
  for (int j = 0; j < model_skeleton.joints_size(); ++j)
    cmu[model_skeleton.joints(j).name()] = j;
  // Rig bone -> the CMU joint whose pivot it is (the end effectors' chains).
  const std::map<std::string, std::string> pivot_of = {
      {"LeftFoot", "lfoot"},  {"RightFoot", "rfoot"}, {"LeftToes", "ltoes"},
      {"RightToes", "rtoes"}, {"LeftHand", "lwrist"}, {"RightHand", "rwrist"},
      {"Head", "head"},       {"Hips", "root"}};
  double worst = 0, worst_head = 0, worst_self = 0;
  for (size_t t = 0; t < rig.size(); ++t) {
    const std::vector<V> pivots = Pivots(rig_skeleton, rig[t]);
    // The rig's world positions are its pivots, as FK here finds them.
    ASSERT_EQ(rig[t].world_positions_size(), 22);
    for (int b = 0; b < 22; ++b) {
      const v1::Vec3& w = rig[t].world_positions(b);
      worst_self = std::max(worst_self,
                            std::hypot(pivots[b].x - w.x(), pivots[b].y - w.y(),
                                       pivots[b].z - w.z()));
    }
    for (int b = 0; b < rig_skeleton.joints_size(); ++b) {
      const auto it = pivot_of.find(rig_skeleton.joints(b).name());
      if (it == pivot_of.end()) continue;
      const int j = cmu.at(it->second);
      const int parent = model_skeleton.joints(j).parent();
      const v1::Vec3& w = parent < 0 ? model[t].root_position()
                                     : model[t].world_positions(parent);
      const double e = std::hypot(pivots[b].x - w.x(), pivots[b].y - w.y(),
                                  pivots[b].z - w.z());
      (it->first == "Head" ? worst_head : worst) =
          std::max(it->first == "Head" ? worst_head : worst, e);
    }
  }
  std::printf("feet, hands, hips within %.2e m; head within %.2e m\n", worst,
              worst_head);
  EXPECT_LT(worst, 1e-4);  // float precision of the wire
  EXPECT_LT(worst_self, 1e-4);
  EXPECT_LT(worst_head, 5e-3);  // the neck's two CMU bones in one
}

TEST_F(HumanoidRigSessionTest, BadRigRequestsAreRefusedWithTheFieldNamed) {
  LiveSession::Options options;
  options.model_id = "default_hfcrbm";
  options.style = {{"march", 1.0f}};
  options.pacing = v1::PACING_AS_FAST_AS_READ;
  options.frame_limit = 10;
  options.rig = v1::RIG_HUMANOID;
  options.include_exp_map = true;
  auto session = client_->OpenSession(options);
  ASSERT_TRUE(session.ok()) << session.status();
  const absl::Status status = (*session)->Await();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << status;
  EXPECT_THAT(std::string(status.message()),
              HasSubstr("open.rig = RIG_HUMANOID with include_exp_map"));
}

}  // namespace
}  // namespace stylemotion::client
