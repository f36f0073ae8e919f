oldex_test(oldex_streams_test SOURCES streams_test.cc DEPS oldex_experiments LABELS unit)
oldex_test(oldex_study_test SOURCES study_test.cc DEPS oldex_experiments LABELS unit)
