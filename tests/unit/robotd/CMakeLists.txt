oldex_test(oldex_rcb1_test SOURCES rcb1_test.cc DEPS oldex_rcb1 LABELS unit)
oldex_test(oldex_body_test SOURCES body_test.cc DEPS oldex_body LABELS unit)
oldex_test(oldex_robotd_config_test SOURCES config_test.cc DEPS oldex_robotd LABELS unit)
target_compile_definitions(oldex_robotd_config_test PRIVATE OLDEX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
