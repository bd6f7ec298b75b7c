// The text of a BVH file, written one way for every writer (models/mocap/bvh.h
// from a skeleton, client/bvh_recorder.h from streamed frames): joints depth
// first from the root (joint 0), ZXY rotation channels, position channels on
// the root only, numbers with 6 decimals and no "-0.000000".
#ifndef STYLEMOTION_COMMON_BVH_TEXT_H_
#define STYLEMOTION_COMMON_BVH_TEXT_H_

#include <array>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace stylemotion {

struct BvhTextJoint {
  std::string name;
  std::array<double, 3> offset = {};  // from the parent's joint, file units
  std::vector<int> children;
  std::array<double, 3> end_site = {};  // written when there are no children
};

// " v" with 6 decimals (no leading space for the first value of a line).
inline void AppendBvhNumber(std::string* out, double v, bool first = false) {
  if (std::fabs(v) < 5e-7) v = 0.0;  // no "-0.000000"
  absl::StrAppendFormat(out, "%s%.6f", first ? "" : " ", v);
}

namespace bvh_text_internal {
inline void AppendJoint(const std::vector<BvhTextJoint>& joints, int j,
                        int depth, std::string* out, std::vector<int>* order) {
  const std::string indent(depth, '\t');
  const BvhTextJoint& joint = joints[j];
  if (order != nullptr) order->push_back(j);
  absl::StrAppend(out, indent, j == 0 ? "ROOT " : "JOINT ", joint.name, "\n",
                  indent, "{\n", indent, "\tOFFSET");
  for (double v : joint.offset) AppendBvhNumber(out, v);
  absl::StrAppend(out, "\n", indent, "\tCHANNELS ",
                  j == 0 ? "6 Xposition Yposition Zposition " : "3 ",
                  "Zrotation Xrotation Yrotation\n");
  if (joint.children.empty()) {
    absl::StrAppend(out, indent, "\tEnd Site\n", indent, "\t{\n", indent,
                    "\t\tOFFSET");
    for (double v : joint.end_site) AppendBvhNumber(out, v);
    absl::StrAppend(out, "\n", indent, "\t}\n");
  }
  for (int c : joint.children) AppendJoint(joints, c, depth + 1, out, order);
  absl::StrAppend(out, indent, "}\n");
}
}  // namespace bvh_text_internal

// "HIERARCHY" and every joint from joint 0; `order` (if given) receives the
// joints in the order written, which is the order of each frame's channels.
inline void AppendBvhHierarchy(const std::vector<BvhTextJoint>& joints,
                               std::string* out,
                               std::vector<int>* order = nullptr) {
  *out += "HIERARCHY\n";
  if (!joints.empty()) bvh_text_internal::AppendJoint(joints, 0, 0, out, order);
}

// "MOTION", the frame count and the frame time.
inline void AppendBvhMotionHeader(size_t frames, double fps, std::string* out) {
  absl::StrAppendFormat(out, "MOTION\nFrames: %d\nFrame Time: %.10g\n", frames,
                        1.0 / fps);
}

}  // namespace stylemotion

#endif  // STYLEMOTION_COMMON_BVH_TEXT_H_
