// capability.h — a test that needs what not every machine grants (mounting a file system, say)
// skips where it is missing, but cannot skip silently where it must run:
//
//   OLDEX_SKIP_UNLESS(MountTmpfs("size=1m"), "mount", "cannot mount a tmpfs (needs
//   CAP_SYS_ADMIN)");
//
// skips the test when the condition is false — unless the environment variable OLDEX_REQUIRE
// names the capability (a comma-separated list, or "all"), and then the test fails.  .ci/run
// sets OLDEX_REQUIRE to what its machine provides.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <string_view>

namespace oldex::testing {

// Required: OLDEX_REQUIRE lists `capability` (or is "all").
inline bool Required(std::string_view capability) {
  const char* env = std::getenv("OLDEX_REQUIRE");
  if (env == nullptr) return false;
  const std::string list = std::string(",") + env + ",";
  return list.find(",all,") != std::string::npos ||
         list.find(std::string(",") + std::string(capability) + ",") != std::string::npos;
}

}  // namespace oldex::testing

#define OLDEX_SKIP_UNLESS(capable, capability, why)                                           \
  do {                                                                                        \
    if (!(capable)) {                                                                         \
      if (::oldex::testing::Required(capability)) {                                           \
        FAIL() << (why) << ", and OLDEX_REQUIRE says this machine provides '" << (capability) \
               << "'";                                                                        \
      } else {                                                                                \
        GTEST_SKIP() << (why) << " (set OLDEX_REQUIRE=" << (capability)                       \
                     << " to make this a failure)";                                           \
      }                                                                                       \
    }                                                                                         \
  } while (0)
