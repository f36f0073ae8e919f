#!/usr/bin/env bash
# Configures, builds (Release, warnings as errors, Ninja, 2 jobs) and runs every test with ctest.
# Release is what a robot host or a server runs, so the tests prove that build; for a debugger,
# configure another directory with -DCMAKE_BUILD_TYPE=RelWithDebInfo (the CMake default).
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DOLDEX_WERROR=ON >/dev/null
ninja -C build -j2
log=$(mktemp)
trap 'rm -f "$log"' EXIT
status=0
ctest --test-dir build --output-on-failure -j2 --timeout 900 | tee "$log" || status=$?
# A skipped test passes ctest; say so where nobody can miss it.
if grep -q "(Skipped)" "$log"; then
  echo "SKIPPED (the test names why; see tests/testing/capability.h):"
  grep "(Skipped)" "$log"
fi
exit $status
