// study.h — OLDEX beside the classic drift detectors (docs/oldex.md, "The study"): each method
// is tested, then trained, iteration by iteration, on streams with known change points and on
// the imitation game, and scored by docs/streams.md's measures.
//
//   for (const NamedStream& s : StudyStreams())
//     for (const Method& m : StudyMethods(0.99)) Print(Study(s, m, /*base_seed=*/1, /*seeds=*/10));
//
// `bench/oldex_rules` prints the study; `oldexctl experiment paper` reports it with a plot.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/context/delimiter.h"
#include "common/experiments/detectors.h"
#include "common/experiments/streams.h"

namespace oldex::experiments {

// RunResult: one method's run over one stream.
struct RunResult {
  std::vector<int> context_at;  // per chunk, the model (context) that learnt it
  std::vector<int> alarms;      // chunks at which the method declared a change
  int contexts = 0;             // models opened
  std::uint64_t right = 0;      // examples classified right before they were learnt
  std::uint64_t tested = 0;     // examples classified before they were learnt
};

// RunOldex: OLDEX with `options`.  An alarm is every event that changes the current context
// (a drift, a configuration change, a recurrence).
RunResult RunOldex(const Stream& stream, const context::DelimiterOptions& options);

// RunRestarting: one ITI that restarts when the detector made by `make_detector` alarms; the
// new tree learns the alarming iteration, as OLDEX's new context does.  Without a detector
// (an empty function) the tree never restarts.
RunResult RunRestarting(const Stream& stream,
                        const std::function<std::unique_ptr<Detector>()>& make_detector);

struct Method {
  std::string name;
  std::function<RunResult(const Stream&)> run;
};

// StudyMethods: OLDEX with the evidence rule at `confidence` and with the paper's rule; then,
// unless `oldex_only`, DDM, ADWIN and Page–Hinkley each driving a restarting ITI, and one ITI
// that never restarts.
std::vector<Method> StudyMethods(double confidence, bool oldex_only = false);

struct NamedStream {
  std::string name;   // short, for tables and plots ("AGRAWAL")
  std::string setup;  // what it is, in words
  std::function<Stream(std::uint64_t seed)> make;
};

// StudyStreams: AGRAWAL (recurring functions), SEA, STAGGER, rotating hyperplane (gradual),
// random RBF, AGRAWAL with no change (false alarms), and the imitation game: three and nine
// behaviours with Table I's drift, and nine with the elbow lost at repetition 10.
std::vector<NamedStream> StudyStreams();

// StudyRow: one method on one stream over seeds base_seed, base_seed + 1, ….
struct StudyRow {
  int runs = 0;
  int changes = 0;            // summed over runs
  int within3 = 0;            // changes detected within 3 iterations
  double median_delay = -1;   // iterations; -1 when none was detected
  double false_per_1000 = 0;  // false alarms per 1,000 examples
  double contexts = 0;        // models opened per run
  double concept_f1 = 0;      // ConceptF1, mean over runs
  double accuracy = 0;        // prequential, over all runs' examples
};
StudyRow Study(const NamedStream& stream, const Method& method, std::uint64_t base_seed, int seeds);

// Median of `v`; -1 when empty.
double Median(std::vector<double> v);

}  // namespace oldex::experiments
