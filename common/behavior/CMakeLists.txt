# common/behavior — sequences, attribute naming, the nine behaviours and the servo error
# (oldex_behavior, which learns nothing: a robot links it); the paper's simulator, which drives
# OLDEX in DelimitRepetitions (oldex_simulator: experiments and tests).
oldex_library(oldex_behavior SOURCES joint_sequence.cc catalog.cc servo_error.cc DEPS oldex_util)
oldex_library(oldex_simulator SOURCES simulator.cc DEPS oldex_behavior oldex_oldex)
