oldex_test(oldex_vision_test SOURCES landmarks_test.cc DEPS oldex_vision oldex_sim oldex_kinematics LABELS unit)
