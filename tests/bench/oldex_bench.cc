// OLDEX's cost per sequence on the paper's simulated data (common/experiments/simulator.h: nine
// behaviours × 5 instances × 20 repetitions, 15 frames of theta2/theta3), one iteration per
// repetition — what one server session's trainer does for a robot (oldex-loadgen sends the
// same data).  Counters: sequences per second, iterations per second.
//   BM_DelimitPaperStream     ToExample + Observe + EndIteration over the 900 sequences
//   BM_ToExample              the named-attribute example alone
// Run: build/tests/bench/oldex_bench  (figures: docs/benchmarks.md, "OLDEX").
#include <benchmark/benchmark.h>

#include "common/context/delimiter.h"
#include "common/context/sequence_example.h"
#include "common/experiments/simulator.h"

namespace {

using oldex::experiments::Simulate;
using oldex::experiments::SimulatedSequence;

const std::vector<SimulatedSequence>& Paper() {
  static const std::vector<SimulatedSequence> data = Simulate({.seed = 1});
  return data;
}

void BM_DelimitPaperStream(benchmark::State& state) {
  const auto& data = Paper();
  std::size_t iterations = 0;
  for (auto _ : state) {
    oldex::context::Delimiter oldex;
    benchmark::DoNotOptimize(oldex::experiments::DelimitRepetitions(data, oldex));
    iterations += static_cast<std::size_t>(oldex.iteration());
  }
  state.counters["sequences/s"] = benchmark::Counter(
      static_cast<double>(state.iterations() * data.size()), benchmark::Counter::kIsRate);
  state.counters["iterations/s"] =
      benchmark::Counter(static_cast<double>(iterations), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DelimitPaperStream)->Unit(benchmark::kMillisecond);

void BM_ToExample(benchmark::State& state) {
  const auto& data = Paper();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(oldex::context::ToExample(data[i++ % data.size()].sequence));
  }
}
BENCHMARK(BM_ToExample);

}  // namespace

BENCHMARK_MAIN();
