oldex_library(oldex_iti_testing SOURCES testing.cc DEPS oldex_iti oldex_dataset GTest::gtest)
target_compile_definitions(oldex_iti_testing PUBLIC
  OLDEX_REFERENCE_DIR="${PROJECT_SOURCE_DIR}/tests/data")

oldex_test(iti_golden_test SOURCES golden_test.cc DEPS oldex_iti_testing LABELS unit)
oldex_test(iti_exactness_test SOURCES exactness_test.cc DEPS oldex_iti_testing LABELS unit)
oldex_test(iti_split_test SOURCES split_test.cc DEPS oldex_iti_testing LABELS unit)
oldex_test(iti_tree_test SOURCES tree_test.cc DEPS oldex_iti_testing oldex_iti_proto LABELS unit)
oldex_test(iti_prune_test SOURCES prune_test.cc DEPS oldex_iti_testing oldex_iti_proto LABELS unit)
oldex_test(iti_sort_keys_test SOURCES sort_keys_test.cc DEPS oldex_iti LABELS unit)
