add_subdirectory(iti)
add_subdirectory(dataset)
add_subdirectory(oldex)
add_subdirectory(behavior)
