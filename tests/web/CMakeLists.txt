# tests/web — the web console (oldex-web): test_console.py in headless Chromium with Selenium,
# test_gateway.py as a process without a browser; both against real processes.  Screenshots
# and figures go to artifacts/ here.  One ctest test per file.
foreach(n console gateway)
  add_test(NAME web.${n}
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -s -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/test_${n}.py
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(web.${n} PROPERTIES
    LABELS e2e
    TIMEOUT 900
    ENVIRONMENT
      "PYTHONPATH=${OLDEX_PYTHON_PACKAGE};OLDEXCTL=$<TARGET_FILE:oldexctl>;OLDEX_SERVER_BIN=$<TARGET_FILE:oldex-server>;OLDEX_ROBOTD_BIN=$<TARGET_FILE:oldex-robotd>;OLDEX_WEB_BIN=$<TARGET_FILE:oldex-web>;OLDEX_ARTIFACTS=${CMAKE_CURRENT_BINARY_DIR}/artifacts")
endforeach()
