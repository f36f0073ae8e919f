oldex_test(oldex_delimiter_test SOURCES delimiter_test.cc DEPS oldex_oldex oldex_streams LABELS unit)
