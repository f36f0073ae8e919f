oldex_test(oldexctl_iti_e2e_test SOURCES oldexctl_iti_test.cc DEPS oldex_iti_testing LABELS e2e)
target_compile_definitions(oldexctl_iti_e2e_test PRIVATE OLDEXCTL="$<TARGET_FILE:oldexctl>")
add_dependencies(oldexctl_iti_e2e_test oldexctl)
