// streams.h — benchmark streams with known change points (docs/streams.md), as
// OLDEX examples cut into iterations of a fixed chunk size.
//
//   Stream s = Stagger({.seed = 3, .concepts = "ABCA"});
//   context::Delimiter oldex;
//   std::vector<context::ContextEvent> events = Delimit(s, oldex);
//   ChangeScore score = ScoreAlarms(DriftAlarms(events), s.changes);
//
// Iterations (chunks) are numbered from 0 here; OLDEX numbers the iterations it has ended
// from 1, so OLDEX iteration i is chunk i - 1 (Delimit() and DriftAlarms() convert).
// The same options give the same stream.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/context/delimiter.h"
#include "common/experiments/simulator.h"

namespace oldex::experiments {

struct StreamExample {
  int chunk = 0;  // the iteration the example belongs to
  int block = 0;  // which concept block (0, 1, …) generated it
  context::Example example;
};

struct Stream {
  std::vector<std::string> attributes;      // every example's attributes, in column order
  std::vector<StreamExample> examples;      // in arrival order
  std::vector<std::string> block_concepts;  // the concept of each block ("A", "θ=8", …)
  std::vector<int> block_first_chunk;       // the chunk holding each block's first example
  std::vector<int> changes;                 // block_first_chunk without block 0
  int chunks = 0;
};

// STAGGER (Schlimmer & Granger 1986): size, color, shape uniform; concept A = small ∧ red,
// B = green ∨ circle, C = medium ∨ large; labels "yes"/"no".  `concepts` is the block order,
// e.g. "ABCABC" for the recurring version.
struct StaggerOptions {
  std::uint64_t seed = 1;
  std::string concepts = "ABCA";
  int per_concept = 40;
  int chunk = 10;
};
Stream Stagger(const StaggerOptions& options);

// SEA (Street & Kim 2001): f1, f2, f3 uniform on [0, 10]; class "yes" iff f1 + f2 ≤ θ, one θ per
// block; each label flipped with probability `noise`.
struct SeaOptions {
  std::uint64_t seed = 1;
  std::vector<double> thresholds = {8, 9, 7, 9.5};
  int per_concept = 2500;
  int chunk = 250;
  double noise = 0.1;
};
Stream Sea(const SeaOptions& options);

// AGRAWAL (Agrawal, Imielinski & Swami 1993): nine attributes of a loan applicant — salary,
// commission, age, elevel (e0–e4), car (car1–car20), zipcode (zip0–zip8), hvalue, hyears,
// loan — and ten classification functions F1–F10 (docs/streams.md gives them); labels
// "yes" (group A) / "no".  `functions` is the block order (1–10); each label is flipped with
// probability `noise`.
struct AgrawalOptions {
  std::uint64_t seed = 1;
  std::vector<int> functions = {1, 3, 5, 1, 3, 5};
  int per_concept = 1500;
  int chunk = 100;
  double noise = 0.05;
};
Stream Agrawal(const AgrawalOptions& options);

// Rotating hyperplane (Hulten, Spencer & Domingos 2001): x1…x`dimensions` uniform on [0, 1);
// "yes" iff Σ wᵢxᵢ ≥ ½ Σ wᵢ.  Each concept letter has its own weights (uniform on [0, 1),
// drawn from the seed and the letter, so a letter that returns brings its weights back).
// Drift is gradual: over the first `transition` examples of a block the weights move linearly
// from the previous block's to the block's own.  Labels flipped with probability `noise`.
struct HyperplaneOptions {
  std::uint64_t seed = 1;
  std::string concepts = "ABCA";
  int dimensions = 10;
  int per_concept = 2000;
  int chunk = 100;
  int transition = 500;
  double noise = 0.05;
};
Stream Hyperplane(const HyperplaneOptions& options);

// Random RBF (Bifet et al., MOA): `centroids` Gaussian centroids in [0, 1)^`dimensions`, each
// with a class (c0…c`classes`-1), a spread and a weight; an example is drawn from a centroid
// chosen by weight.  Each concept letter has its own centroids (drawn from the seed and the
// letter); within a block every centroid moves `speed` per example in its own direction,
// bouncing off the unit cube's faces, so a block drifts gradually and a letter that returns
// starts from its own centroids again.
struct RbfOptions {
  std::uint64_t seed = 1;
  std::string concepts = "ABCA";
  int dimensions = 10;
  int classes = 2;
  int centroids = 50;
  int per_concept = 2000;
  int chunk = 100;
  double speed = 0.0001;
};
Stream Rbf(const RbfOptions& options);

// ImitationGame: the simulator's imitation game (common/experiments/simulator.h) as a stream, one
// chunk per repetition.  A block is a run of repetitions whose sequences have the same joints,
// so a robot that loses its elbow starts a block ("without theta3"); with no breakdown the
// stream is one block ("all joints") that drifts slowly, with no change point.
Stream ImitationGame(const experiments::SimulatorOptions& options);

// Delimit feeds the stream to `oldex`, one OLDEX iteration per chunk, and returns every event.
std::vector<context::ContextEvent> Delimit(const Stream& stream, context::Delimiter& oldex);

// DriftAlarms: the chunks at which `events` declare a drift (kDrift events, and kRecurrence
// events with evidence: a drift that re-used a stored context).
std::vector<int> DriftAlarms(const std::vector<context::ContextEvent>& events);

// ChangeScore follows docs/streams.md#scoring-change-detection: a change is detected by the first
// alarm at or after it and before the next change; its delay is that alarm's chunk minus the
// change's.  All other alarms are false.
struct ChangeScore {
  int changes = 0;
  int detected = 0;
  int missed = 0;
  int false_alarms = 0;
  std::vector<int> delays;  // in chunks, one per detected change, in order
};
ChangeScore ScoreAlarms(const std::vector<int>& alarm_chunks, const std::vector<int>& changes);

// Reuse counts recurring blocks (a concept seen in an earlier block) and how many of them
// ended on a context that had already served that concept in an earlier block.  `context_at`
// gives the current context of every chunk.
struct ReuseScore {
  int recurring_blocks = 0;
  int reused = 0;
};
ReuseScore ScoreReuse(const Stream& stream, const std::vector<int>& context_at);

// ConceptF1 is Halstead et al.'s concept-identification measure (C-F1): for each concept, the
// best F1 of any context's examples against that concept's (an example belongs to the context
// current in its chunk), averaged over concepts.  1 when every concept has a context of its own
// serving exactly its examples, whether the concept recurs or not.
double ConceptF1(const Stream& stream, const std::vector<int>& context_at);

// ContextPerChunk: the current context of every chunk, from the events of Delimit().
std::vector<int> ContextPerChunk(const std::vector<context::ContextEvent>& events, int chunks);

}  // namespace oldex::experiments
