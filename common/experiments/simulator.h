// simulator.h — the paper's data (§5.3–5.5): behaviours performed over repetitions of the
// imitation game with error that accumulates, and robots that break down.
//
//   SimulatorOptions o{.seed = 7, .break_at = 12, .broken = Broken::kOne};
//   std::vector<SimulatedSequence> data = Simulate(o);
//
// Part of oldex_experiments: DelimitRepetitions drives OLDEX, so the simulator is kept apart
// from oldex_behavior, which a robot links.
//
// The model, as the paper describes it:
//  - Repetition 0 is the original input angles; repetitions 1..5 are the "measured" ones and
//    6..19 are simulated by adding the same average change again (20 in all; §5.3).
//  - Each repetition adds a one-sided error step to every angle: the measured error Δ of
//    Table I for that joint at that angle (linear interpolation between Table I's angles,
//    repeated angles averaged, held constant beyond them).  Over r repetitions the drift is r·Δ.
//  - Each instance gets a random error uniform in ±(0–100 %) of Δ (§5.4).
//  - `drift_scale` scales the accumulating step (not the per-instance error): 0 gives a
//    stationary stream, 2 twice Table I's drift (the sensitivity study).
//  - Double-sided error (Fig. 8): the step's sign is drawn once per behaviour, joint and frame.
//  - Two robots take turns: robot "A" performs even repetitions, "B" odd ones.  From
//    repetition `break_at` on, a broken robot has lost its elbow: its sequences have no
//    theta3.  An intact robot imitating a broken teacher has more joints than it: it performs
//    the extra joint at its last observed angle (§5.5.2), so its theta3 is constant.
//  - The same seed gives the same data.
#pragma once

#include <cstdint>
#include <vector>

#include "common/behavior/catalog.h"
#include "common/behavior/joint_sequence.h"
#include "common/behavior/servo_error.h"
#include "common/context/delimiter.h"

namespace oldex::experiments {

enum class Broken { kNone, kOne, kBoth };

struct SimulatorOptions {
  std::uint64_t seed = 1;
  int repetitions = 20;            // 0 .. repetitions-1
  int measured = 5;                // repetitions 1..measured count as measured
  int instances_per_behavior = 5;  // per repetition
  bool double_sided = false;
  double drift_scale = 1;              // multiplies the accumulating step (0: noise, no drift)
  int break_at = -1;                   // repetition the elbow is lost; -1 never
  Broken broken = Broken::kNone;       // which robots lose it ("A" for kOne)
  std::vector<std::string> behaviors;  // names from PaperBehaviors(); empty = all nine
};

struct SimulatedSequence {
  behavior::JointSequence sequence;  // iteration = repetition
  bool simulated = false;            // false for repetition 0 and the measured ones
};

std::vector<SimulatedSequence> Simulate(const SimulatorOptions& options);

// DelimitRepetitions feeds `data` (in Simulate()'s order) to `oldex`, one OLDEX iteration per
// repetition, and returns every event.  OLDEX iteration i is repetition i - 1.
std::vector<context::ContextEvent> DelimitRepetitions(const std::vector<SimulatedSequence>& data,
                                                      context::Delimiter& oldex);

}  // namespace oldex::experiments
