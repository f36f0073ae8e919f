# clients/python — the Python package `oldex` (docs/python.md), assembled in the build tree:
#   ${OLDEX_PYTHON_PACKAGE}/oldex/          the package's sources, copied from here
#   ${OLDEX_PYTHON_PACKAGE}/oldex/_core*.so the C++ core (pybind11, core.cc)
#   ${OLDEX_PYTHON_PACKAGE}/oldex/v1/       the API's stubs, generated from the repository's
#                                           protos with Debian's grpc_python_plugin (never
#                                           committed)
# PYTHONPATH=${OLDEX_PYTHON_PACKAGE} imports it; `pip install ./clients/python` builds the same
# target and installs it (setup.py).
set(OLDEX_PYTHON_PACKAGE ${CMAKE_CURRENT_BINARY_DIR}/pkg CACHE INTERNAL "")
set(PY_OUT ${OLDEX_PYTHON_PACKAGE})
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

file(GLOB PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/oldex/*.py)
set(PY_COPIES)
foreach(f ${PY_SOURCES})
  get_filename_component(n ${f} NAME)
  add_custom_command(
    OUTPUT ${PY_OUT}/oldex/${n}
    COMMAND ${CMAKE_COMMAND} -E copy ${f} ${PY_OUT}/oldex/${n}
    DEPENDS ${f})
  list(APPEND PY_COPIES ${PY_OUT}/oldex/${n})
endforeach()
# The pure-Python modules import without the core (oldex.Client, oldex.v1): the integration
# tests run the example client on them in every build.
add_custom_target(oldex_python_sources ALL DEPENDS ${PY_COPIES} oldex_python_stubs)

if(NOT OLDEX_PYTHON)
  return()
endif()

pybind11_add_module(oldex_python_core MODULE core.cc)
set_target_properties(oldex_python_core PROPERTIES OUTPUT_NAME _core
                      LIBRARY_OUTPUT_DIRECTORY ${PY_OUT}/oldex)
target_include_directories(oldex_python_core PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(oldex_python_core PRIVATE ${OLDEX_WARNINGS})
target_link_libraries(oldex_python_core PRIVATE oldex_context oldex_iti)

# oldex_python: the whole package, ready to import from ${OLDEX_PYTHON_PACKAGE}.
add_custom_target(oldex_python ALL DEPENDS oldex_python_sources oldex_python_core)
