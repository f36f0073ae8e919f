# tests/web — the web console (oldex-web) in headless Chromium with Selenium, against real
# processes; screenshots and figures go to artifacts/ here.
add_test(NAME web.console
         COMMAND ${Python3_EXECUTABLE} -m pytest -q -s -p no:cacheprovider
                 ${CMAKE_CURRENT_SOURCE_DIR}/test_console.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(web.console PROPERTIES
  LABELS e2e
  TIMEOUT 900
  ENVIRONMENT
    "PYTHONPATH=${OLDEX_PYTHON_PACKAGE};OLDEXCTL=$<TARGET_FILE:oldexctl>;OLDEX_SERVER_BIN=$<TARGET_FILE:oldex-server>;OLDEX_ROBOTD_BIN=$<TARGET_FILE:oldex-robotd>;OLDEX_WEB_BIN=$<TARGET_FILE:oldex-web>;OLDEX_ARTIFACTS=${CMAKE_CURRENT_BINARY_DIR}/artifacts")
