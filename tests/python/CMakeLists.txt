# tests/python — the Python package (clients/python) with pytest under Debian's interpreter,
# importing it from the build tree; one ctest test per file.
file(GLOB PY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(t ${PY_TESTS})
  get_filename_component(n ${t} NAME_WE)
  add_test(NAME python.${n}
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(python.${n} PROPERTIES
    LABELS e2e
    ENVIRONMENT
      "PYTHONPATH=${OLDEX_PYTHON_PACKAGE};OLDEXCTL=$<TARGET_FILE:oldexctl>;OLDEX_SERVER_BIN=$<TARGET_FILE:oldex-server>")
endforeach()
