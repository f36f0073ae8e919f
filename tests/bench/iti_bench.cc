// ITI's cost on the paper-like data of tests/bench/gen_paperlike.py (9 behaviours,
// 30 numeric attributes, drifting over 20 repetitions), for trees of 1k, 10k and 100k instances
// (and 1M for BM_Batch and BM_Iteration when its data is there: see Sizes below):
//   BM_Batch          batch build; counters: bytes of memory per stored instance
//   BM_Iteration      one OLDEX iteration (100 instances) into a tree of n - 100 instances
//   BM_OneInstance    one instance into a tree of n - 1 instances
//   BM_Stream         the whole stream incrementally in iterations of 100; the same memory
//                     counters, for the tree the stream leaves
//   BM_Classify       classification latency on the test set
// Run: build/tests/bench/iti_bench  (docs/benchmarks.md has the figures and the machine).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>
#include <mutex>
#include <optional>

#include "common/dataset/dataset.h"
#include "common/iti/inducer.h"

namespace {

using oldex::iti::Inducer;
using oldex::iti::Instance;

const oldex::dataset::Dataset& Data(std::int64_t n, bool test = false) {
  static std::map<std::pair<std::int64_t, bool>, oldex::dataset::Dataset> cache;
  static std::mutex mu;
  std::lock_guard<std::mutex> lock(mu);
  auto it = cache.find({n, test});
  if (it != cache.end()) return it->second;
  const std::string stem = std::string(OLDEX_BENCH_DATA) + "/paper" + std::to_string(n);
  auto d = oldex::dataset::ReadDataset(stem + (test ? ".test" : ".data"),
                                       {.names_path = stem + ".names"});
  if (!d.ok()) {
    std::fprintf(stderr, "%s\n", std::string(d.status().message()).c_str());
    std::abort();
  }
  return cache.emplace(std::make_pair(n, test), *std::move(d)).first->second;
}

Inducer Build(const oldex::dataset::Dataset& d, std::size_t count) {
  auto iti = Inducer::BuildBatch(d.schema, std::span(d.instances).first(count));
  if (!iti.ok()) std::abort();
  return *std::move(iti);
}

// CountMemory sets the counters of the memory `iti` holds per stored instance, by part.
void CountMemory(benchmark::State& state, const Inducer& iti) {
  const oldex::iti::MemoryUsage memory = iti.Memory();
  const double n = static_cast<double>(iti.num_instances());
  state.counters["bytes_per_instance"] = static_cast<double>(memory.total()) / n;
  state.counters["of_which_values"] = static_cast<double>(memory.instances) / n;
  state.counters["of_which_node_counts"] = static_cast<double>(memory.statistics) / n;
  state.counters["of_which_leaf_lists"] = static_cast<double>(memory.nodes) / n;
  state.counters["instances"] = n;
}

void BM_Batch(benchmark::State& state) {
  const auto& d = Data(state.range(0));
  std::optional<Inducer> last;
  for (auto _ : state) {
    last.reset();
    last = Build(d, d.instances.size());
    benchmark::DoNotOptimize(last->num_instances());
  }
  CountMemory(state, *last);
}

// Adds the last `k` instances of the stream to a tree of the ones before, then takes them away
// again (untimed), so every repetition starts from the same tree.
void AddLast(benchmark::State& state, std::size_t k) {
  const auto& d = Data(state.range(0));
  Inducer iti = Build(d, d.instances.size() - k);
  const auto last = std::span(d.instances).last(k);
  for (auto _ : state) {
    auto ids = iti.AddBatch(last);
    state.PauseTiming();
    if (!ids.ok() || !iti.RemoveBatch(*ids).ok()) std::abort();
    state.ResumeTiming();
  }
  const auto& c = iti.Counts();
  state.counters["transpositions_per_rep"] =
      static_cast<double>(c.transpositions) / static_cast<double>(2 * state.iterations());
}

void BM_Iteration(benchmark::State& state) { AddLast(state, 100); }
void BM_OneInstance(benchmark::State& state) { AddLast(state, 1); }

void BM_Stream(benchmark::State& state) {
  const auto& d = Data(state.range(0));
  for (auto _ : state) {
    Inducer iti(d.schema);
    for (std::size_t i = 0; i < d.instances.size(); i += 100) {
      const std::size_t k = std::min<std::size_t>(100, d.instances.size() - i);
      if (!iti.AddBatch(std::span(d.instances).subspan(i, k)).ok()) std::abort();
    }
    benchmark::DoNotOptimize(iti.num_instances());
    state.counters["transpositions"] = static_cast<double>(iti.Counts().transpositions);
    state.counters["cut_shifts"] = static_cast<double>(iti.Counts().cut_shifts);
    state.counters["test_swaps"] = static_cast<double>(iti.Counts().test_swaps);
    state.PauseTiming();
    CountMemory(state, iti);
    state.ResumeTiming();
  }
  state.counters["iterations_of_100"] = static_cast<double>(d.instances.size()) / 100;
}

void BM_Classify(benchmark::State& state) {
  const auto& d = Data(state.range(0));
  const auto& test = Data(state.range(0), true);
  Inducer iti = Build(d, d.instances.size());
  const oldex::iti::Tree tree = iti.Snapshot();
  std::size_t i = 0, right = 0, total = 0;
  for (auto _ : state) {
    const Instance& x = test.instances[i++ % test.instances.size()];
    const auto p = tree.Classify(x);
    right += p.label == x.label;
    ++total;
    benchmark::DoNotOptimize(p);
  }
  state.counters["accuracy"] = static_cast<double>(right) / static_cast<double>(total);
}

}  // namespace

// The sizes the build generates data for, and 1M where that data has been generated by hand
// (gen_paperlike.py OLDEX_BENCH_DATA/paper1000000 1000000 1; 0.2 GB, not made by the build).
void Sizes(benchmark::internal::Benchmark* b) {
  for (const std::int64_t n : {1000, 10000, 100000}) b->Arg(n);
  if (std::filesystem::exists(std::string(OLDEX_BENCH_DATA) + "/paper1000000.data")) {
    b->Arg(1000000);
  }
}

BENCHMARK(BM_Batch)->Apply(Sizes)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Iteration)->Apply(Sizes)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OneInstance)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Stream)
    ->Arg(1000)
    ->Arg(10000)
    ->Arg(100000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK(BM_Classify)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
