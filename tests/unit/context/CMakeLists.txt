oldex_test(oldex_delimiter_test SOURCES delimiter_test.cc evidence_test.cc DEPS oldex_context oldex_experiments LABELS unit)
oldex_test(oldex_state_test SOURCES state_test.cc DEPS oldex_context oldex_experiments
           LABELS unit)
