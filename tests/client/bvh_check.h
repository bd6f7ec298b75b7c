// Compares a BVH file written by the client with the frames it came from: the
// world position of every skeleton joint's end point (what
// Frame.world_positions carries) is read off the parsed BVH with models/mocap's
// ParseBvh + BvhJointWorldPositions.
#ifndef STYLEMOTION_TESTS_CLIENT_BVH_CHECK_H_
#define STYLEMOTION_TESTS_CLIENT_BVH_CHECK_H_

#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "models/mocap/bvh.h"
#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::testing {

// End point of skeleton joint j in the BVH: its End Site for a leaf, else the
// BVH joint of its first child (children start where their parent ends).
inline std::vector<Vec3> EndPointsFromBvh(const mocap::BvhClip& clip,
                                          const v1::Skeleton& skeleton,
                                          int frame) {
  const std::vector<Vec3> bvh = mocap::BvhJointWorldPositions(clip, frame);
  std::vector<Vec3> out;
  for (int j = 0; j < skeleton.joints_size(); ++j) {
    std::string target = skeleton.joints(j).name() + "_end";
    for (int c = 0; c < skeleton.joints_size(); ++c) {
      if (skeleton.joints(c).parent() == j) {
        target = skeleton.joints(c).name();
        break;
      }
    }
    if (j == 0)
      target = skeleton.joints(0).name();  // the root's is its position
    int found = -1;
    for (size_t b = 0; b < clip.joints.size(); ++b) {
      if (clip.joints[b].name == target) found = static_cast<int>(b);
    }
    EXPECT_GE(found, 0) << "no BVH joint " << target;
    out.push_back(found >= 0 && found < static_cast<int>(bvh.size())
                      ? bvh[found]
                      : Vec3(NAN, NAN, NAN));
  }
  return out;
}

// Largest distance between the BVH's end points and the frames'
// world_positions.
inline double MaxWorldPositionError(const std::string& bvh_text,
                                    const v1::Skeleton& skeleton,
                                    const std::vector<v1::Frame>& frames) {
  absl::StatusOr<mocap::BvhClip> clip = mocap::ParseBvh(bvh_text);
  EXPECT_TRUE(clip.ok()) << clip.status();
  if (!clip.ok()) return 1e9;
  EXPECT_EQ(clip->frames.rows(), static_cast<long>(frames.size()));
  double max_error = 0.0;
  for (size_t f = 0;
       f < frames.size() && f < static_cast<size_t>(clip->frames.rows()); ++f) {
    const std::vector<Vec3> points =
        EndPointsFromBvh(*clip, skeleton, static_cast<int>(f));
    EXPECT_EQ(frames[f].world_positions_size(), skeleton.joints_size());
    for (int j = 0; j < frames[f].world_positions_size() &&
                    j < static_cast<int>(points.size());
         ++j) {
      const v1::Vec3& p = frames[f].world_positions(j);
      const double error = (points[j] - Vec3(p.x(), p.y(), p.z())).norm();
      if (!(error <= max_error)) max_error = error;  // NaN propagates
    }
  }
  return max_error;
}

}  // namespace stylemotion::testing

#endif  // STYLEMOTION_TESTS_CLIENT_BVH_CHECK_H_
