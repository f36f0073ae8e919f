oldex_test(oldex_rcb1_test SOURCES rcb1_test.cc DEPS oldex_rcb1 LABELS unit)
oldex_test(oldex_body_test SOURCES body_test.cc DEPS oldex_body LABELS unit)
