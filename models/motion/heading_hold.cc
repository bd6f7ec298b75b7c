#include "models/motion/heading_hold.h"

#include <algorithm>
#include <cmath>

#include "models/mocap/skeleton.h"
#include "models/motion/preprocessing.h"

namespace stylemotion {
namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

Mat3 HeadingRotation(double heading_change) {
  // RootHeading is atan2(x_z, x_x) of the root's x axis; a right-handed turn
  // by theta about y maps it to heading - theta.
  return Eigen::AngleAxisd(-heading_change, Vec3::UnitY()).toRotationMatrix();
}

HeadingHold::HeadingHold(double fps, double average_seconds)
    : window_(std::max(1, static_cast<int>(std::lround(fps * average_seconds))),
              0.0) {}

void HeadingHold::Reset() {
  Restart();
  base_ = correction_ = 0;
}

void HeadingHold::Restart() {
  base_ = correction_;
  filled_ = next_ = 0;
  sum_ = 0;
  has_previous_ = has_target_ = false;
}

void HeadingHold::Apply(double* pose_row) {
  const Mat3 root =
      mocap::ExpMapToRotation(Vec3(pose_row[3], pose_row[4], pose_row[5]));
  double heading = RootHeading(root);
  if (has_previous_) {
    heading = previous_heading_ +
              std::remainder(heading - previous_heading_, 2 * kPi);
  }
  // Running mean of the last window's headings.
  const int size = static_cast<int>(window_.size());
  if (filled_ == size) sum_ -= window_[next_];
  window_[next_] = heading;
  sum_ += heading;
  next_ = (next_ + 1) % size;
  filled_ = std::min(filled_ + 1, size);
  const double mean = sum_ / filled_;
  if (!has_target_ && filled_ == size) {
    target_ = mean;
    has_target_ = true;
  }
  correction_ = base_ + (has_target_ ? target_ - mean : 0);

  const double raw_x = pose_row[0], raw_z = pose_row[2];
  const Mat3 turn = HeadingRotation(correction_);
  if (has_previous_) {
    const Vec3 step =
        turn * Vec3(raw_x - previous_raw_x_, 0, raw_z - previous_raw_z_);
    pose_row[0] = previous_x_ + step.x();
    pose_row[2] = previous_z_ + step.z();
  }
  const Vec3 r = mocap::RotationToExpMap(turn * root);
  pose_row[3] = r.x();
  pose_row[4] = r.y();
  pose_row[5] = r.z();
  has_previous_ = true;
  previous_heading_ = heading;
  previous_raw_x_ = raw_x;
  previous_raw_z_ = raw_z;
  previous_x_ = pose_row[0];
  previous_z_ = pose_row[2];
}

}  // namespace stylemotion
