// oldex_rules: OLDEX's rules side by side on the benchmark streams with known change points
// (docs/oldex.md, "The rules on the benchmark streams").  Per stream and rule, over --seeds
// seeds: changes detected within 3 iterations, false alarms per 1,000 examples, contexts
// opened, C-F1 (streams::ConceptF1) and recurring blocks that ended on a context that had served
// their concept before.
//
//   build/tests/bench/oldex_rules --seeds 10
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "CLI/CLI.hpp"
#include "common/streams/streams.h"

namespace {

using oldex::context::Delimiter;
using oldex::context::DelimiterOptions;
using oldex::context::Rule;
namespace streams = oldex::streams;

struct Named {
  const char* name;
  std::function<streams::Stream(std::uint64_t)> make;
};

void Study(const Named& n, const char* rule_name, const DelimiterOptions& options, int seeds) {
  int within3 = 0, changes = 0, false_alarms = 0, reused = 0, recurring = 0;
  double contexts = 0, cf1 = 0;
  std::size_t examples = 0;
  for (int i = 1; i <= seeds; ++i) {
    const streams::Stream s = n.make(static_cast<std::uint64_t>(i));
    Delimiter d(options);
    const auto events = streams::Delimit(s, d);
    const streams::ChangeScore score =
        streams::ScoreAlarms(streams::DriftAlarms(events), s.changes);
    for (int delay : score.delays) within3 += delay <= 3;
    changes += score.changes;
    false_alarms += score.false_alarms;
    contexts += static_cast<double>(d.contexts().size());
    const std::vector<int> at = streams::ContextPerChunk(events, s.chunks);
    cf1 += streams::ConceptF1(s, at);
    const streams::ReuseScore reuse = streams::ScoreReuse(s, at);
    reused += reuse.reused;
    recurring += reuse.recurring_blocks;
    examples += s.examples.size();
  }
  std::printf("| %s | %s | %d / %d | %.3f | %.1f | %.3f | %d / %d |\n", n.name, rule_name, within3,
              changes, 1000.0 * false_alarms / static_cast<double>(examples), contexts / seeds,
              cf1 / seeds, reused, recurring);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("OLDEX's rules side by side on the benchmark streams (docs/oldex.md)");
  int seeds = 10;
  double confidence = DelimiterOptions{}.confidence;
  app.add_option("--seeds", seeds, "seeds per stream (1, 2, …)")->check(CLI::Range(1, 1000));
  app.add_option("--confidence", confidence, "the evidence rule's confidence")
      ->check(CLI::Range(0.5, 0.999999));
  CLI11_PARSE(app, argc, argv);
  const std::vector<Named> named = {
      {"AGRAWAL F1 F3 F5 F1 F3 F5, 5 % noise, 1,500 per concept, iterations of 100",
       [](std::uint64_t s) { return streams::Agrawal({.seed = s}); }},
      {"SEA 8 9 7 9.5 8 9 7 9.5, 10 % noise, 1,000 per concept, iterations of 100",
       [](std::uint64_t s) {
         return streams::Sea({.seed = s,
                              .thresholds = {8, 9, 7, 9.5, 8, 9, 7, 9.5},
                              .per_concept = 1000,
                              .chunk = 100});
       }},
      {"STAGGER ABCABC, 40 per concept, iterations of 10",
       [](std::uint64_t s) {
         return streams::Stagger({.seed = s, .concepts = "ABCABC", .per_concept = 40, .chunk = 10});
       }},
      {"hyperplane ABCA, gradual, 2,000 per concept, iterations of 100",
       [](std::uint64_t s) { return streams::Hyperplane({.seed = s}); }},
      {"RBF ABCA, moving centroids, 2,000 per concept, iterations of 100",
       [](std::uint64_t s) { return streams::Rbf({.seed = s}); }},
      {"AGRAWAL F1 only (no change), 9,000, iterations of 100",
       [](std::uint64_t s) {
         return streams::Agrawal({.seed = s, .functions = {1}, .per_concept = 9000});
       }},
  };
  std::printf("%d seeds; evidence at confidence %g\n\n", seeds, confidence);
  std::printf(
      "| stream | rule | detected within 3 iterations | false alarms / 1000 | contexts | C-F1 | "
      "re-used |\n|---|---|---|---|---|---|---|\n");
  for (const Named& n : named) {
    Study(n, "evidence", {.rule = Rule::kEvidence, .confidence = confidence}, seeds);
    Study(n, "paper", {.rule = Rule::kPaper}, seeds);
  }
  return 0;
}
