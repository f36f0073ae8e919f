#common / streams — benchmark streams with known change points and change - detection scoring.
oldex_library(oldex_streams SOURCES streams.cc DEPS oldex_oldex absl::str_format)
