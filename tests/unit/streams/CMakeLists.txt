oldex_test(oldex_streams_test SOURCES streams_test.cc DEPS oldex_streams LABELS unit)
