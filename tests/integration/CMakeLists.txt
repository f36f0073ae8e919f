# Integration tests: the real oldex-server binary on 127.0.0.1, real gRPC, a real SQLite file.

# The standard health and reflection protos, for clients (explicit protoc: they live outside
# the tree, and protobuf_generate writes such files to the wrong paths).
set(GRPC_PROTO_ROOT /usr/share/grpc-proto)
set(STD_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/std_protos)
set(STD_PROTO_SRCS)
foreach(p grpc/health/v1/health grpc/reflection/v1alpha/reflection)
  list(APPEND STD_PROTO_SRCS ${STD_PROTO_OUT}/${p}.pb.cc ${STD_PROTO_OUT}/${p}.grpc.pb.cc)
  add_custom_command(
    OUTPUT ${STD_PROTO_OUT}/${p}.pb.cc ${STD_PROTO_OUT}/${p}.pb.h ${STD_PROTO_OUT}/${p}.grpc.pb.cc
           ${STD_PROTO_OUT}/${p}.grpc.pb.h
    COMMAND ${CMAKE_COMMAND} -E make_directory ${STD_PROTO_OUT}
    COMMAND protobuf::protoc -I${GRPC_PROTO_ROOT} --cpp_out=${STD_PROTO_OUT}
            --grpc_out=${STD_PROTO_OUT}
            --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin> ${GRPC_PROTO_ROOT}/${p}.proto
    DEPENDS ${GRPC_PROTO_ROOT}/${p}.proto
    COMMENT "Generating ${p} stubs")
endforeach()
add_library(oldex_std_protos STATIC ${STD_PROTO_SRCS})
target_include_directories(oldex_std_protos PUBLIC ${STD_PROTO_OUT})
target_link_libraries(oldex_std_protos PUBLIC gRPC::grpc++ protobuf::libprotobuf)

oldex_test(oldex_server_integration_test SOURCES server_test.cc
           DEPS oldex_api_convert oldex_experiments oldex_std_protos SQLite::SQLite3 PostgreSQL::PostgreSQL
           LABELS integration)
target_compile_definitions(
  oldex_server_integration_test
  PRIVATE OLDEX_SERVER="$<TARGET_FILE:oldex-server>"
          CLASSIFY_TAIL="${PROJECT_SOURCE_DIR}/tests/bench/classify_tail.py")
add_dependencies(oldex_server_integration_test oldex-server)

oldex_test(oldex_python_client_test SOURCES python_client_test.cc LABELS integration)
target_compile_definitions(
  oldex_python_client_test
  PRIVATE OLDEX_SERVER="$<TARGET_FILE:oldex-server>"
          PY_STUBS="${OLDEX_PYTHON_PACKAGE}"
          PY_EXAMPLE="${PROJECT_SOURCE_DIR}/clients/python/examples/oldex_example.py")
add_dependencies(oldex_python_client_test oldex-server oldex_python_sources)

oldex_test(oldexctl_server_test SOURCES oldexctl_server_test.cc
           DEPS oldex_api_convert oldex_net oldex_experiments nlohmann_json::nlohmann_json LABELS integration)
target_compile_definitions(oldexctl_server_test PRIVATE OLDEX_SERVER="$<TARGET_FILE:oldex-server>"
                                                        OLDEXCTL="$<TARGET_FILE:oldexctl>")
add_dependencies(oldexctl_server_test oldex-server oldexctl)

oldex_test(oldex_robot_link_test SOURCES robot_link_test.cc
           DEPS oldex_link oldex_api_convert oldex_experiments LABELS integration)
target_compile_definitions(oldex_robot_link_test PRIVATE OLDEX_SERVER="$<TARGET_FILE:oldex-server>"
                                                         OLDEX_LOADGEN="$<TARGET_FILE:oldex-loadgen>")
add_dependencies(oldex_robot_link_test oldex-server oldex-loadgen)

oldex_test(oldex_replicas_test SOURCES replicas_test.cc
           DEPS oldex_link oldex_api_convert oldex_experiments PostgreSQL::PostgreSQL LABELS integration)
target_compile_definitions(oldex_replicas_test PRIVATE OLDEX_SERVER="$<TARGET_FILE:oldex-server>"
                                                       OLDEXCTL="$<TARGET_FILE:oldexctl>")
add_dependencies(oldex_replicas_test oldex-server oldexctl)

oldex_test(oldex_security_test SOURCES security_test.cc
           DEPS oldex_link oldex_net oldex_api_convert oldex_experiments LABELS integration)
target_compile_definitions(
  oldex_security_test
  PRIVATE OLDEX_SERVER="$<TARGET_FILE:oldex-server>" OLDEXCTL="$<TARGET_FILE:oldexctl>"
          MAKE_CERTS="${PROJECT_SOURCE_DIR}/deploy/tls/make-certs.sh"
          PY_STUBS="${OLDEX_PYTHON_PACKAGE}"
          PY_EXAMPLE="${PROJECT_SOURCE_DIR}/clients/python/examples/oldex_example.py")
add_dependencies(oldex_security_test oldex-server oldexctl oldex_python_sources)

oldex_test(oldex_limits_test SOURCES limits_test.cc
           DEPS oldex_api_convert oldex_experiments oldex_api_proto LABELS integration)
target_compile_definitions(oldex_limits_test PRIVATE OLDEX_SERVER="$<TARGET_FILE:oldex-server>")
add_dependencies(oldex_limits_test oldex-server)

oldex_test(oldex_faults_test SOURCES faults_test.cc
           DEPS oldex_api_convert oldex_experiments oldex_api_proto LABELS integration)
target_compile_definitions(oldex_faults_test PRIVATE OLDEX_SERVER="$<TARGET_FILE:oldex-server>")
add_dependencies(oldex_faults_test oldex-server)
