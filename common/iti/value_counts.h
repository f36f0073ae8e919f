// value_counts.h (internal) — the per-node, per-attribute class counts ITI keeps at decision
// nodes: for a numeric attribute, how many instances of each class have each value; for a
// symbolic one, how many of each class have each symbol.  Missing values are not counted here
// (they go to the false side of every test; see tree.h).
//
// NumericCounts is a sorted list of (value, class, count) entries cut into chunks, so that an
// insertion moves at most one chunk.  A chunk never splits the entries of one value, and has
// two summaries the split search uses to skip chunks that cannot hold the best cut: its class
// totals and, per class, a bound on the largest count of that class at any one of its values.
// The summaries of all chunks lie in one array, in chunk order: the search bounds runs of
// chunks from them before it reads any chunk's entries, and at a large node that read, one
// cache miss per chunk when each chunk had its own, was most of a search's time.
//
// A chunk may end in a short unsorted tail: at a large node an iteration's instances fall one
// or two to a chunk, and sorting each in would read and move the whole (cold) chunk for one
// entry.  AddSorted appends such small runs instead (the class totals stay exact; the largest
// count per class becomes an upper bound, which is all the search needs).  A chunk is sorted
// when a run does not fit its tail (or would take it past 2 * kChunkTarget entries), when an
// instance is added one at a time (Add) or removed, and when the search scans the chunk or the
// one after it (SortChunk); CountInRange and Entries read tails as they are.  What the counts
// hold, and what CountInRange, Entries and the search answer, is the same either way.
#pragma once

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "common/iti/schema.h"
#include "common/iti/sort_keys.h"

namespace oldex::iti::internal {

struct ValueClassCount {
  double value;
  ClassId cls;
  std::uint32_t count;
};

class NumericCounts {
 public:
  // A chunk holds between kChunkTarget/2 and 2*kChunkTarget entries, give or take one value's
  // entries (a value is never split across chunks).
  static constexpr std::size_t kChunkTarget = 128;

  // A chunk's tail may hold up to kMaxUnsorted entries appended since it was last sorted.
  static constexpr std::size_t kMaxUnsorted = 16;
  static_assert(kMaxUnsorted <= 255, "tail lengths are kept in a byte (unsorted_)");

  struct Chunk {
    // entries[0, size - unsorted(ci)) are sorted by (value, cls) with distinct keys; the rest
    // are in arrival order, and their keys may repeat each other's and the sorted ones'.  Every
    // value here lies above the previous chunk's values and at or below last_value(ci).
    std::vector<ValueClassCount> entries;
  };

  NumericCounts() = default;
  explicit NumericCounts(std::size_t num_classes) : num_classes_(num_classes) {}

  // FromSorted builds the counts from entries sorted by (value, cls) with distinct keys; Assign
  // makes these counts those, keeping the memory they hold where it can.
  static NumericCounts FromSorted(std::size_t num_classes, std::span<const ValueClassCount> sorted);
  void Assign(std::size_t num_classes, std::span<const ValueClassCount> sorted);
  // CompressKeys sets `out` to the entries of keys sorted by (value, class) (operator< of
  // SortKey; ids are not read), the counts of equal keys added up.
  static void CompressKeys(std::span<const SortKey> sorted, std::vector<ValueClassCount>& out);
  // MergeEntries sets `out` to the union of two entry lists sorted by (value, cls) with distinct
  // keys; the counts of equal keys add up.
  static void MergeEntries(std::span<const ValueClassCount> a, std::span<const ValueClassCount> b,
                           std::vector<ValueClassCount>& out);

  void Add(double value, ClassId cls);
  // AddSorted adds one instance for each (value, class) of `xs`, which is sorted by (value,
  // class) (operator< of SortKey; ids are not read): each chunk the batch reaches takes its
  // part of it once, merged in, or appended to its unsorted tail when the part is small and
  // the tail has room, where Add() would move the chunk's tail once per instance.
  void AddSorted(std::span<const SortKey> xs);
  // Remove takes one instance away.  REQUIRES: (value, cls) is counted.
  void Remove(double value, ClassId cls);
  // SortChunk sorts chunk ci's unsorted tail into it and makes its summaries exact;
  // SortChunks does so for every chunk (for tests).  Neither changes what is counted, nor the
  // chunks' number or bounds, so indices of chunks stay valid.
  void SortChunk(std::size_t ci);
  void SortChunks();

  // CountInRange returns how many instances have lo <= value < hi (lo may be -infinity): the
  // chunks wholly inside by their totals, the one or two at the ends entry by entry.
  std::uint64_t CountInRange(double lo, double hi) const;

  // The chunks, some of which may have unsorted tails (SortChunk).
  const std::vector<Chunk>& chunks() const { return chunks_; }
  // The largest value in chunk ci, and how many entries its unsorted tail holds.
  double last_value(std::size_t ci) const { return last_[ci]; }
  std::size_t unsorted(std::size_t ci) const { return unsorted_[ci]; }
  // Chunk ci's summaries, one count per class each: its class totals, and per class the
  // largest count of that class at one value among its sorted entries plus the class's count in
  // its unsorted tail (an upper bound on the largest at one value; exact once it is sorted).
  // REQUIRES: ci < chunks().size().
  const std::uint32_t* class_totals(std::size_t ci) const {
    return summaries_.data() + ci * 2 * num_classes_;
  }
  const std::uint32_t* max_at_value(std::size_t ci) const {
    return class_totals(ci) + num_classes_;
  }
  // PrefetchChunk asks for a chunk's entries to be brought into the cache, ahead of reading
  // them.  In a large node's counts most chunks an iteration reaches are cold: the binary
  // search into one is a chain of cache misses, one per probe, and a scan starts on one.
  // AddSorted asks for what it will touch in the next run's chunk while it adds the run before
  // (PrefetchForAdd), and the search for the next chunk it will scan, so that those misses
  // overlap the work.
  static void PrefetchChunk(const Chunk& c);
  std::size_t num_classes() const { return num_classes_; }
  std::size_t num_entries() const;  // entries held, unsorted tails' repeats included
  std::size_t bytes() const;        // heap bytes held

  // AddClass widens the per-class summaries by one class.
  void AddClass();

  // Entries returns every entry in order, with distinct keys (for tests); AppendEntries
  // appends them to `out`.  Unsorted tails are sorted into the copy, not into the chunks.
  std::vector<ValueClassCount> Entries() const;
  void AppendEntries(std::vector<ValueClassCount>& out) const;

 private:
  // ChunkFor returns the index of the chunk where `value` belongs.
  std::size_t ChunkFor(double value) const;
  std::uint32_t* mutable_class_totals(std::size_t ci) {
    return summaries_.data() + ci * 2 * num_classes_;
  }
  std::uint32_t* mutable_max_at_value(std::size_t ci) {
    return mutable_class_totals(ci) + num_classes_;
  }
  // Summarise computes sorted chunk ci's summaries from its entries.
  void Summarise(std::size_t ci);
  // SortedTail sets `out` to chunk ci's unsorted tail, sorted, the counts of equal keys added
  // up; AppendSorted appends the chunk's entries to `out` sorted, with distinct keys.
  void SortedTail(std::size_t ci, std::vector<ValueClassCount>& out) const;
  void AppendSorted(std::size_t ci, std::vector<ValueClassCount>& out) const;
  // Merge merges `add` (sorted, distinct keys) into sorted chunk ci, in place from the back,
  // and adds it to the chunk's summaries.  REQUIRES: chunk ci has no unsorted tail.
  void Merge(std::size_t ci, std::span<const ValueClassCount> add);
  // PrefetchForAdd asks for what AddSorted will touch in chunk ci: its summaries, and the end
  // of its entries where a run is appended (or, with a full tail, all of them).
  void PrefetchForAdd(std::size_t ci) const;
  // Append puts `add` (distinct keys) at the end of chunk ci's unsorted tail and adds it to the
  // chunk's summaries as max_at_value() describes.
  void Append(std::size_t ci, std::span<const ValueClassCount> add);
  // InsertChunk puts sorted `c` before chunk i (its summaries to be computed); EraseChunk takes
  // chunk i away.  Both keep last_, unsorted_ and the summaries in step.
  void InsertChunk(std::size_t i, Chunk c);
  void EraseChunk(std::size_t i);
  // SplitIfLarge halves chunk i if it is over 2 * kChunkTarget entries (and not one value);
  // true if it did.
  bool SplitIfLarge(std::size_t i);

  // SyncLast refreshes last_ after chunks_ changed shape (or a chunk's last value changed).
  void SyncLast();

  std::size_t num_classes_ = 0;
  std::vector<Chunk> chunks_;
  std::vector<double> last_;  // last_[i] = chunk i's largest value, for ChunkFor()
  // unsorted_[i] = how many of chunk i's last entries are unsorted (at most kMaxUnsorted).  Not
  // in Chunk: 8 more bytes in each Chunk cost the paper-like 10k stream 3-6 % (measured).
  std::vector<std::uint8_t> unsorted_;
  // Per chunk, 2 * num_classes_ counts: its class totals, then its max_at_value().
  std::vector<std::uint32_t> summaries_;
};

// SymbolicCounts holds, per symbol, the class counts of the instances with that symbol.
class SymbolicCounts {
 public:
  SymbolicCounts() = default;
  explicit SymbolicCounts(std::size_t num_classes) : num_classes_(num_classes) {}

  void Add(std::uint32_t symbol, ClassId cls, std::int64_t n = 1);
  // Reset empties the counts (keeping their memory) for `num_classes` classes.
  void Reset(std::size_t num_classes) {
    num_classes_ = num_classes;
    counts_.clear();
  }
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
