# common/context — OLDEX: the context delimiter and the library of context models, built on ITI;
# sequences become its examples here (sequence_example.h).
oldex_library(oldex_context SOURCES example.cc sequence_example.cc evidence.cc context_library.cc delimiter.cc state.cc
              DEPS oldex_iti oldex_iti_proto oldex_proto oldex_behavior)
