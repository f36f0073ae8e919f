oldex_test(behavior_test SOURCES behavior_test.cc DEPS oldex_experiments LABELS unit)
