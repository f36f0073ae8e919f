// paper_experiments.h — the computations behind `oldexctl experiment paper` (paper §5.4–5.5),
// each a pure function of its options and seeds, returning the numbers the report prints.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/behavior/simulator.h"

namespace oldex::oldexctl {

// The paper's subset for the drift study (§5.5.1).
inline const std::vector<std::string> kDriftSubset = {"waving", "hail_cab", "cheer"};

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

// FirstDelimiter: the first repetition where OLDEX (default options) delimits a drift context
// on the drift subset, or -1 when it never does.
int FirstDelimiter(std::uint64_t seed);

}  // namespace oldex::oldexctl
