add_subdirectory(oldexctl)
add_subdirectory(python)
add_subdirectory(loadgen)
