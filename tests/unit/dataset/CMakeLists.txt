oldex_test(dataset_test SOURCES dataset_test.cc DEPS oldex_dataset oldex_iti_testing LABELS unit)
