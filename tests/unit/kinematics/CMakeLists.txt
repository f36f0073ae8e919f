oldex_test(oldex_kinematics_test SOURCES arm_test.cc DEPS oldex_kinematics LABELS unit)
