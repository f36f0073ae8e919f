add_subdirectory(oldexctl)
