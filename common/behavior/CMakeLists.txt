# common/behavior — sequences, attribute naming, the nine behaviours and Table I's servo error.
# It learns nothing: a robot links it.
oldex_library(oldex_behavior SOURCES joint_sequence.cc catalog.cc servo_error.cc DEPS oldex_util)
