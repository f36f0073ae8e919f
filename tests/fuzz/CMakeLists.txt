# Fuzz targets: each reads untrusted bytes the way oldex does, must answer with a status and
# never crash, and checks properties of what it accepts (tests/fuzz/fuzz_check.h).
#  - With -DOLDEX_FUZZ=ON and clang: libFuzzer programs fuzz_TARGET (tests/fuzz/run.sh).
#  - Otherwise: fuzz_replay_TARGET runs the committed corpus (tests/fuzz/corpus/TARGET) once,
#    as the ctest test fuzz_corpus_TARGET, so every seed and regression input is a test.
# The seed corpus is made by oldex_fuzz_seeds, built with the other tools.
add_custom_target(fuzz_targets)
function(oldex_fuzzer target)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  if(OLDEX_FUZZ)
    oldex_executable(fuzz_${target} SOURCES ${ARG_SOURCES} DEPS ${ARG_DEPS})
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzz_targets fuzz_${target})
  else()
    oldex_executable(fuzz_replay_${target} SOURCES ${ARG_SOURCES} replay_main.cc
                     DEPS ${ARG_DEPS})
    add_test(NAME fuzz_corpus_${target}
             COMMAND fuzz_replay_${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
    set_tests_properties(fuzz_corpus_${target} PROPERTIES LABELS unit)
    add_dependencies(unit_tests fuzz_replay_${target})
  endif()
endfunction()

oldex_fuzzer(tree_proto SOURCES tree_proto_fuzzer.cc DEPS oldex_iti_proto)
oldex_fuzzer(oldex_state SOURCES oldex_state_fuzzer.cc DEPS oldex_context)
oldex_fuzzer(train_request SOURCES train_request_fuzzer.cc DEPS oldex_server_sessions)
oldex_fuzzer(session_import SOURCES session_import_fuzzer.cc DEPS oldex_server_sessions)
oldex_fuzzer(dataset SOURCES dataset_fuzzer.cc DEPS oldex_dataset)
oldex_fuzzer(rcb1_reply SOURCES rcb1_reply_fuzzer.cc DEPS oldex_rcb1)

if(NOT OLDEX_FUZZ)
  oldex_executable(oldex_fuzz_seeds SOURCES make_seeds.cc
                   DEPS oldex_context oldex_iti_proto oldex_experiments oldex_api_convert oldex_rcb1)
endif()
