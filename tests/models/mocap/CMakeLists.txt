stylemotion_test(mocap_skeleton_test SOURCES skeleton_test.cc LIBS stylemotion_mocap LABELS mocap)
stylemotion_test(mocap_amc_test SOURCES amc_test.cc LIBS stylemotion_mocap LABELS mocap)
stylemotion_test(mocap_bvh_test SOURCES bvh_test.cc LIBS stylemotion_mocap LABELS mocap)
stylemotion_test(mocap_humanoid_rig_test SOURCES humanoid_rig_test.cc LIBS stylemotion_mocap LABELS mocap)
