// fuzz_check.h — what a fuzz target reports beyond "no crash":
//   FuzzRequire(holds, "property"): when a property of an accepted input does not hold, the
//     target says which and aborts, which libFuzzer reports as a crash (keeping the input) and
//     ctest as a failure;
//   FuzzAccepted(): the target accepted its input (it parsed and went on).  The replay driver
//     (replay_main.cc) requires every seed of the corpus that is not named regression-* to be
//     accepted, so a change that refuses every input cannot pass with its properties unchecked.
#pragma once

#include <cstdio>
#include <cstdlib>

// FuzzAcceptedCount: how many inputs were accepted so far in this process.
inline int& FuzzAcceptedCount() {
  static int accepted = 0;
  return accepted;
}
inline void FuzzAccepted() { ++FuzzAcceptedCount(); }

inline void FuzzRequire(bool holds, const char* property) {
  if (holds) return;
  std::fprintf(stderr, "fuzz property does not hold: %s\n", property);
  std::abort();
}
