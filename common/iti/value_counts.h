// value_counts.h (internal) — the per-node, per-attribute class counts ITI keeps at decision
// nodes: for a numeric attribute, how many instances of each class have each value; for a
// symbolic one, how many of each class have each symbol.  Missing values are not counted here
// (they go to the false side of every test; see tree.h).
//
// NumericCounts is a sorted list of (value, class, count) entries cut into chunks, so that an
// insertion moves at most one chunk.  A chunk never splits the entries of one value, and keeps
// two summaries the split search uses to skip chunks that cannot hold the best cut:
// its class totals and, per class, the largest count of that class at any one of its values.
#pragma once

#include <cstdint>
#include <vector>

#include "common/iti/schema.h"

namespace oldex::iti::internal {

struct ValueClassCount {
  double value;
  ClassId cls;
  std::uint32_t count;
};

class NumericCounts {
 public:
  struct Chunk {
    std::vector<ValueClassCount> entries;  // sorted by (value, cls)
    std::vector<std::uint32_t> class_totals;
    std::vector<std::uint32_t> max_at_value;  // per class: max over values of count
  };

  NumericCounts() = default;
  explicit NumericCounts(std::size_t num_classes) : num_classes_(num_classes) {}

  // FromSorted builds the counts from entries sorted by (value, cls) with distinct keys.
  static NumericCounts FromSorted(std::size_t num_classes, std::vector<ValueClassCount> sorted);
  // Merge returns the counts of the union of two instance sets.
  static NumericCounts Merge(const NumericCounts& a, const NumericCounts& b);

  void Add(double value, ClassId cls);
  // Remove takes one instance away.  REQUIRES: (value, cls) is counted.
  void Remove(double value, ClassId cls);

  // CountInRange returns how many instances have lo <= value < hi.
  std::uint64_t CountInRange(double lo, double hi) const;

  const std::vector<Chunk>& chunks() const { return chunks_; }
  std::size_t num_classes() const { return num_classes_; }
  std::size_t num_entries() const;
  std::size_t bytes() const;  // heap bytes held

  // AddClass widens the per-class summaries by one class.
  void AddClass();

  // Entries returns every entry in order (for tests and merging).
  std::vector<ValueClassCount> Entries() const;

 private:
  // ChunkFor returns the index of the chunk where `value` belongs.
  std::size_t ChunkFor(double value) const;
  void Summarise(Chunk& c) const;
  void SplitIfLarge(std::size_t i);
  static void AppendChunks(NumericCounts& out, std::vector<ValueClassCount>& run);

  // SyncLast refreshes last_ after chunks_ changed shape (or a chunk's last value changed).
  void SyncLast();

  std::size_t num_classes_ = 0;
  std::vector<Chunk> chunks_;
  std::vector<double> last_;  // last_[i] = chunks_[i].entries.back().value, for ChunkFor()
};

// SymbolicCounts holds, per symbol, the class counts of the instances with that symbol.
class SymbolicCounts {
 public:
  SymbolicCounts() = default;
  explicit SymbolicCounts(std::size_t num_classes) : num_classes_(num_classes) {}

  void Add(std::uint32_t symbol, ClassId cls, std::int64_t n = 1);
  void MergeFrom(const SymbolicCounts& o);
  // Count returns the counts of `symbol` (num_classes entries), or nullptr if never seen.
  const std::uint32_t* Count(std::uint32_t symbol) const;
  std::size_t num_symbols() const { return num_classes_ ? counts_.size() / num_classes_ : 0; }
  std::size_t num_classes() const { return num_classes_; }
  std::size_t bytes() const { return counts_.capacity() * sizeof(std::uint32_t); }
  void AddClass();

 private:
  std::size_t num_classes_ = 0;
  std::vector<std::uint32_t> counts_;  // [symbol * num_classes + cls]
};

}  // namespace oldex::iti::internal
