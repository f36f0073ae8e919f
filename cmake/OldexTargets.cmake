# Helpers that give every target of ours the same warnings and sanitizer flags.
# Third-party and generated code is compiled without warnings as errors (proto/CMakeLists.txt).

# Warnings are errors only when asked (-DOLDEX_WERROR=ON: CI and deploy/run-tests.sh): a user's
# build with another compiler or optimisation level must not fail on a new or false warning
# (GCC 12's -Wrestrict at -O3 is one).
option(OLDEX_WERROR "Treat warnings in oldex's own code as errors" OFF)
set(OLDEX_WARNINGS -Wall -Wextra -Wshadow -Wnon-virtual-dtor -Wno-missing-field-initializers)
# GCC 12 at -O2/-O3 reports -Wrestrict inside libstdc++'s own char_traits for "literal" + string
# (GCC bugs 105329, 105651: false positives, fixed in GCC 13); it says nothing about our code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  list(APPEND OLDEX_WARNINGS -Wno-restrict)
endif()
if(OLDEX_WERROR)
  list(APPEND OLDEX_WARNINGS -Werror)
endif()

# OLDEX_FUZZ (clang only): every target gets libFuzzer's coverage and ASan + UBSan; the fuzz
# targets under tests/fuzz link libFuzzer's main.
if(OLDEX_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "OLDEX_FUZZ needs clang: -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

if(OLDEX_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# oldex_library(NAME SOURCES ... DEPS ...): a static library of ours.
function(oldex_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${OLDEX_WARNINGS})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS})
endfunction()

# oldex_executable(NAME SOURCES ... DEPS ...): a program of ours.
function(oldex_executable name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${OLDEX_WARNINGS})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
endfunction()

# Every test labelled "unit" is also a dependency of the target `unit_tests`, so CI can build
# just those for its sanitizer pass.
if(NOT TARGET unit_tests)
  add_custom_target(unit_tests)
endif()

# oldex_test(NAME SOURCES ... DEPS ... LABELS ...): a GoogleTest program registered with ctest.
function(oldex_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  oldex_executable(${name} SOURCES ${ARG_SOURCES} DEPS ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  if("unit" IN_LIST ARG_LABELS)
    add_dependencies(unit_tests ${name})
  endif()
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                       PROPERTIES LABELS "${ARG_LABELS}" DISCOVERY_TIMEOUT 60)
endfunction()
