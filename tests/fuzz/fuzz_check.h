// fuzz_check.h — a property a fuzz target checks: when it does not hold, the target says which
// and aborts, which libFuzzer reports as a crash (keeping the input) and ctest as a failure.
#pragma once

#include <cstdio>
#include <cstdlib>

inline void FuzzRequire(bool holds, const char* property) {
  if (holds) return;
  std::fprintf(stderr, "fuzz property does not hold: %s\n", property);
  std::abort();
}
