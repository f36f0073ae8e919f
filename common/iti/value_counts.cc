#include "common/iti/value_counts.h"

#include <algorithm>
#include <cassert>

namespace oldex::iti::internal {
namespace {

bool Less(const ValueClassCount& a, double value, ClassId cls) {
  return a.value < value || (a.value == value && a.cls < cls);
}

// MakeRoom lets `entries` take `more` entries without reallocating.  A chunk grows from
// kChunkTarget entries to twice that and then splits; a vector's own doubling would leave it a
// third empty on average (the incremental tree's value counts held 46 % more than their
// entries), so it grows by an eighth at a time instead.
void MakeRoom(std::vector<ValueClassCount>& entries, std::size_t more) {
  const std::size_t need = entries.size() + more;
  if (need > entries.capacity()) entries.reserve(need + need / 8);
}

bool SameKey(const ValueClassCount& a, const ValueClassCount& b) {
  return a.value == b.value && a.cls == b.cls;
}

}  // namespace

void NumericCounts::SortedTail(std::size_t ci, std::vector<ValueClassCount>& out) const {
  const std::vector<ValueClassCount>& e = chunks_[ci].entries;
  out.assign(e.end() - unsorted_[ci], e.end());
  std::sort(out.begin(), out.end(), [](const ValueClassCount& a, const ValueClassCount& b) {
    return Less(a, b.value, b.cls);
  });
  std::size_t w = 0;
  for (std::size_t r = 0; r < out.size(); ++r) {
    if (w > 0 && SameKey(out[w - 1], out[r])) {
      out[w - 1].count += out[r].count;
    } else {
      out[w++] = out[r];
    }
  }
  out.resize(w);
}

NumericCounts NumericCounts::FromSorted(std::size_t num_classes,
                                        std::span<const ValueClassCount> sorted) {
  NumericCounts out;
  out.Assign(num_classes, sorted);
  return out;
}

void NumericCounts::Assign(std::size_t num_classes, std::span<const ValueClassCount> sorted) {
  num_classes_ = num_classes;
  std::size_t i = 0, used = 0;
  while (i < sorted.size()) {
    std::size_t end = std::min(sorted.size(), i + kChunkTarget);
    while (end < sorted.size() && sorted[end].value == sorted[end - 1].value) ++end;
    if (used == chunks_.size()) chunks_.emplace_back();
    Chunk& c = chunks_[used++];
    c.entries.assign(sorted.begin() + static_cast<std::ptrdiff_t>(i),
                     sorted.begin() + static_cast<std::ptrdiff_t>(end));
    i = end;
  }
  chunks_.resize(used);
  unsorted_.assign(used, 0);
  summaries_.resize(used * 2 * num_classes_);
  for (std::size_t ci = 0; ci < used; ++ci) Summarise(ci);
  SyncLast();
}

void NumericCounts::SyncLast() {
  last_.resize(chunks_.size());
  for (std::size_t i = 0; i < chunks_.size(); ++i) last_[i] = chunks_[i].entries.back().value;
}

void NumericCounts::CompressKeys(std::span<const SortKey> sorted,
                                 std::vector<ValueClassCount>& out) {
  out.clear();
  out.reserve(sorted.size());
  for (const SortKey& k : sorted) {
    if (!out.empty() && out.back().value == k.value && out.back().cls == k.cls) {
      ++out.back().count;
    } else {
      out.push_back({k.value, k.cls, 1});
    }
  }
}

void NumericCounts::MergeEntries(std::span<const ValueClassCount> a,
                                 std::span<const ValueClassCount> b,
                                 std::vector<ValueClassCount>& out) {
  out.clear();
  out.reserve(a.size() + b.size());
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (Less(a[i], b[j].value, b[j].cls)) {
      out.push_back(a[i++]);
    } else if (Less(b[j], a[i].value, a[i].cls)) {
      out.push_back(b[j++]);
    } else {
      out.push_back({a[i].value, a[i].cls, a[i].count + b[j].count});
      ++i, ++j;
    }
  }
  out.insert(out.end(), a.begin() + static_cast<std::ptrdiff_t>(i), a.end());
  out.insert(out.end(), b.begin() + static_cast<std::ptrdiff_t>(j), b.end());
}

std::size_t NumericCounts::ChunkFor(double value) const {
  // The first chunk whose last value is >= value; else the last chunk.
  auto it = std::lower_bound(last_.begin(), last_.end(), value);
  if (it == last_.end()) return chunks_.size() - 1;
  return static_cast<std::size_t>(it - last_.begin());
}

void NumericCounts::PrefetchChunk(const Chunk& c) {
  const char* p = reinterpret_cast<const char*>(c.entries.data());
  const char* end = p + c.entries.size() * sizeof(ValueClassCount);
  for (; p < end; p += 64) __builtin_prefetch(p);  // a cache line at a time
}

void NumericCounts::Summarise(std::size_t ci) {
  assert(summaries_.size() == chunks_.size() * 2 * num_classes_);
  assert(unsorted_[ci] == 0);
  std::uint32_t* totals = mutable_class_totals(ci);
  std::uint32_t* max_at = mutable_max_at_value(ci);
  std::fill_n(totals, 2 * num_classes_, 0);
  for (const ValueClassCount& e : chunks_[ci].entries) {
    totals[e.cls] += e.count;
    max_at[e.cls] = std::max(max_at[e.cls], e.count);
  }
}

void NumericCounts::InsertChunk(std::size_t i, Chunk c) {
  const auto at = static_cast<std::ptrdiff_t>(i);
  last_.insert(last_.begin() + at, c.entries.back().value);
  unsorted_.insert(unsorted_.begin() + at, 0);
  chunks_.insert(chunks_.begin() + at, std::move(c));
  summaries_.insert(summaries_.begin() + at * 2 * static_cast<std::ptrdiff_t>(num_classes_),
                    2 * num_classes_, 0);
}

void NumericCounts::EraseChunk(std::size_t i) {
  const auto at = static_cast<std::ptrdiff_t>(i);
  const auto stride = 2 * static_cast<std::ptrdiff_t>(num_classes_);
  chunks_.erase(chunks_.begin() + at);
  last_.erase(last_.begin() + at);
  unsorted_.erase(unsorted_.begin() + at);
  summaries_.erase(summaries_.begin() + at * stride, summaries_.begin() + (at + 1) * stride);
}

void NumericCounts::Add(double value, ClassId cls) {
  if (chunks_.empty()) {
    Chunk c;
    c.entries.push_back({value, cls, 1});
    InsertChunk(0, std::move(c));
    Summarise(0);
    return;
  }
  const std::size_t ci = ChunkFor(value);
  SortChunk(ci);
  Chunk& c = chunks_[ci];
  auto it = std::lower_bound(c.entries.begin(), c.entries.end(), 0,
                             [&](const ValueClassCount& e, int) { return Less(e, value, cls); });
  std::uint32_t now = 1;
  if (it != c.entries.end() && it->value == value && it->cls == cls) {
    now = ++it->count;
  } else {
    const auto at = it - c.entries.begin();
    MakeRoom(c.entries, 1);
    c.entries.insert(c.entries.begin() + at, {value, cls, 1});
  }
  mutable_class_totals(ci)[cls] += 1;
  mutable_max_at_value(ci)[cls] = std::max(max_at_value(ci)[cls], now);
  last_[ci] = c.entries.back().value;
  SplitIfLarge(ci);
}

void NumericCounts::Remove(double value, ClassId cls) {
  assert(!chunks_.empty());
  const std::size_t ci = ChunkFor(value);
  SortChunk(ci);
  Chunk& c = chunks_[ci];
  auto it = std::lower_bound(c.entries.begin(), c.entries.end(), 0,
                             [&](const ValueClassCount& e, int) { return Less(e, value, cls); });
  assert(it != c.entries.end() && it->value == value && it->cls == cls);
  const std::uint32_t max = max_at_value(ci)[cls];
  const bool was_max = it->count == max;
  if (--it->count == 0) c.entries.erase(it);
  mutable_class_totals(ci)[cls] -= 1;
  if (c.entries.empty()) return EraseChunk(ci);
  last_[ci] = c.entries.back().value;
  // The class's largest count falls only if no other value of it still holds that many (with
  // near-unique values, another entry of count 1 is usually found at once).
  if (was_max) {
    std::uint32_t now = 0;
    for (const ValueClassCount& e : c.entries) {
      if (e.cls != cls) continue;
      now = std::max(now, e.count);
      if (now == max) break;
    }
    mutable_max_at_value(ci)[cls] = now;
  }
  // Keep chunks from thinning out: fold a small chunk into its right neighbour.
  if (c.entries.size() < kChunkTarget / 4 && ci + 1 < chunks_.size()) {
    SortChunk(ci + 1);
    const Chunk& next = chunks_[ci + 1];
    c.entries.insert(c.entries.end(), next.entries.begin(), next.entries.end());
    EraseChunk(ci + 1);
    last_[ci] = chunks_[ci].entries.back().value;
    Summarise(ci);
    SplitIfLarge(ci);
  }
}

void NumericCounts::AddSorted(std::span<const SortKey> xs) {
  if (xs.empty()) return;
  thread_local std::vector<ValueClassCount> run;  // a run of keys as entries
  if (chunks_.empty()) {
    CompressKeys(xs, run);
    return Assign(num_classes_, run);
  }
  std::size_t i = 0;
  std::size_t next = ChunkFor(xs[0].value);  // the chunk of the run that starts at i
  while (i < xs.size()) {
    // The run xs[i, j) belongs to chunk ci, as Add() would place each of its elements.
    std::size_t ci = next;
    std::size_t j = i;
    while (j < xs.size() && (ci + 1 == chunks_.size() || xs[j].value <= last_[ci])) ++j;
    assert(j > i);        // `next` was the run's own chunk, not one before it
    if (j < xs.size()) {  // a later chunk's: asked for now, while this run goes in
      next = ChunkFor(xs[j].value);
      PrefetchForAdd(next);
    }
    CompressKeys(xs.subspan(i, j - i), run);
    const Chunk& c = chunks_[ci];
    if (unsorted_[ci] + run.size() <= kMaxUnsorted &&
        c.entries.size() + run.size() <= 2 * kChunkTarget) {
      Append(ci, run);
    } else {
      SortChunk(ci);
      Merge(ci, run);
      // Halve while too large; each half is checked again.  Each split moves the next run's
      // chunk one place on.
      for (std::size_t end = ci + 1; ci < end;) {
        if (SplitIfLarge(ci)) {
          ++end;
          ++next;
        } else {
          ++ci;
        }
      }
    }
    i = j;
  }
}

void NumericCounts::PrefetchForAdd(std::size_t ci) const {
  const Chunk& c = chunks_[ci];
  __builtin_prefetch(class_totals(ci));
  if (unsorted_[ci] == kMaxUnsorted) return PrefetchChunk(c);  // to be sorted
  // Most runs are appended: the last entry's cache line and the one after it.
  __builtin_prefetch(&c.entries.back());
  __builtin_prefetch(c.entries.data() + c.entries.size());
}

void NumericCounts::Merge(std::size_t ci, std::span<const ValueClassCount> add) {
  Chunk& c = chunks_[ci];
  assert(unsorted_[ci] == 0);
  std::vector<ValueClassCount>& e = c.entries;
  // Where each added key goes among the old entries, and how many are new to the chunk.
  // Positions are in the old entries' indices, which the merge below reads them in.
  thread_local std::vector<std::pair<std::size_t, bool>> place;  // (position, counted already)
  place.clear();
  std::size_t fresh = 0;
  auto pos = e.begin();
  for (const ValueClassCount& a : add) {
    pos = std::lower_bound(pos, e.end(), 0,
                           [&](const ValueClassCount& x, int) { return Less(x, a.value, a.cls); });
    const bool counted = pos != e.end() && SameKey(*pos, a);
    place.emplace_back(static_cast<std::size_t>(pos - e.begin()), counted);
    if (!counted) ++fresh;
  }
  // Merge from the back, in place: the old entries after each new key move once, as blocks.
  std::size_t r = e.size();  // old entries [0, r) not yet placed
  MakeRoom(e, fresh);
  e.resize(e.size() + fresh);
  std::size_t w = e.size();  // entries [w, size) are final
  std::uint32_t* totals = mutable_class_totals(ci);
  std::uint32_t* max_at = mutable_max_at_value(ci);
  for (std::size_t k = add.size(); k-- > 0;) {
    const ValueClassCount& a = add[k];
    const auto [p, counted] = place[k];
    const std::size_t above = counted ? p + 1 : p;  // old entries [above, r) sort after it
    std::move_backward(e.begin() + static_cast<std::ptrdiff_t>(above),
                       e.begin() + static_cast<std::ptrdiff_t>(r),
                       e.begin() + static_cast<std::ptrdiff_t>(w));
    w -= r - above;
    r = p;
    ValueClassCount placed = counted ? e[p] : ValueClassCount{a.value, a.cls, 0};
    placed.count += a.count;
    e[--w] = placed;
    totals[a.cls] += a.count;
    max_at[a.cls] = std::max(max_at[a.cls], placed.count);
  }
  last_[ci] = e.back().value;
}

void NumericCounts::Append(std::size_t ci, std::span<const ValueClassCount> add) {
  Chunk& c = chunks_[ci];
  MakeRoom(c.entries, add.size());
  std::uint32_t* totals = mutable_class_totals(ci);
  std::uint32_t* max_at = mutable_max_at_value(ci);
  for (const ValueClassCount& a : add) {
    c.entries.push_back(a);
    totals[a.cls] += a.count;
    max_at[a.cls] += a.count;  // the sorted entries' largest count plus the tail's
  }
  unsorted_[ci] = static_cast<std::uint8_t>(unsorted_[ci] + add.size());
  last_[ci] = std::max(last_[ci], add.back().value);  // above it only in the last chunk
}

void NumericCounts::SortChunk(std::size_t ci) {
  if (unsorted_[ci] == 0) return;
  thread_local std::vector<ValueClassCount> tail;
  SortedTail(ci, tail);
  Chunk& c = chunks_[ci];
  c.entries.resize(c.entries.size() - unsorted_[ci]);
  unsorted_[ci] = 0;
  // The summaries become the sorted entries' own, exact ones, and Merge adds the tail to them.
  std::uint32_t* totals = mutable_class_totals(ci);
  std::uint32_t* max_at = mutable_max_at_value(ci);
  for (const ValueClassCount& a : tail) {
    totals[a.cls] -= a.count;
    max_at[a.cls] -= a.count;
  }
  Merge(ci, tail);
}

void NumericCounts::SortChunks() {
  for (std::size_t ci = 0; ci < chunks_.size(); ++ci) SortChunk(ci);
}

void NumericCounts::AppendSorted(std::size_t ci, std::vector<ValueClassCount>& out) const {
  const std::vector<ValueClassCount>& e = chunks_[ci].entries;
  if (unsorted_[ci] == 0) {
    out.insert(out.end(), e.begin(), e.end());
    return;
  }
  thread_local std::vector<ValueClassCount> tail, merged;
  SortedTail(ci, tail);
  MergeEntries(std::span(e).first(e.size() - unsorted_[ci]), tail, merged);
  out.insert(out.end(), merged.begin(), merged.end());
}

bool NumericCounts::SplitIfLarge(std::size_t i) {
  assert(unsorted_[i] == 0);
  if (chunks_[i].entries.size() <= 2 * kChunkTarget) return false;
  std::vector<ValueClassCount> entries = std::move(chunks_[i].entries);
  std::size_t mid = entries.size() / 2;
  while (mid < entries.size() && entries[mid].value == entries[mid - 1].value) ++mid;
  if (mid == entries.size()) {  // one value fills the back half; split before it instead
    mid = entries.size() / 2;
    while (mid > 0 && entries[mid].value == entries[mid - 1].value) --mid;
    if (mid == 0) {
      chunks_[i].entries = std::move(entries);
      return false;
    }
  }
  // Both halves are copied out, so that neither keeps the whole chunk's capacity.
  Chunk hi;
  hi.entries.assign(entries.begin() + static_cast<std::ptrdiff_t>(mid), entries.end());
  chunks_[i].entries.assign(entries.begin(), entries.begin() + static_cast<std::ptrdiff_t>(mid));
  InsertChunk(i + 1, std::move(hi));
  last_[i] = chunks_[i].entries.back().value;
  Summarise(i);
  Summarise(i + 1);
  return true;
}

std::uint64_t NumericCounts::CountInRange(double lo, double hi) const {
  std::uint64_t n = 0;
  if (chunks_.empty()) return 0;
  // Every chunk after the first one reached starts above lo; a chunk that also ends below hi
  // is counted by its totals, the others entry by entry.
  // (An unsorted tail may hold the start chunk's smallest value.)
  const std::size_t start = ChunkFor(lo);
  for (std::size_t ci = start; ci < chunks_.size(); ++ci) {
    const Chunk& c = chunks_[ci];
    const bool from_lo = ci > start || (unsorted_[ci] == 0 && c.entries.front().value >= lo);
    if (from_lo && last_[ci] < hi) {
      for (std::size_t k = 0; k < num_classes_; ++k) n += class_totals(ci)[k];
      continue;
    }
    for (const ValueClassCount& e : c.entries) {
      if (e.value >= lo && e.value < hi) n += e.count;
    }
    if (last_[ci] >= hi) break;  // the later chunks' values are all above it
  }
  return n;
}

std::size_t NumericCounts::num_entries() const {
  std::size_t n = 0;
  for (const Chunk& c : chunks_) n += c.entries.size();
  return n;
}

std::size_t NumericCounts::bytes() const {
  std::size_t b = chunks_.capacity() * sizeof(Chunk) + last_.capacity() * sizeof(double) +
                  unsorted_.capacity() + summaries_.capacity() * sizeof(std::uint32_t);
  for (const Chunk& c : chunks_) b += c.entries.capacity() * sizeof(ValueClassCount);
  return b;
}

void NumericCounts::AddClass() {
  // Per chunk, [totals..., max...] -> [totals..., 0, max..., 0].
  const std::size_t k = num_classes_;
  std::vector<std::uint32_t> wider(chunks_.size() * 2 * (k + 1), 0);
  for (std::size_t ci = 0; ci < chunks_.size(); ++ci) {
    std::copy_n(class_totals(ci), k, wider.begin() + static_cast<std::ptrdiff_t>(ci * 2 * (k + 1)));
    std::copy_n(max_at_value(ci), k,
                wider.begin() + static_cast<std::ptrdiff_t>(ci * 2 * (k + 1) + k + 1));
  }
  summaries_ = std::move(wider);
  ++num_classes_;
}

std::vector<ValueClassCount> NumericCounts::Entries() const {
  std::vector<ValueClassCount> out;
  AppendEntries(out);
  return out;
}

void NumericCounts::AppendEntries(std::vector<ValueClassCount>& out) const {
  out.reserve(out.size() + num_entries());
  for (std::size_t ci = 0; ci < chunks_.size(); ++ci) AppendSorted(ci, out);
}

void SymbolicCounts::Add(std::uint32_t symbol, ClassId cls, std::int64_t n) {
  const std::size_t need = (static_cast<std::size_t>(symbol) + 1) * num_classes_;
  if (counts_.size() < need) counts_.resize(need, 0);
  counts_[symbol * num_classes_ + cls] =
      static_cast<std::uint32_t>(counts_[symbol * num_classes_ + cls] + n);
}

void SymbolicCounts::MergeFrom(const SymbolicCounts& o) {
  if (counts_.size() < o.counts_.size()) counts_.resize(o.counts_.size(), 0);
  for (std::size_t i = 0; i < o.counts_.size(); ++i) counts_[i] += o.counts_[i];
}

const std::uint32_t* SymbolicCounts::Count(std::uint32_t symbol) const {
  const std::size_t at = static_cast<std::size_t>(symbol) * num_classes_;
  return at + num_classes_ <= counts_.size() ? counts_.data() + at : nullptr;
}

void SymbolicCounts::AddClass() {
  std::vector<std::uint32_t> wider(num_symbols() * (num_classes_ + 1), 0);
  for (std::size_t s = 0; s < num_symbols(); ++s) {
    std::copy_n(counts_.begin() + static_cast<std::ptrdiff_t>(s * num_classes_), num_classes_,
                wider.begin() + static_cast<std::ptrdiff_t>(s * (num_classes_ + 1)));
  }
  counts_ = std::move(wider);
  ++num_classes_;
}

}  // namespace oldex::iti::internal
