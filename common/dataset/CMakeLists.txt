oldex_library(oldex_dataset SOURCES dataset.cc DEPS oldex_iti oldex_util)
