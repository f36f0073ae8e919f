# clients/python — an example client; its stubs are generated from the repository's protos at
# build time (never committed) with Debian's grpc_python_plugin.
set(PY_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(PY_PROTOS tree sequence context learner admin robot_link)
set(PY_STUBS)
foreach(p ${PY_PROTOS})
  list(APPEND PY_STUBS ${PY_OUT}/oldex/v1/${p}_pb2.py ${PY_OUT}/oldex/v1/${p}_pb2_grpc.py)
endforeach()
list(TRANSFORM PY_PROTOS PREPEND ${PROJECT_SOURCE_DIR}/proto/oldex/v1/ OUTPUT_VARIABLE PY_SRCS)
list(TRANSFORM PY_SRCS APPEND .proto)
add_custom_command(
  OUTPUT ${PY_STUBS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PY_OUT}
  COMMAND protobuf::protoc -I${PROJECT_SOURCE_DIR}/proto --python_out=${PY_OUT}
          --grpc_out=${PY_OUT} --plugin=protoc-gen-grpc=/usr/bin/grpc_python_plugin ${PY_SRCS}
  DEPENDS ${PY_SRCS}
  COMMENT "Generating Python stubs for the oldex API")
add_custom_target(oldex_python_stubs ALL DEPENDS ${PY_STUBS})
