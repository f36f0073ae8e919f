# The API.  This file sits at the proto import root so protobuf_generate writes
# oldex/v1/*.pb.{h,cc} under the build tree; generated code is never committed.
#   oldex_proto      — messages only (trees, contexts, OLDEX state; used by the libraries)
#   oldex_api_proto  — every message and the gRPC services (server and clients)
add_library(oldex_proto STATIC oldex/v1/tree.proto oldex/v1/context.proto
                               oldex/v1/oldex_state.proto)
protobuf_generate(TARGET oldex_proto LANGUAGE cpp IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(oldex_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(oldex_proto PUBLIC protobuf::libprotobuf)

set(OLDEX_API_PROTOS oldex/v1/sequence.proto oldex/v1/learner.proto oldex/v1/console.proto
                     oldex/v1/admin.proto oldex/v1/robot_link.proto oldex/v1/server_config.proto)
add_library(oldex_api_proto STATIC ${OLDEX_API_PROTOS})
protobuf_generate(TARGET oldex_api_proto LANGUAGE cpp IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(
  TARGET oldex_api_proto
  LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(oldex_api_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(oldex_api_proto PUBLIC oldex_proto gRPC::grpc++ protobuf::libprotobuf)
