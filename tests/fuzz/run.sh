#!/usr/bin/env bash
# Runs every fuzz target for SECONDS each, starting from the committed seed corpus (copied, so
# the run never edits it), and fails when any target finds a crash, a leak or a hang.
#   cmake -S . -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DOLDEX_FUZZ=ON -DOLDEX_BENCHMARKS=OFF
#   ninja -C build-fuzz fuzz_targets
#   tests/fuzz/run.sh build-fuzz 6        # CI: under a minute in all
#   tests/fuzz/run.sh build-fuzz 3600     # a long local run; new crashes land in build-fuzz/fuzz-out
# A crash input is kept as build-fuzz/fuzz-out/TARGET/crash-…: reproduce with
# `build-fuzz/tests/fuzz/fuzz_TARGET FILE`, fix, and add FILE to tests/fuzz/corpus/TARGET with a
# regression test beside the code it broke.
set -euo pipefail
cd "$(dirname "$0")/../.."
build=$(realpath "${1:?usage: tests/fuzz/run.sh BUILD_DIR [SECONDS]}")
seconds=${2:-8}
out="$build/fuzz-out"
status=0
printf '%-16s %10s %8s %s\n' target executions corpus result
for corpus in tests/fuzz/corpus/*/; do
  target=$(basename "$corpus")
  work="$out/$target"
  rm -rf "$work" && mkdir -p "$work/corpus"
  cp "$corpus"* "$work/corpus/"
  log="$work/log"
  if (cd "$work" && ASAN_OPTIONS=detect_leaks=1 "$build/tests/fuzz/fuzz_$target" \
        -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
        corpus >"$log" 2>&1); then
    result=ok
  else
    result="FAILED (see $log)"
    status=1
  fi
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo '?')
  size=$(find "$work/corpus" -type f | wc -l)
  printf '%-16s %10s %8s %s\n' "$target" "$runs" "$size" "$result"
done
exit $status
