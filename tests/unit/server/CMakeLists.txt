oldex_test(oldex_store_test SOURCES store_test.cc DEPS oldex_server_store LABELS unit)
