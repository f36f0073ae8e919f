oldex_test(util_flat_map_test SOURCES flat_map_test.cc DEPS oldex_util LABELS unit)
