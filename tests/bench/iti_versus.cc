// iti_versus — one stream, ITI's ways of following it, timed in one process so that the ratios
// between them hold on a noisy machine (tests/bench/iti_versus.py puts scikit-learn beside them).
//
//   iti_versus DATA.csv [--chunk 100] [--modes rebuild,adaptive,transpose,refit]
//              [--refit-every K] [--metric ks]
//
// The stream is DATA's rows in file order, `chunk` at a time.  Modes:
//   rebuild, adaptive, transpose  the incremental tree (InducerOptions::restructure), brought
//                                 up to date after every chunk;
//   refit                         our batch build of every row so far, after every chunk, which
//                                 replaces (and frees) the tree before it within the time, as
//                                 the incremental modes free what they replace (with
//                                 --refit-every K only after every K-th chunk, and the time
//                                 multiplied by K: an estimate, said so in the output).
// Prints one JSON object per mode on stdout: mode, seconds, instances, chunks, tests, and for
// the incremental modes the restructuring counts; the trees of all modes must be equal, and the
// tool fails (exit 1) if they are not.
#include <chrono>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "CLI/CLI.hpp"
#include "common/dataset/dataset.h"
#include "common/iti/inducer.h"

namespace {

using oldex::iti::Inducer;
using oldex::iti::InducerOptions;
using oldex::iti::Restructure;
using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct Result {
  double seconds = 0;
  std::optional<oldex::iti::Tree> tree;
  oldex::iti::RestructureCounts counts;
};

Result Incremental(const oldex::dataset::Dataset& d, std::size_t chunk, InducerOptions o) {
  Result r;
  const auto t0 = Clock::now();
  Inducer iti(d.schema, o);
  for (std::size_t i = 0; i < d.instances.size(); i += chunk) {
    const std::size_t k = std::min(chunk, d.instances.size() - i);
    if (!iti.AddBatch(std::span(d.instances).subspan(i, k)).ok()) std::exit(2);
  }
  r.tree = iti.Snapshot();
  r.seconds = SecondsSince(t0);
  r.counts = iti.Counts();
  return r;
}

Result Refit(const oldex::dataset::Dataset& d, std::size_t chunk, std::size_t every,
             InducerOptions o) {
  Result r;
  const std::size_t chunks = (d.instances.size() + chunk - 1) / chunk;
  // The tree in use, which each refit replaces (as the incremental modes' trees change in place
  // and free what they replace, within their time).
  std::optional<Inducer> current;
  for (std::size_t c = 0; c < chunks; ++c) {
    const bool last = c + 1 == chunks;
    if ((c + 1) % every != 0 && !last) continue;
    const std::size_t n = std::min(d.instances.size(), (c + 1) * chunk);
    const auto t0 = Clock::now();
    auto iti = Inducer::BuildBatch(d.schema, std::span(d.instances).first(n), o);
    if (!iti.ok()) std::exit(2);
    current.emplace(*std::move(iti));  // frees the tree it replaces, within the time
    const double s = SecondsSince(t0);
    // The last fit is timed once however it falls; the sampled ones stand for `every` fits.
    r.seconds += last && (c + 1) % every != 0 ? s : s * static_cast<double>(every);
  }
  // Taken once and timed, as the incremental modes take theirs.
  if (current) {
    const auto t0 = Clock::now();
    r.tree = current->Snapshot();
    r.seconds += SecondsSince(t0);
  }
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Time ITI's incremental modes and a batch refit after every chunk on one stream."};
  std::string path, metric_name = "ks";
  std::size_t chunk = 100, every = 1;
  std::vector<std::string> modes = {"rebuild", "adaptive", "transpose", "refit"};
  app.add_option("DATA", path, "CSV stream, label last, in arrival order")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--chunk", chunk, "rows per iteration")->check(CLI::Range(1, 100000000));
  app.add_option("--modes", modes, "which to run")
      ->delimiter(',')
      ->check(CLI::IsMember({"rebuild", "adaptive", "transpose", "refit"}));
  app.add_option("--refit-every", every, "refit: time every K-th refit only, times K")
      ->check(CLI::Range(1, 1000000));
  app.add_option("--metric", metric_name, "ks, gain or gain-ratio")
      ->check(CLI::IsMember({"ks", "gain", "gain-ratio"}));
  CLI11_PARSE(app, argc, argv);

  auto d = oldex::dataset::ReadDataset(path, {});
  if (!d.ok()) {
    std::fprintf(stderr, "iti_versus: %s\n", std::string(d.status().message()).c_str());
    return 2;
  }
  const InducerOptions base{.metric = *oldex::iti::ParseMetric(metric_name)};
  // The first mode timed would otherwise also pay for the process's first touch of its memory
  // (page faults and the allocator's first use; 5-30 % here): one untimed batch build of the
  // whole stream warms them for every mode alike.
  if (!Inducer::BuildBatch(d->schema, d->instances, base).ok()) return 2;
  std::optional<oldex::iti::Tree> first;
  int status = 0;
  for (const std::string& mode : modes) {
    InducerOptions o = base;
    o.restructure = oldex::iti::ParseRestructure(mode).value_or(Restructure::kRebuild);
    const Result r = mode == "refit" ? Refit(*d, chunk, every, o) : Incremental(*d, chunk, o);
    if (!first) first = r.tree;
    const bool same = *r.tree == *first;
    if (!same) status = 1;
    std::printf(
        "{\"mode\": \"%s\", \"seconds\": %.4f, \"estimated\": %s, \"instances\": %zu, "
        "\"chunks\": %zu, \"tests\": %zu, \"same_tree\": %s, \"transpositions\": %llu, "
        "\"rebuilds\": %llu, \"abandoned\": %llu, \"rebuilt_instances\": %llu, "
        "\"reused_instances\": %llu, \"searched_instances\": %llu}\n",
        mode.c_str(), r.seconds, mode == "refit" && every > 1 ? "true" : "false",
        d->instances.size(), (d->instances.size() + chunk - 1) / chunk, r.tree->num_tests(),
        same ? "true" : "false", static_cast<unsigned long long>(r.counts.transpositions),
        static_cast<unsigned long long>(r.counts.rebuilds),
        static_cast<unsigned long long>(r.counts.abandoned_transpositions),
        static_cast<unsigned long long>(r.counts.rebuilt_instances),
        static_cast<unsigned long long>(r.counts.reused_instances),
        static_cast<unsigned long long>(r.counts.searched_instances));
    std::fflush(stdout);
  }
  if (status != 0) std::fprintf(stderr, "iti_versus: the modes' trees differ\n");
  return status;
}
