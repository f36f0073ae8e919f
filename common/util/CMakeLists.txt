configure_file(version.h.in ${PROJECT_BINARY_DIR}/generated/common/util/version.h @ONLY)
add_library(oldex_util INTERFACE)
target_include_directories(oldex_util INTERFACE ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(oldex_util INTERFACE absl::status absl::statusor absl::strings)
