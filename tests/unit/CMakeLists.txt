add_subdirectory(iti)
add_subdirectory(dataset)
