oldex_test(oldex_rcb1_test SOURCES rcb1_test.cc DEPS oldex_rcb1 LABELS unit)
