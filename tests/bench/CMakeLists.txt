find_package(benchmark REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter)

# The data the benchmarks are measured on: gen_paperlike.py STEM N SEED (its docstring says what).
set(OLDEX_BENCH_DATA ${CMAKE_CURRENT_BINARY_DIR}/data)
set(OLDEX_GEN ${CMAKE_CURRENT_SOURCE_DIR}/gen_paperlike.py)
set(bench_files "")
foreach(n 1000 10000 100000)
  add_custom_command(
    OUTPUT ${OLDEX_BENCH_DATA}/paper${n}.data
    COMMAND ${CMAKE_COMMAND} -E make_directory ${OLDEX_BENCH_DATA}
    COMMAND ${Python3_EXECUTABLE} ${OLDEX_GEN} ${OLDEX_BENCH_DATA}/paper${n} ${n} 1
    DEPENDS ${OLDEX_GEN}
    COMMENT "Generating benchmark data: ${n} instances")
  list(APPEND bench_files ${OLDEX_BENCH_DATA}/paper${n}.data)
endforeach()
add_custom_target(bench_data DEPENDS ${bench_files})

oldex_executable(iti_bench SOURCES iti_bench.cc
  DEPS oldex_iti oldex_dataset benchmark::benchmark)
target_compile_definitions(iti_bench PRIVATE OLDEX_BENCH_DATA="${OLDEX_BENCH_DATA}")
add_dependencies(iti_bench bench_data)
oldex_use_allocator(iti_bench)

oldex_executable(vision_bench SOURCES vision_bench.cc DEPS oldex_vision oldex_sim benchmark::benchmark)
oldex_executable(robotd_bench SOURCES robotd_bench.cc
  DEPS oldex_motion oldex_camera oldex_api_convert benchmark::benchmark)
oldex_executable(angle_error SOURCES angle_error.cc DEPS oldex_vision oldex_sim oldex_kinematics CLI11::CLI11)
oldex_executable(oldex_bench SOURCES oldex_bench.cc
  DEPS oldex_context oldex_experiments benchmark::benchmark)
oldex_executable(oldex_rules SOURCES oldex_rules.cc DEPS oldex_experiments CLI11::CLI11)
oldex_executable(session_bench SOURCES session_bench.cc
  DEPS oldex_server_sessions oldex_experiments benchmark::benchmark)
oldex_executable(platform_bench SOURCES platform_bench.cc DEPS benchmark::benchmark)
oldex_executable(iti_versus SOURCES iti_versus.cc DEPS oldex_iti oldex_dataset CLI11::CLI11)
oldex_use_allocator(iti_versus)
# The threading models of a bidirectional stream, each a server process of its own.
oldex_executable(stream_models SOURCES stream_models.cc
  DEPS oldex_server_sessions oldex_api_proto oldex_util gRPC::grpc++ CLI11::CLI11)
# It must keep working (a benchmark that broke unnoticed measures nothing): one short round.
add_test(NAME stream_models_smoke
  COMMAND stream_models --streams 2 --seconds 0.5 --rounds 1)
set_tests_properties(stream_models_smoke PROPERTIES TIMEOUT 60 LABELS e2e)
