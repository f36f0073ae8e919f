oldex_test(queries_test SOURCES queries_test.cc DEPS oldex_api_queries LABELS unit)
