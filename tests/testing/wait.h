// wait.h — waiting on a condition with a deadline, so a test that waits can fail, not hang.
//
//   if (!WaitUntil([&] { return acked >= 10; }, std::chrono::seconds(30))) {
//     ADD_FAILURE() << "no 10 acknowledgements within 30 s";
//   }
#pragma once

#include <chrono>
#include <thread>

namespace oldex::testing {

// WaitUntil polls `done` every `poll` until it holds (true) or `timeout` has passed (false).
template <typename Done>
bool WaitUntil(Done done, std::chrono::milliseconds timeout,
               std::chrono::milliseconds poll = std::chrono::milliseconds(5)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(poll);
  }
  return true;
}

}  // namespace oldex::testing
