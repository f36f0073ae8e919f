// sensitivity_study.h — how OLDEX's drift rule depends on what it compares and on how fast the
// data drift, on the paper's robot data and on benchmark streams with known change points
// (`oldexctl experiment paper`, issue 3 §5).  Pure functions of their options and seeds.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "common/context/delimiter.h"
#include "common/experiments/simulator.h"
#include "common/experiments/streams.h"

namespace oldex::experiments {

// Variant is one way of comparing trees.
struct Variant {
  std::string name;
  context::DelimiterOptions options;
};
// ComparisonVariants: the paper's rule (all decision nodes, attribute sets, warm-up 1) first,
// then depth limits, comparison by position and a longer warm-up.
std::vector<Variant> ComparisonVariants();

// RobotDrift: OLDEX on the simulator's data with the accumulating step scaled by `drift_scale`
// (0 = stationary: every delimiter is false), over `seeds` seeds from `base_seed`.
struct RobotDriftResult {
  double runs_with_drift = 0;  // share of runs with at least one drift delimiter
  double mean_delimiters = 0;  // drift delimiters per run
  double median_first = -1;    // repetition of the first one (runs that have one); -1 none
};
RobotDriftResult RobotDrift(const Variant& variant, const std::vector<std::string>& behaviors,
                            double drift_scale, std::uint64_t base_seed, int seeds);

// ConfigurationStudy: the elbow lost by one or both robots at `break_at` (all nine behaviours),
// OLDEX with `missing_patience`; how many repetitions were learnt by a model of their own
// configuration (the joints their data have), and the configuration events.
struct ConfigurationResult {
  double matched = 0;               // share of repetitions learnt by a matching model
  double configuration_events = 0;  // per run
  double recurrences = 0;           // per run
  double median_first = -1;         // repetition of the first configuration event
};
ConfigurationResult ConfigurationStudy(experiments::Broken broken, int break_at, int patience,
                                       std::uint64_t base_seed, int seeds);

// StreamStudy: OLDEX on `make(seed)` for `seeds` seeds, scored against the known changes.
struct StreamResult {
  int runs = 0;
  int changes = 0, detected = 0, missed = 0, false_alarms = 0;  // summed over runs
  double median_delay = -1;                                     // chunks; -1 when none detected
  double false_per_1000 = 0;                                    // false alarms per 1000 examples
  int recurring_blocks = 0, reused = 0;                         // summed over runs
};
StreamResult StudyStream(const std::function<experiments::Stream(std::uint64_t)>& make,
                         const Variant& variant, std::uint64_t base_seed, int seeds);

}  // namespace oldex::experiments
