// The server's training path without gRPC: Session::TrainMany on a real SQLite store in a
// scratch directory (validation, the durable append with its sync, OLDEX and ITI, the snapshot
// Classify reads), fed the paper's 900 simulated sequences one repetition per request, as
// oldex-loadgen --batch 45 sends them.  Compare with oldex_bench's BM_DelimitPaperStream (the
// OLDEX part alone) to see what the rest of the path costs.  Counter: sequences per second.
//   BM_TrainPaperSession     a new session per iteration of the benchmark
//   BM_ClassifyPaperSession  Session::Classify (what the Classify handler does besides
//                            authentication, rate limits and gRPC) on the trained session,
//                            the last repetition's 45 sequences in turn
// Run: build/tests/bench/session_bench  (figures: docs/benchmarks.md, "The training path").
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include "server/sessions/convert.h"
#include "server/sessions/session.h"
#include "server/store/sqlite_store.h"
#include "tests/testing/paper_requests.h"

namespace {

using namespace oldex;

// ScratchStore: a SQLite store in a directory of its own, removed with it.
struct ScratchStore {
  ScratchStore()
      : dir(std::filesystem::temp_directory_path() /
            ("oldex_session_bench_" + std::to_string(getpid()))) {
    std::filesystem::create_directories(dir);
    auto s = server::SqliteStore::Open((dir / "oldex.db").string());
    if (s.ok()) {
      store = *std::move(s);
    } else {
      error = std::string(s.status().message());
    }
  }
  ~ScratchStore() {
    store.reset();
    std::filesystem::remove_all(dir);
  }
  std::filesystem::path dir;
  std::unique_ptr<server::SqliteStore> store;
  std::string error;  // why there is no store
};

void BM_TrainPaperSession(benchmark::State& state) {
  ScratchStore scratch;
  if (!scratch.store) {
    state.SkipWithError(scratch.error.c_str());
    return;
  }
  auto& store = scratch.store;
  const server::Limits limits;
  const auto config = server::NormalizeConfig({}, limits);
  std::size_t sequences = 0;
  int n = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const std::string name = "bench-" + std::to_string(n++);
    auto stored = store->CreateSession(name, config->SerializeAsString(), 0);
    if (!stored.ok()) {
      state.SkipWithError(std::string(stored.status().message()).c_str());
      return;
    }
    server::Session session(*stored, *config, limits);
    const auto requests = testing::PaperIterations(name, {.seed = 1});
    state.ResumeTiming();
    for (const auto& r : requests) {
      auto response = session.Train(r, *store);
      if (!response.ok()) {
        state.SkipWithError(std::string(response.status().message()).c_str());
        return;
      }
      sequences += static_cast<std::size_t>(r.sequences_size());
    }
  }
  state.counters["sequences/s"] =
      benchmark::Counter(static_cast<double>(sequences), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TrainPaperSession)->Unit(benchmark::kMillisecond);

void BM_ClassifyPaperSession(benchmark::State& state) {
  ScratchStore scratch;
  if (!scratch.store) {
    state.SkipWithError(scratch.error.c_str());
    return;
  }
  const server::Limits limits;
  const auto config = server::NormalizeConfig({}, limits);
  auto stored = scratch.store->CreateSession("classify", config->SerializeAsString(), 0);
  if (!stored.ok()) {
    state.SkipWithError(std::string(stored.status().message()).c_str());
    return;
  }
  server::Session session(*stored, *config, limits);
  const auto requests = testing::PaperIterations("classify", {.seed = 1});
  for (const auto& r : requests) {
    if (auto trained = session.Train(r, *scratch.store); !trained.ok()) {
      state.SkipWithError(std::string(trained.status().message()).c_str());
      return;
    }
  }
  std::vector<v1::JointSequence> queries(requests.back().sequences().begin(),
                                         requests.back().sequences().end());
  for (auto& q : queries) q.clear_label();
  std::size_t k = 0;
  for (auto _ : state) {
    auto r = session.Classify(queries[k++ % queries.size()], std::nullopt);
    if (!r.ok()) {
      state.SkipWithError(std::string(r.status().message()).c_str());
      return;
    }
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_ClassifyPaperSession)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
