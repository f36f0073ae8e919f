cmake_minimum_required(VERSION 3.25)
project(oldex VERSION 0.1.0 LANGUAGES CXX)

# oldex: robots that learn behaviours by watching each other.  See README.md and docs/.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(OLDEX_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(OLDEX_BENCHMARKS "Build the Google Benchmark programs under tests/bench" ON)
option(OLDEX_FUZZ "Build the libFuzzer targets under tests/fuzz (clang)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(OldexTargets)

find_package(absl CONFIG REQUIRED)
find_package(Protobuf REQUIRED)  # module mode: Debian ships no protobuf-config.cmake
find_package(gRPC CONFIG REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(PostgreSQL REQUIRED)
find_package(spdlog REQUIRED)
find_package(prometheus-cpp CONFIG REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(GTest REQUIRED)

enable_testing()

add_subdirectory(proto)
add_subdirectory(common)
add_subdirectory(server)
add_subdirectory(robotd)
add_subdirectory(clients)
add_subdirectory(tests)
