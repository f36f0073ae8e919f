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
option(OLDEX_PYTHON "Build the Python package oldex (clients/python, pybind11)" ON)
if(OLDEX_SANITIZE OR OLDEX_FUZZ)
  set(OLDEX_PYTHON OFF)  # a sanitized module cannot load into Debian's interpreter
endif()
# The allocator of the programs that train trees (oldex-server, oldexctl, the ITI benchmarks).
# ITI allocates and frees small vectors at a high rate; glibc's malloc spent ~30 % of the
# server's CPU on them (docs/benchmarks.md), jemalloc cuts that and raises ingest ~20 %.  The
# sanitizer builds keep their own allocator.
set(OLDEX_MALLOC "jemalloc" CACHE STRING
    "allocator of the programs that train trees: jemalloc or system")
set_property(CACHE OLDEX_MALLOC PROPERTY STRINGS jemalloc system)
if(OLDEX_SANITIZE OR OLDEX_FUZZ)
  set(OLDEX_MALLOC system)
endif()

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
if(OLDEX_PYTHON)
  # The static libraries link into the Python module (a shared object) as well.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  # Debian's interpreter, whose numpy, scikit-learn and grpcio the package uses; another
  # python3 may come first on PATH.
  if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
endif()
find_package(GTest REQUIRED)
if(OLDEX_MALLOC STREQUAL "jemalloc")
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(JEMALLOC REQUIRED IMPORTED_TARGET jemalloc)
elseif(NOT OLDEX_MALLOC STREQUAL "system")
  message(FATAL_ERROR "OLDEX_MALLOC must be jemalloc or system, not ${OLDEX_MALLOC}")
endif()
# oldex_use_allocator(TARGET) links OLDEX_MALLOC into a program that trains trees.
function(oldex_use_allocator target)
  if(OLDEX_MALLOC STREQUAL "jemalloc")
    target_link_libraries(${target} PRIVATE PkgConfig::JEMALLOC)
  endif()
endfunction()

enable_testing()

add_subdirectory(proto)
add_subdirectory(common)
add_subdirectory(server)
add_subdirectory(robotd)
add_subdirectory(clients)
add_subdirectory(tests)
