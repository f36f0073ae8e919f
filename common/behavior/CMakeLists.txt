#common / behavior — sequences, attribute naming, the nine behaviours, the paper's simulator.
oldex_library(
    oldex_behavior SOURCES joint_sequence.cc catalog.cc simulator.cc DEPS oldex_oldex oldex_util)
