# Fuzz targets (libFuzzer; built only with -DOLDEX_FUZZ=ON and clang, see tests/fuzz/run.sh).
# Each reads untrusted bytes the way oldex does and must answer with a status, never crash.
# The seed corpus (tests/fuzz/corpus) is made by oldex_fuzz_seeds, built with the other tools.
add_custom_target(fuzz_targets)
function(oldex_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  oldex_executable(${name} SOURCES ${ARG_SOURCES} DEPS ${ARG_DEPS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz_targets ${name})
endfunction()

oldex_fuzzer(fuzz_tree_proto SOURCES tree_proto_fuzzer.cc DEPS oldex_iti_proto)
oldex_fuzzer(fuzz_oldex_state SOURCES oldex_state_fuzzer.cc DEPS oldex_oldex)
oldex_fuzzer(fuzz_train_request SOURCES train_request_fuzzer.cc DEPS oldex_server_core)
oldex_fuzzer(fuzz_session_import SOURCES session_import_fuzzer.cc DEPS oldex_server_core)
oldex_fuzzer(fuzz_dataset SOURCES dataset_fuzzer.cc DEPS oldex_dataset)
oldex_fuzzer(fuzz_rcb1_reply SOURCES rcb1_reply_fuzzer.cc DEPS oldex_rcb1)
