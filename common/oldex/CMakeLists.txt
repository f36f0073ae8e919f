# common/oldex — OLDEX: the context delimiter and the library of context models (ITI only).
oldex_library(oldex_oldex SOURCES example.cc evidence.cc context_library.cc delimiter.cc state.cc
              DEPS oldex_iti oldex_iti_proto oldex_proto)
