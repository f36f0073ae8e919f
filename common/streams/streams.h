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

#include "common/oldex/delimiter.h"

namespace oldex::streams {

struct StreamExample {
  int chunk = 0;  // the iteration the example belongs to
  int block = 0;  // which concept block (0, 1, …) generated it
  context::Example example;
};

struct Stream {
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

// Delimit feeds the stream to `oldex`, one OLDEX iteration per chunk, and returns every event.
std::vector<context::ContextEvent> Delimit(const Stream& stream, context::Delimiter& oldex);

// DriftAlarms: the chunks at which `events` delimit a drift context (kDrift events).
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

// ContextPerChunk: the current context of every chunk, from the events of Delimit().
std::vector<int> ContextPerChunk(const std::vector<context::ContextEvent>& events, int chunks);

}  // namespace oldex::streams
