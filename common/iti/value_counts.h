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
#include <span>
#include <utility>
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
  // A chunk holds between kChunkTarget/2 and 2*kChunkTarget entries, give or take one value's
  // entries (a value is never split across chunks).
  static constexpr std::size_t kChunkTarget = 128;

  struct Chunk {
    std::vector<ValueClassCount> entries;  // sorted by (value, cls)
    // Per class, the chunk's total and then (from index k) the largest count at any one of its
    // values: one allocation for both.
    std::vector<std::uint32_t> summary;
    const std::uint32_t* class_totals() const { return summary.data(); }
    const std::uint32_t* max_at_value() const { return summary.data() + summary.size() / 2; }
    std::uint32_t* class_totals() { return summary.data(); }
    std::uint32_t* max_at_value() { return summary.data() + summary.size() / 2; }
  };

  NumericCounts() = default;
  explicit NumericCounts(std::size_t num_classes) : num_classes_(num_classes) {}

  class Builder;
  class Cursor;

  // Merge returns the counts of the union of two instance sets.
  static NumericCounts Merge(const NumericCounts& a, const NumericCounts& b);

  void Add(double value, ClassId cls);
  // AddSorted adds one instance for each (value, class) of `xs`, which is sorted by (value,
  // class): each chunk the batch reaches is merged with its part of it once, where Add() would
  // move the chunk's tail once per instance.
  void AddSorted(std::span<const std::pair<double, ClassId>> xs);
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
  // SplitIfLarge halves chunk i if it is over 2 * kChunkTarget entries (and not one value);
  // true if it did.
  bool SplitIfLarge(std::size_t i);

  // SyncLast refreshes last_ after chunks_ changed shape (or a chunk's last value changed).
  void SyncLast();

  std::size_t num_classes_ = 0;
  std::vector<Chunk> chunks_;
  std::vector<double> last_;  // last_[i] = chunks_[i].entries.back().value, for ChunkFor()
};

// Builder makes counts from entries given in (value, cls) order, cutting chunks as they
// arrive, so each entry is copied once.  An entry with the key of the one before it adds to
// that entry's count.  Finish() hands the counts over and leaves the builder empty; its buffer
// is kept, so one builder reused for many attributes allocates only the chunks themselves.
class NumericCounts::Builder {
 public:
  explicit Builder(std::size_t num_classes) : num_classes_(num_classes), out_(num_classes) {}

  void Add(double value, ClassId cls, std::uint32_t count) {
    if (!run_.empty()) {
      ValueClassCount& last = run_.back();
      if (last.value == value && last.cls == cls) {
        last.count += count;
        return;
      }
      if (run_.size() >= kChunkTarget && last.value != value) Flush();
    }
    run_.push_back({value, cls, count});
  }
  NumericCounts Finish();

 private:
  void Flush();

  std::size_t num_classes_;
  NumericCounts out_;
  std::vector<ValueClassCount> run_;  // the entries of the chunk being filled
};

// Cursor walks a NumericCounts' entries in (value, cls) order.  The counts must not change
// while it does.
class NumericCounts::Cursor {
 public:
  explicit Cursor(const NumericCounts& c) : chunks_(&c.chunks_) {}
  bool done() const { return chunk_ == chunks_->size(); }
  const ValueClassCount& get() const { return (*chunks_)[chunk_].entries[i_]; }
  void next() {
    if (++i_ == (*chunks_)[chunk_].entries.size()) ++chunk_, i_ = 0;  // chunks are never empty
  }

 private:
  const std::vector<Chunk>* chunks_;
  std::size_t chunk_ = 0, i_ = 0;
};

// MergeSorted feeds the union of two sorted entry sources into `out` in order (equal keys add
// up).  A source has done(), get() (a ValueClassCount) and next(), as Cursor does.
template <typename A, typename B>
void MergeSorted(A a, B b, NumericCounts::Builder& out) {
  while (!a.done() && !b.done()) {
    const ValueClassCount x = a.get(), y = b.get();
    if (y.value < x.value || (y.value == x.value && y.cls < x.cls)) {
      out.Add(y.value, y.cls, y.count);
      b.next();
    } else {
      out.Add(x.value, x.cls, x.count);
      a.next();
    }
  }
  for (; !a.done(); a.next()) out.Add(a.get().value, a.get().cls, a.get().count);
  for (; !b.done(); b.next()) out.Add(b.get().value, b.get().cls, b.get().count);
}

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
