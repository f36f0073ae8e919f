oldex_test(oldex_delimiter_test SOURCES delimiter_test.cc evidence_test.cc DEPS oldex_oldex oldex_streams LABELS unit)
oldex_test(oldex_state_test SOURCES state_test.cc DEPS oldex_oldex oldex_streams oldex_simulator
           LABELS unit)
