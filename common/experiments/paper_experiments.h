// paper_experiments.h — the computations behind `oldexctl experiment paper` (paper §5.4–5.5),
// each a pure function of its options and seeds, returning the numbers the report prints.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/experiments/simulator.h"
#include "common/iti/tree.h"

namespace oldex::experiments {

// AccuracyByRepetition: ITI trained on all repetitions of one simulated run, tested on an
// independent run (another seed), per test repetition (paper §5.4: 100 % everywhere).
struct RepetitionAccuracy {
  int repetition;
  double accuracy;
};
std::vector<RepetitionAccuracy> AccuracyByRepetition(std::uint64_t train_seed,
                                                     std::uint64_t test_seed);

// OutOfContext (Fig. 10): trees trained on the first k % of repetitions tested on the rest
// ("early"), and on the last k % tested on the rest ("late"), for k = 10, 20, …, 90.
struct OutOfContextPoint {
  int percent;
  double early_on_late;
  double late_on_early;
};
std::vector<OutOfContextPoint> OutOfContext(std::uint64_t seed, std::uint64_t test_seed);

// SliceOne (SLICE-1, Harries et al., paper §4.2/§5.5): the repetition number added as an
// attribute and a batch tree built on the drift subset; the tests on it (cuts) are the context
// boundaries SLICE-1 would propose, with the depth of the shallowest.
struct SliceOneResult {
  std::vector<double> cuts;   // cuts of tests on "repetition", preorder
  int shallowest_depth = -1;  // -1 when time is not tested
  std::size_t tests = 0;      // all tests in the tree
};
SliceOneResult SliceOne(std::uint64_t seed);

// FirstDelimiter: the first repetition where OLDEX (the paper's rule) delimits a drift context
// on the drift subset, or -1 when it never does.
int FirstDelimiter(std::uint64_t seed);

// TableTwo (§5.5.2, Table II): 10-fold cross-validation over one simulated run of all nine
// behaviours in which, from repetition `break_at` on, no / one / both robots have lost the
// elbow.  The run's sequences are shuffled into `folds` folds; for each fold, trained on the
// others:
//   model 1  — ITI on the training sequences of the original configuration (with theta3);
//   model 2  — ITI on the training sequences of the damaged configuration only (the paper:
//              "trained exclusively using angle data … from the damaged robot");
//   model 2′ — the damaged model as OLDEX derives it (§3.3.3): model 1's instances with theta3
//              removed, plus the damaged ones.
// Each is tested on the held-out original and damaged sequences; mean ± sd over folds.  A model
// without training data, or a test set without data, is not available.  Without a breakdown
// the damaged test set is the damaged sequences of an independent run (seed + 1000, both
// robots breaking at `break_at`).
struct Cell {
  bool available = false;
  double mean = 0, sd = 0;
};
struct TableTwoRow {
  experiments::Broken broken = experiments::Broken::kNone;
  // [test set][model]: test set 0 = original, 1 = damaged; model 0 = 1, 1 = 2, 2 = 2′.
  Cell cells[2][3];
};
std::vector<TableTwoRow> TableTwo(std::uint64_t seed, int break_at = 10, int folds = 10);

// FirstDrift (Figs. 11, 12): OLDEX with `options` on the drift subset, up to its first drift
// delimiter.  `before` is the context it closed, `after` the one it opened (with its final
// tree, or the current tree if it is still current); `trigger` is the tree OLDEX compared
// against before's: before's model with the closing repetition added (rebuilt in batch, which
// ITI makes the same tree).  Each context's accuracy is on independent test data (test_seed)
// from its own repetitions (paper: 100 % for both).
struct DriftContext {
  int first_repetition = 0, last_repetition = 0;
  iti::Tree tree;
  double same_context_accuracy = 0;
};
struct DriftTrees {
  DriftContext before, after;
  iti::Tree trigger;
  int repetition = 0;                             // the repetition that closed `before`
  std::vector<std::string> old_tests, new_tests;  // what OLDEX compared (the event's)
};
std::optional<DriftTrees> FirstDrift(std::uint64_t seed, std::uint64_t test_seed,
                                     const context::DelimiterOptions& options = {
                                         .rule = context::Rule::kPaper});

}  // namespace oldex::experiments
