// clock.h — wall-clock time as the API carries it (milliseconds since the Unix epoch).
#pragma once

#include <chrono>
#include <cstdint>

namespace oldex::util {

inline std::int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace oldex::util
