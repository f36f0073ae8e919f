oldex_test(oldex_store_test SOURCES store_test.cc DEPS oldex_server_store PostgreSQL::PostgreSQL
           LABELS unit)
oldex_test(oldex_group_commit_test SOURCES group_commit_test.cc DEPS oldex_server_store LABELS unit)
oldex_test(oldex_thread_priority_test SOURCES thread_priority_test.cc DEPS oldex_server_sessions
           LABELS unit)
oldex_test(oldex_auth_test SOURCES auth_test.cc DEPS oldex_server_security LABELS unit)
oldex_test(oldex_training_pool_test SOURCES training_pool_test.cc DEPS oldex_server_sessions
           LABELS unit)
oldex_test(oldex_rate_limits_test SOURCES rate_limits_test.cc DEPS oldex_server_security LABELS unit)
oldex_test(oldex_session_test SOURCES session_test.cc DEPS oldex_server_sessions oldex_experiments
           LABELS unit)
oldex_test(oldex_chain_test SOURCES chain_test.cc DEPS oldex_server_chain LABELS unit)
oldex_test(oldex_sessions_test SOURCES sessions_test.cc DEPS oldex_server_sessions oldex_experiments
           LABELS unit)
oldex_test(oldex_convert_test SOURCES convert_test.cc DEPS oldex_server_sessions LABELS unit)
oldex_test(oldex_robots_test SOURCES robots_test.cc DEPS oldex_server_chain oldex_experiments
           LABELS unit)
oldex_test(oldex_refusal_log_test SOURCES refusal_log_test.cc DEPS oldex_server_services
           LABELS unit)
