add_library(oldex_util INTERFACE)
target_include_directories(oldex_util INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(oldex_util INTERFACE absl::status absl::statusor absl::strings)
