add_subdirectory(util)
add_subdirectory(iti)
add_subdirectory(dataset)
add_subdirectory(oldex)
