// oldex_rules: OLDEX's rules beside the classic drift detectors (common/experiments/study.h;
// docs/oldex.md, "The study").
//
//   build/tests/bench/oldex_rules --seeds 10
//
// Per stream and method, over --seeds seeds: changes detected within 3 iterations, the median
// delay, false alarms per 1,000 examples, contexts (models) opened, C-F1 (experiments::ConceptF1)
// and prequential accuracy (examples classified right before they were learnt).
#include <cstdio>

#include "CLI/CLI.hpp"
#include "common/experiments/study.h"

int main(int argc, char** argv) {
  namespace experiments = oldex::experiments;
  CLI::App app(
      "OLDEX's rules beside DDM, ADWIN and Page-Hinkley on the benchmark streams and the "
      "imitation game (docs/oldex.md)");
  int seeds = 10;
  double confidence = oldex::context::DelimiterOptions{}.confidence;
  bool oldex_only = false;
  app.add_option("--seeds", seeds, "seeds per stream (1, 2, …)")->check(CLI::Range(1, 1000));
  app.add_option("--confidence", confidence, "the evidence rule's confidence")
      ->check(CLI::Range(0.5, 0.999999));
  app.add_flag("--oldex-only", oldex_only, "only OLDEX's two rules");
  CLI11_PARSE(app, argc, argv);
  std::printf("%d seeds; evidence at confidence %g\n\n", seeds, confidence);
  std::printf(
      "| stream | method | detected within 3 iterations | median delay | false alarms / 1000 | "
      "contexts | C-F1 | prequential accuracy |\n|---|---|---|---|---|---|---|---|\n");
  for (const experiments::NamedStream& s : experiments::StudyStreams()) {
    for (const experiments::Method& m : experiments::StudyMethods(confidence, oldex_only)) {
      const experiments::StudyRow r = experiments::Study(s, m, 1, seeds);
      char delay[32] = "–";
      if (r.median_delay >= 0) std::snprintf(delay, sizeof delay, "%g", r.median_delay);
      std::printf("| %s | %s | %d / %d | %s | %.3f | %.1f | %.3f | %.2f %% |\n", s.name.c_str(),
                  m.name.c_str(), r.within3, r.changes, delay, r.false_per_1000, r.contexts,
                  r.concept_f1, 100 * r.accuracy);
      std::fflush(stdout);
    }
  }
  return 0;
}
