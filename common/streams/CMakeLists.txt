# common/streams — benchmark streams with known change points and change-detection scoring;
# the study of OLDEX beside the classic drift detectors.
oldex_library(oldex_streams SOURCES streams.cc DEPS oldex_oldex oldex_simulator absl::str_format)
oldex_library(oldex_study SOURCES detectors.cc study.cc DEPS oldex_streams oldex_iti)
