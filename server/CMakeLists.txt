# server — oldex-server: sessions of OLDEX + ITI behind gRPC, durable in SQLite or PostgreSQL.
# One library per room; each lists only the rooms below it (docs/architecture.md, "Parts" and "Dependency rules"):
#   store ← security ← sessions ← chain ← services ← oldex-server
oldex_library(oldex_server_store SOURCES store/sqlite_store.cc store/postgres_store.cc
              DEPS SQLite::SQLite3 PostgreSQL::PostgreSQL oldex_util)
oldex_library(oldex_server_security
              SOURCES security/auth.cc security/rate_limits.cc security/transport_security.cc
              DEPS oldex_server_store oldex_net oldex_api_proto spdlog::spdlog)
oldex_library(
  oldex_server_sessions
  SOURCES sessions/convert.cc sessions/session.cc sessions/sessions.cc sessions/redirect.cc
          sessions/training_pool.cc sessions/thread_priority.cc
  DEPS oldex_server_security oldex_server_store oldex_context oldex_behavior oldex_api_convert
       oldex_iti_proto oldex_api_proto spdlog::spdlog)
oldex_library(oldex_server_chain SOURCES chain/chain.cc chain/robots.cc
              DEPS oldex_server_sessions oldex_behavior oldex_api_proto spdlog::spdlog)
oldex_library(
  oldex_server_services
  SOURCES services/grpc_status.cc services/metrics.cc services/refusal_log.cc
          services/learner_service.cc services/admin_service.cc services/robot_link_service.cc
          services/train_stream.cc
  DEPS oldex_server_chain oldex_server_sessions oldex_server_security oldex_net spdlog::spdlog
       prometheus-cpp::pull)
oldex_executable(oldex-server SOURCES main.cc DEPS oldex_server_services gRPC::grpc++_reflection
                 CLI11::CLI11)
oldex_use_allocator(oldex-server)
