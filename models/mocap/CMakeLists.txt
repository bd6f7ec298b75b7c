add_library(stylemotion_mocap
  skeleton.cc
  amc.cc
  bvh.cc
  humanoid_rig.cc
)
target_link_libraries(stylemotion_mocap PUBLIC stylemotion_common Eigen3::Eigen)
