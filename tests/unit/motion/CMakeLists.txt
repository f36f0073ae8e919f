oldex_test(oldex_motion_test SOURCES track_test.cc DEPS oldex_motion LABELS unit)
