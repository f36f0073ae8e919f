oldex_test(oldexctl_iti_e2e_test SOURCES oldexctl_iti_test.cc DEPS oldex_iti_testing LABELS e2e)
target_compile_definitions(oldexctl_iti_e2e_test PRIVATE OLDEXCTL="$<TARGET_FILE:oldexctl>")
add_dependencies(oldexctl_iti_e2e_test oldexctl)
oldex_test(oldexctl_replay_e2e_test SOURCES oldexctl_replay_test.cc DEPS oldex_iti_testing LABELS e2e)
target_compile_definitions(oldexctl_replay_e2e_test PRIVATE OLDEXCTL="$<TARGET_FILE:oldexctl>")
add_dependencies(oldexctl_replay_e2e_test oldexctl)
target_link_libraries(oldexctl_replay_e2e_test PRIVATE nlohmann_json::nlohmann_json)
oldex_test(oldexctl_experiment_e2e_test SOURCES oldexctl_experiment_test.cc DEPS oldex_iti_testing
           LABELS e2e)
target_compile_definitions(oldexctl_experiment_e2e_test PRIVATE OLDEXCTL="$<TARGET_FILE:oldexctl>")
add_dependencies(oldexctl_experiment_e2e_test oldexctl)
oldex_test(robotd_e2e_test SOURCES robotd_test.cc LABELS e2e)
target_compile_definitions(robotd_e2e_test PRIVATE ROBOTD="$<TARGET_FILE:oldex-robotd>")
target_link_libraries(robotd_e2e_test PRIVATE nlohmann_json::nlohmann_json opencv_imgcodecs opencv_videoio)
add_dependencies(robotd_e2e_test oldex-robotd)
oldex_test(chain_e2e_test SOURCES chain_test.cc LABELS e2e)
target_compile_definitions(chain_e2e_test PRIVATE OLDEX_SERVER="$<TARGET_FILE:oldex-server>"
                                                  ROBOTD="$<TARGET_FILE:oldex-robotd>"
                                                  OLDEXCTL="$<TARGET_FILE:oldexctl>")
target_link_libraries(chain_e2e_test PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(chain_e2e_test oldex-server oldex-robotd oldexctl)
# deploy/: example configs parse, systemd units and Kubernetes manifests have what they need.
add_test(NAME deploy_check COMMAND ${PROJECT_SOURCE_DIR}/deploy/check.sh ${PROJECT_BINARY_DIR})
set_tests_properties(deploy_check PROPERTIES LABELS e2e)

# The soak for 60 s (tests/soak/run.sh; 600 s by hand): 100 robot streams and Classify, the
# server killed -9 and restarted half way, nothing acknowledged lost.
add_test(NAME soak_60s COMMAND ${PROJECT_SOURCE_DIR}/tests/soak/run.sh ${PROJECT_BINARY_DIR} 60 100
                               ${CMAKE_CURRENT_BINARY_DIR}/soak)
set_tests_properties(soak_60s PROPERTIES LABELS soak TIMEOUT 300 RUN_SERIAL TRUE)
# The gain metric against scikit-learn's entropy tree (an independent implementation).
add_test(NAME iti_gain_versus_sklearn
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/iti_gain_versus_sklearn.py
                 $<TARGET_FILE:oldexctl> ${CMAKE_CURRENT_BINARY_DIR}/gain_versus_sklearn)
set_tests_properties(iti_gain_versus_sklearn PROPERTIES LABELS e2e)
# The dependency graph follows the data flow (docs/architecture.md#dependency-rules): a robot
# learns nothing, so oldex-robotd holds no symbol of ITI (oldex::iti) or OLDEX (oldex::context).
add_test(NAME robotd_links_no_learner
         COMMAND sh -c "nm -C \"$1\" > \"$2\" && ! grep -E 'oldex::(iti|context)::' \"$2\""
                 robotd_links_no_learner $<TARGET_FILE:oldex-robotd>
                 ${CMAKE_CURRENT_BINARY_DIR}/oldex-robotd.symbols)
set_tests_properties(robotd_links_no_learner PROPERTIES LABELS e2e)
# Every #include follows the same graph, room by room (tests/e2e/include_rules.py lists the rules).
add_test(NAME include_rules COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/include_rules.py
                                    ${PROJECT_SOURCE_DIR})
set_tests_properties(include_rules PROPERTIES LABELS e2e)
