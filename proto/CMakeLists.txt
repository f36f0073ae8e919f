# The API.  This file sits at the proto import root so protobuf_generate writes
# oldex/v1/*.pb.{h,cc} under the build tree; generated code is never committed.
add_library(oldex_proto STATIC oldex/v1/tree.proto)
protobuf_generate(TARGET oldex_proto LANGUAGE cpp IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(oldex_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(oldex_proto PUBLIC protobuf::libprotobuf)
