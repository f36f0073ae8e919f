// parallel.h — ParallelMap: independent runs on all cores, results in order.
//
//   std::vector<Score> scores = util::ParallelMap(seeds, [&](int i) { return Run(i); });
#pragma once

#include <algorithm>
#include <thread>
#include <vector>

namespace oldex::util {

// ParallelMap runs `run(i)` for i in [0, n) on all cores and returns the results in i's order,
// so an aggregate over them does not depend on scheduling.  Each run must own all of its state;
// `run` must not throw.
template <typename Run>
auto ParallelMap(int n, const Run& run) -> std::vector<decltype(run(0))> {
  std::vector<decltype(run(0))> out(static_cast<std::size_t>(std::max(n, 0)));
  const int threads =
      std::max(1, std::min(n, static_cast<int>(std::thread::hardware_concurrency())));
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&, t] {
      for (int i = t; i < n; i += threads) out[static_cast<std::size_t>(i)] = run(i);
    });
  }
  for (std::thread& th : pool) th.join();
  return out;
}

}  // namespace oldex::util
