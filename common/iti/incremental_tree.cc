#include "common/iti/incremental_tree.h"

#include <algorithm>
#include <cassert>
#include <limits>
#include <numeric>
#include <utility>

namespace oldex::iti::internal {

// ---------------------------------------------------------------------------------------------
// InstanceStore

InstanceId InstanceStore::Add(std::span<const double> slot_values, ClassId label) {
  InstanceId id;
  if (!free_.empty()) {
    id = free_.back();
    free_.pop_back();
  } else {
    id = static_cast<InstanceId>(live_.size());
    live_.push_back(0);
    labels_.push_back(0);
    for (std::size_t s = 0; s < columns_.size(); ++s) {
      if (column_live_[s]) columns_[s].push_back(kMissing);
    }
  }
  live_[id] = 1;
  labels_[id] = label;
  for (std::size_t s = 0; s < columns_.size(); ++s) {
    if (column_live_[s]) columns_[s][id] = slot_values[s];
  }
  ++size_;
  return id;
}

void InstanceStore::Remove(InstanceId id) {
  live_[id] = 0;
  free_.push_back(id);
  --size_;
}

void InstanceStore::AddSlot() {
  columns_.emplace_back(live_.size(), kMissing);
  column_live_.push_back(1);
}

void InstanceStore::DropSlot(std::uint32_t slot) {
  std::vector<double>().swap(columns_[slot]);
  column_live_[slot] = 0;
}

std::size_t InstanceStore::bytes() const {
  std::size_t b = labels_.capacity() * sizeof(ClassId) + live_.capacity() +
                  free_.capacity() * sizeof(InstanceId);
  for (const auto& c : columns_) b += c.capacity() * sizeof(double);
  return b;
}

// ---------------------------------------------------------------------------------------------
// IncrementalTree: set-up and schema changes

namespace {

// What restructuring one node costs beyond the entries it touches (allocating its statistics),
// in entries per slot.
constexpr std::int64_t kNodeOverhead = 32;

// Shape returns the number of levels below n (0 for a leaf) and adds its leaves to `leaves`.
int Shape(const Node& n, std::size_t& leaves) {
  if (n.leaf) {
    ++leaves;
    return 0;
  }
  const int left = Shape(*n.left, leaves);
  return 1 + std::max(left, Shape(*n.right, leaves));
}

std::int64_t Total(const std::vector<std::uint32_t>& counts) {
  return std::accumulate(counts.begin(), counts.end(), std::int64_t{0});
}

std::unique_ptr<Node> EmptyLeaf(std::size_t num_classes) {
  auto n = std::make_unique<Node>();
  n->counts.assign(num_classes, 0);
  n->stale = false;
  return n;
}

std::unique_ptr<Node> CloneNode(const Node& n) {
  auto c = std::make_unique<Node>();
  c->counts = n.counts;
  c->stale = n.stale;
  c->leaf = n.leaf;
  c->instances = n.instances;
  c->sorted = n.sorted;
  c->pending = n.pending;
  c->test = n.test;
  c->numeric = n.numeric;
  c->symbolic = n.symbolic;
  if (!n.leaf) {
    c->left = CloneNode(*n.left);
    c->right = CloneNode(*n.right);
  }
  return c;
}

template <typename F>
void ForEachNode(Node& n, const F& f) {
  f(n);
  if (!n.leaf) {
    ForEachNode(*n.left, f);
    ForEachNode(*n.right, f);
  }
}

std::vector<std::uint32_t> SymbolOrder(const Attribute& a) {
  std::vector<std::uint32_t> order(a.symbols.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t x, std::uint32_t y) { return a.symbols[x] < a.symbols[y]; });
  return order;
}

}  // namespace

IncrementalTree::IncrementalTree(std::size_t num_classes, Metric metric, Restructure restructure,
                                 std::uint32_t max_depth)
    : num_classes_(num_classes),
      restructure_(restructure),
      max_depth_(std::min(max_depth, static_cast<std::uint32_t>(kMaxTreeDepth))),
      min_statistics_(restructure == Restructure::kTranspose ? 0 : kMinStatistics),
      root_(EmptyLeaf(num_classes)) {
  search_.metric = metric;
}

IncrementalTree::IncrementalTree(const IncrementalTree& other)
    : num_classes_(other.num_classes_),
      search_(other.search_),
      restructure_(other.restructure_),
      max_depth_(other.max_depth_),
      min_statistics_(other.min_statistics_),
      slots_(other.slots_),
      store_(other.store_),
      root_(CloneNode(*other.root_)) {}

std::uint32_t IncrementalTree::AddSlot(const Attribute& attribute) {
  slots_.push_back({attribute, true, SymbolOrder(attribute)});
  store_.AddSlot();
  // Every stored instance has the new attribute missing: no counts change, no test changes.
  ForEachNode(*root_, [&](Node& n) {
    if (n.leaf) {
      if (!n.sorted.empty()) n.sorted.emplace_back();  // no instance has a value for it
      return;
    }
    if (!HasStatistics(n)) return;
    n.numeric.emplace_back(num_classes_);
    n.symbolic.emplace_back(num_classes_);
  });
  return static_cast<std::uint32_t>(slots_.size() - 1);
}

namespace {

// MarkTestingSlot marks stale every node testing `slot` and all of their ancestors.
bool MarkTestingSlot(Node& n, std::uint32_t slot) {
  if (n.leaf) return false;
  bool below = MarkTestingSlot(*n.left, slot);
  below = MarkTestingSlot(*n.right, slot) || below;
  if (below || n.test.attribute == slot) {
    n.stale = true;
    return true;
  }
  return false;
}

}  // namespace

void IncrementalTree::DeactivateSlot(std::uint32_t slot) {
  slots_[slot].active = false;
  ForEachNode(*root_, [&](Node& n) {
    if (n.leaf) {
      if (!n.sorted.empty()) std::vector<InstanceId>().swap(n.sorted[slot]);
      return;
    }
    if (!HasStatistics(n)) return;
    n.numeric[slot] = NumericCounts(num_classes_);
    n.symbolic[slot] = SymbolicCounts(num_classes_);
  });
  MarkTestingSlot(*root_, slot);
  // Tests on the slot must go before anything routes an instance through them again.
  EnsureBest();
  store_.DropSlot(slot);
}

void IncrementalTree::AddClass() {
  ++num_classes_;
  ForEachNode(*root_, [&](Node& n) {
    n.counts.push_back(0);
    for (auto& c : n.numeric) c.AddClass();
    for (auto& c : n.symbolic) c.AddClass();
  });
}

void IncrementalTree::AddSymbol(std::uint32_t slot, std::string symbol) {
  slots_[slot].attribute.symbols.push_back(std::move(symbol));
  slots_[slot].symbol_order = SymbolOrder(slots_[slot].attribute);
}

// ---------------------------------------------------------------------------------------------
// Adding and removing instances

InstanceId IncrementalTree::Insert(std::span<const double> slot_values, ClassId label) {
  InstanceId id = store_.Add(slot_values, label);
  RouteAdd(*root_, std::span(&id, 1));
  return id;
}

std::vector<InstanceId> IncrementalTree::InsertBatch(
    std::span<const std::vector<double>> slot_values, std::span<const ClassId> labels) {
  assert(slot_values.size() == labels.size());
  std::vector<InstanceId> ids;
  ids.reserve(labels.size());
  for (std::size_t i = 0; i < labels.size(); ++i)
    ids.push_back(store_.Add(slot_values[i], labels[i]));
  std::vector<InstanceId> routed = ids;  // RouteAdd reorders its ids
  RouteAdd(*root_, routed);
  return ids;
}

void IncrementalTree::Erase(InstanceId id) {
  RouteRemove(*root_, id);
  store_.Remove(id);
}

void IncrementalTree::RouteAdd(Node& n, std::span<InstanceId> ids) { RouteSorted(n, ids, {}); }

const std::vector<std::uint8_t>& IncrementalTree::Sides(const Test& t,
                                                        std::span<const InstanceId> ids) const {
  thread_local std::vector<std::uint8_t> goes_left;
  if (goes_left.size() < store_.capacity()) goes_left.resize(store_.capacity());
  for (InstanceId id : ids) goes_left[id] = Holds(t, id);
  return goes_left;
}

void IncrementalTree::AddToCounts(Node& n, std::span<const InstanceId> ids,
                                  std::span<const std::span<SortKey>> keys) {
  for (std::uint32_t s = 0; s < slots_.size(); ++s) {
    if (!slots_[s].active) continue;
    if (slots_[s].attribute.kind == AttributeKind::kNumeric) {
      n.numeric[s].AddSorted(keys[s]);
      continue;
    }
    for (InstanceId id : ids) {
      const double v = store_.Value(s, id);
      if (!IsMissing(v)) n.symbolic[s].Add(static_cast<std::uint32_t>(v), store_.Label(id));
    }
  }
}

void IncrementalTree::RouteSorted(Node& n, std::span<InstanceId> ids,
                                  std::span<const std::span<SortKey>> keys) {
  if (ids.empty()) return;
  for (InstanceId id : ids) ++n.counts[store_.Label(id)];
  n.stale = true;
  if (n.leaf) {
    n.instances.insert(n.instances.end(), ids.begin(), ids.end());
    if (!n.sorted.empty()) n.pending.insert(n.pending.end(), ids.begin(), ids.end());
    return;
  }
  // The first node on the way that keeps value counts sorts the keys, once for all below it.
  SlotKeys made;
  std::vector<std::span<SortKey>> made_views;
  if (HasStatistics(n)) {
    if (keys.empty()) {
      made = SortedBySlot(ids);
      made_views.assign(made.begin(), made.end());
      keys = made_views;
    }
    AddToCounts(n, ids, keys);
  }
  const std::vector<std::uint8_t>& goes_left = Sides(n.test, ids);
  const auto split = std::stable_partition(ids.begin(), ids.end(),
                                           [&](InstanceId id) { return goes_left[id] != 0; });
  const auto left = static_cast<std::size_t>(split - ids.begin());
  auto counted = [](const Node& c) { return !c.leaf && HasStatistics(c); };
  if (keys.empty() || (!counted(*n.left) && !counted(*n.right))) {
    RouteSorted(*n.left, ids.subspan(0, left), {});
    RouteSorted(*n.right, ids.subspan(left), {});
    return;
  }
  // Each slot's keys are partitioned in place by their instance's side, so both sides stay
  // sorted and are not sorted again below.
  std::vector<std::span<SortKey>> left_keys(keys.size()), right_keys(keys.size());
  for (std::size_t s = 0; s < keys.size(); ++s) {
    const auto l = static_cast<std::size_t>(
        std::stable_partition(keys[s].begin(), keys[s].end(),
                              [&](const SortKey& k) { return goes_left[k.id] != 0; }) -
        keys[s].begin());
    left_keys[s] = keys[s].first(l);
    right_keys[s] = keys[s].subspan(l);
  }
  RouteSorted(*n.left, ids.subspan(0, left), left_keys);
  RouteSorted(*n.right, ids.subspan(left), right_keys);
}

void IncrementalTree::Uncount(Node& n, InstanceId id) {
  const ClassId cls = store_.Label(id);
  n.counts[cls] -= 1;
  n.stale = true;
  if (n.leaf || !HasStatistics(n)) return;
  for (std::uint32_t s = 0; s < slots_.size(); ++s) {
    if (!slots_[s].active) continue;
    const double v = store_.Value(s, id);
    if (IsMissing(v)) continue;
    if (slots_[s].attribute.kind == AttributeKind::kNumeric) {
      n.numeric[s].Remove(v, cls);
    } else {
      n.symbolic[s].Add(static_cast<std::uint32_t>(v), cls, -1);
    }
  }
}

void IncrementalTree::RouteRemove(Node& root, InstanceId id) {
  Node* n = &root;
  for (Uncount(*n, id); !n->leaf; Uncount(*n, id)) {
    n = Holds(n->test, id) ? n->left.get() : n->right.get();
  }
  auto it = std::find(n->instances.begin(), n->instances.end(), id);
  assert(it != n->instances.end());
  *it = n->instances.back();
  n->instances.pop_back();
  ForgetSorted(*n, id);
}

void IncrementalTree::RouteRemoveBatch(Node& n, std::span<const InstanceId> ids) {
  if (ids.empty()) return;
  for (InstanceId id : ids) Uncount(n, id);
  if (!n.leaf) {
    std::vector<InstanceId> left, right;
    for (InstanceId id : ids) (Holds(n.test, id) ? left : right).push_back(id);
    RouteRemoveBatch(*n.left, left);
    RouteRemoveBatch(*n.right, right);
    return;
  }
  thread_local std::vector<std::uint8_t> gone;
  if (gone.size() < store_.capacity()) gone.resize(store_.capacity());
  for (InstanceId id : ids) gone[id] = 1;
  auto drop = [&](std::vector<InstanceId>& v) {
    std::erase_if(v, [&](InstanceId id) { return gone[id] != 0; });
  };
  drop(n.instances);
  drop(n.pending);
  for (std::vector<InstanceId>& sorted : n.sorted) drop(sorted);
  for (InstanceId id : ids) gone[id] = 0;
}

// ---------------------------------------------------------------------------------------------
// Statistics and the best test

std::vector<AttributeView> IncrementalTree::Views(Node& statistics) {
  std::vector<AttributeView> views;
  for (std::uint32_t s = 0; s < slots_.size(); ++s) {
    if (!slots_[s].active) continue;
    views.push_back({s, &slots_[s].attribute.name, slots_[s].attribute.kind, &statistics.numeric[s],
                     &statistics.symbolic[s], &slots_[s].symbol_order});
  }
  return views;
}

std::optional<Test> IncrementalTree::Best(const Node& n, Node& statistics) {
  ++counts_.test_evaluations;
  counts_.searched_instances += static_cast<std::uint64_t>(Total(n.counts));
  const std::vector<AttributeView> views = Views(statistics);
  return BestTest(n.counts, views, search_, n.leaf ? nullptr : &n.test);
}

namespace {

// Compress sets `out` to the (value, class, count) entries of `size` instances in (value,
// class) order, the i-th being key(i) = {value, class}.
template <typename Key>
void Compress(std::size_t size, Key key, std::vector<ValueClassCount>& out) {
  out.clear();
  out.reserve(size);
  for (std::size_t i = 0; i < size; ++i) {
    const auto [v, c] = key(i);
    if (!out.empty() && out.back().value == v && out.back().cls == c) {
      ++out.back().count;
    } else {
      out.push_back({v, c, 1});
    }
  }
}

// CompressSorted is Compress() of ids sorted by (value, class) for one slot.
void CompressSorted(const InstanceStore& store, std::uint32_t slot,
                    std::span<const InstanceId> sorted, std::vector<ValueClassCount>& out) {
  Compress(
      sorted.size(),
      [&](std::size_t i) {
        return std::pair(store.Value(slot, sorted[i]), store.Label(sorted[i]));
      },
      out);
}

// AddSymbols adds the symbols of `ids` for a symbolic slot to `out`.
void AddSymbols(const InstanceStore& store, std::span<const InstanceId> ids, std::uint32_t slot,
                SymbolicCounts& out) {
  for (InstanceId id : ids) {
    const double v = store.Value(slot, id);
    if (!IsMissing(v)) out.Add(static_cast<std::uint32_t>(v), store.Label(id));
  }
}

}  // namespace

SlotKeys IncrementalTree::SortedBySlot(std::span<const InstanceId> ids) const {
  SlotKeys sorted(slots_.size());
  for (std::uint32_t s = 0; s < slots_.size(); ++s) {
    if (!slots_[s].active || slots_[s].attribute.kind != AttributeKind::kNumeric) continue;
    std::vector<SortKey>& keys = sorted[s];
    keys.reserve(ids.size());
    for (InstanceId id : ids) {
      const double v = store_.Value(s, id);
      if (!IsMissing(v)) keys.push_back({v, store_.Label(id), id});
    }
    SortKeys(keys);
  }
  return sorted;
}

SlotKeys IncrementalTree::MergeSorted(
    std::span<const std::vector<std::vector<InstanceId>>* const> runs,
    std::span<const InstanceId> loose) const {
  SlotKeys sorted(slots_.size());
  thread_local std::vector<SortKey> scratch;
  thread_local std::vector<std::size_t> ends;
  for (std::uint32_t s = 0; s < slots_.size(); ++s) {
    if (!slots_[s].active || slots_[s].attribute.kind != AttributeKind::kNumeric) continue;
    std::vector<SortKey>& keys = sorted[s];
    std::size_t total = 0;
    for (const std::vector<std::vector<InstanceId>>* run : runs) {
      if (s < run->size()) total += (*run)[s].size();
    }
    keys.reserve(total + loose.size());
    ends.clear();
    for (const std::vector<std::vector<InstanceId>>* run : runs) {
      if (s >= run->size()) continue;
      for (InstanceId id : (*run)[s]) keys.push_back({store_.Value(s, id), store_.Label(id), id});
      ends.push_back(keys.size());
    }
    if (!loose.empty()) {  // one more run, sorted where it lies
      const std::size_t from = keys.size();
      for (InstanceId id : loose) {
        const double v = store_.Value(s, id);
        if (!IsMissing(v)) keys.push_back({v, store_.Label(id), id});
      }
      SortKeys(std::span(keys).subspan(from));
      ends.push_back(keys.size());
    }
    MergeRuns(keys, ends, scratch);
  }
  return sorted;
}

std::vector<std::vector<InstanceId>> IncrementalTree::IdsOf(const SlotKeys& keys) {
  std::vector<std::vector<InstanceId>> ids(keys.size());
  for (std::size_t s = 0; s < keys.size(); ++s) {
    ids[s].reserve(keys[s].size());
    for (const SortKey& k : keys[s]) ids[s].push_back(k.id);
  }
  return ids;
}

void IncrementalTree::StatsFromSorted(std::span<const InstanceId> ids, const SlotKeys& sorted,
                                      Node& out) const {
  out.numeric.resize(slots_.size());
  out.symbolic.resize(slots_.size());
  thread_local std::vector<ValueClassCount> entries;
  for (std::uint32_t s = 0; s < slots_.size(); ++s) {
    out.symbolic[s].Reset(num_classes_);
    entries.clear();
    if (slots_[s].active && slots_[s].attribute.kind == AttributeKind::kNumeric) {
      NumericCounts::CompressKeys(sorted[s], entries);
    } else if (slots_[s].active) {
      AddSymbols(store_, ids, s, out.symbolic[s]);
    }
    out.numeric[s].Assign(num_classes_, entries);
  }
}

namespace {

bool KeyLess(const InstanceStore& store, std::uint32_t slot, InstanceId a, InstanceId b) {
  const double va = store.Value(slot, a), vb = store.Value(slot, b);
  return va < vb || (va == vb && store.Label(a) < store.Label(b));
}

}  // namespace

SlotKeys IncrementalTree::LeafKeys(const Node& leaf) const {
  if (leaf.sorted.empty()) return SortedBySlot(leaf.instances);
  // Sort the few new instances and merge them in: O(m) per attribute, not O(m log m).
  const std::vector<std::vector<InstanceId>>* runs[] = {&leaf.sorted};
  return MergeSorted(runs, leaf.pending);
}

void IncrementalTree::EnsureSorted(Node& n) const {
  if (!n.sorted.empty() && n.pending.empty()) return;
  n.sorted = IdsOf(LeafKeys(n));
  n.pending.clear();
}

void IncrementalTree::ForgetSorted(Node& leaf, InstanceId id) const {
  if (leaf.sorted.empty()) return;
  auto p = std::find(leaf.pending.begin(), leaf.pending.end(), id);
  if (p != leaf.pending.end()) {
    *p = leaf.pending.back();
    leaf.pending.pop_back();
    return;
  }
  for (std::uint32_t s = 0; s < leaf.sorted.size(); ++s) {
    std::vector<InstanceId>& v = leaf.sorted[s];
    if (v.empty() || IsMissing(store_.Value(s, id))) continue;
    auto it = std::lower_bound(v.begin(), v.end(), id, [&](InstanceId a, InstanceId b) {
      return KeyLess(store_, s, a, b);
    });
    while (it != v.end() && *it != id) ++it;  // past equal keys to the instance itself
    assert(it != v.end());
    v.erase(it);
  }
}

// ---------------------------------------------------------------------------------------------
// Top-down building

void IncrementalTree::Rebuild() {
  std::vector<InstanceId> ids;
  ids.reserve(store_.size());
  for (InstanceId id = 0; id < store_.capacity(); ++id) {
    if (store_.Contains(id)) ids.push_back(id);
  }
  // Sort once per numeric attribute here; below, children inherit sorted keys by stable
  // partition, so the build costs O(n · attributes · depth) after this sort.
  SlotKeys sorted = SortedBySlot(ids);
  BuildSorted(*root_, 0, std::move(ids), std::move(sorted), PureLeaves::kDropLists);
}

void IncrementalTree::DropStatistics(Node& n) {
  std::vector<NumericCounts>().swap(n.numeric);
  std::vector<SymbolicCounts>().swap(n.symbolic);
}

void IncrementalTree::MakeLeaf(Node& n, std::vector<InstanceId> ids, const SlotKeys& sorted) {
  n.leaf = true;
  n.stale = false;
  n.instances = std::move(ids);
  n.sorted = IdsOf(sorted);
  n.pending.clear();
  n.left.reset();
  n.right.reset();
  DropStatistics(n);
}

void IncrementalTree::BuildSorted(Node& n, std::uint32_t depth, std::vector<InstanceId> ids,
                                  SlotKeys sorted, PureLeaves pure, std::uint32_t holder) {
  n.counts.assign(num_classes_, 0);
  for (InstanceId id : ids) ++n.counts[store_.Label(id)];
  if (IsPure(n.counts)) {
    if (pure == PureLeaves::kDropLists || Total(n.counts) < min_statistics_) {
      SlotKeys().swap(sorted);
    }
    return MakeLeaf(n, std::move(ids), sorted);
  }
  if (depth >= max_depth_) return MakeLeaf(n, std::move(ids), sorted);
  // Below kMinStatistics a subtree is built for less than finding its old node costs.
  if (holder != kNoOld && Total(n.counts) >= kMinStatistics) {
    holder = OldHolding(holder, ids);
    if (Reuse(n, depth, holder)) return;
    const OldNode& h = (*old_)[holder];
    if (h.first_leaf == h.last_leaf) holder = kNoOld;  // a leaf: no old node below holds more
  } else {
    holder = kNoOld;
  }
  // A node that keeps no statistics searches on a scratch set of them, reused node after node.
  thread_local Node scratch;
  const bool keep = Total(n.counts) >= min_statistics_;
  Node& statistics = keep ? n : scratch;
  StatsFromSorted(ids, sorted, statistics);
  const std::optional<Test> best = Best(n, statistics);
  if (!best) return MakeLeaf(n, std::move(ids), sorted);
  if (!keep) DropStatistics(n);
  Grow(n, depth, *best, std::move(ids), std::move(sorted), pure, holder);
}

void IncrementalTree::Grow(Node& n, std::uint32_t depth, const Test& t, std::vector<InstanceId> ids,
                           SlotKeys sorted, PureLeaves pure, std::uint32_t holder) {
  n.leaf = false;
  n.stale = false;
  n.test = t;
  std::vector<InstanceId>().swap(n.instances);
  std::vector<std::vector<InstanceId>>().swap(n.sorted);
  n.pending.clear();

  // Each side gets at most as many of a slot's sorted ids as it gets instances: reserving that
  // once saves the vectors' regrowth (a good part of this build's allocations).
  const std::vector<std::uint8_t>& goes_left = Sides(t, ids);
  std::vector<InstanceId> left_ids, right_ids;
  for (InstanceId id : ids) (goes_left[id] ? left_ids : right_ids).push_back(id);
  std::vector<InstanceId>().swap(ids);
  SlotKeys left_sorted(slots_.size()), right_sorted(slots_.size());
  for (std::uint32_t s = 0; s < sorted.size(); ++s) {
    if (sorted[s].empty()) continue;
    left_sorted[s].reserve(std::min(left_ids.size(), sorted[s].size()));
    right_sorted[s].reserve(std::min(right_ids.size(), sorted[s].size()));
    for (const SortKey& k : sorted[s])
      (goes_left[k.id] ? left_sorted[s] : right_sorted[s]).push_back(k);
    std::vector<SortKey>().swap(sorted[s]);
  }
  SlotKeys().swap(sorted);

  n.left = std::make_unique<Node>();
  n.right = std::make_unique<Node>();
  BuildSorted(*n.left, depth + 1, std::move(left_ids), std::move(left_sorted), pure, holder);
  BuildSorted(*n.right, depth + 1, std::move(right_ids), std::move(right_sorted), pure, holder);
}

std::uint32_t IncrementalTree::NumberOld(Node& n, std::uint32_t depth, std::vector<OldNode>& out,
                                         std::uint32_t& next_leaf) const {
  const std::size_t at = out.size();
  out.push_back({&n, next_leaf, next_leaf, 0, depth, 0});
  if (n.leaf) {
    std::vector<std::uint32_t>& leaf_of = OldLeafNumbers();
    for (InstanceId id : n.instances) leaf_of[id] = next_leaf;
    ++next_leaf;
    return 0;
  }
  const std::uint32_t left = NumberOld(*n.left, depth + 1, out, next_leaf);
  out[at].right = static_cast<std::uint32_t>(out.size());
  const std::uint32_t right = NumberOld(*n.right, depth + 1, out, next_leaf);
  out[at].last_leaf = next_leaf - 1;
  out[at].height = 1 + std::max(left, right);
  return out[at].height;
}

std::vector<std::uint32_t>& IncrementalTree::OldLeafNumbers() const {
  thread_local std::vector<std::uint32_t> leaf_of;
  if (leaf_of.size() < store_.capacity()) leaf_of.resize(store_.capacity());
  return leaf_of;
}

std::uint32_t IncrementalTree::OldHolding(std::uint32_t from,
                                          std::span<const InstanceId> ids) const {
  const std::vector<std::uint32_t>& leaf_of = OldLeafNumbers();
  std::uint32_t lo = kNoOld, hi = 0;
  for (InstanceId id : ids) {
    lo = std::min(lo, leaf_of[id]);
    hi = std::max(hi, leaf_of[id]);
  }
  const std::vector<OldNode>& old = *old_;
  std::uint32_t at = from;
  while (old[at].first_leaf < old[at].last_leaf) {
    const OldNode& left = old[at + 1];
    const OldNode& right = old[old[at].right];
    if (hi <= left.last_leaf) {
      at = at + 1;
    } else if (lo >= right.first_leaf) {
      at = old[at].right;
    } else {
      break;
    }
  }
  return at;
}

bool IncrementalTree::Reuse(Node& n, std::uint32_t depth, std::uint32_t holder) {
  const OldNode& o = (*old_)[holder];
  // No leaf of the old part was at the limit, so the limit shaped none of it; at n's depth its
  // leaves are at the limit at most, so it cuts none of it.
  if (o.first_leaf == o.last_leaf || o.depth + o.height >= max_depth_ ||
      depth + o.height > max_depth_ || o.node->counts != n.counts) {
    return false;
  }
  // Not the node being rebuilt (entry 0): a new node is on one side of its test, so it has
  // fewer instances.
  assert(holder != 0);
  ++counts_.reused_subtrees;
  counts_.reused_instances += static_cast<std::uint64_t>(Total(n.counts));
  n = std::move(*o.node);  // its instances are n's: no later node of the build reads it
  EnsureBest(n, depth);
  return true;
}

namespace {

void CollectLeaves(Node& n, std::vector<Node*>& out) {
  if (n.leaf) return out.push_back(&n);
  CollectLeaves(*n.left, out);
  CollectLeaves(*n.right, out);
}

// CeilLog2 is the number of pairwise merge passes over `runs` runs.
std::int64_t CeilLog2(std::size_t runs) {
  std::int64_t passes = 0;
  while ((std::size_t{1} << passes) < runs) ++passes;
  return passes;
}

}  // namespace

void IncrementalTree::TakeInstances(Node& n, std::vector<InstanceId>& ids, SlotKeys& sorted) {
  std::vector<Node*> leaves;
  CollectLeaves(n, leaves);
  Spend(Total(n.counts) * ActiveSlots() * (1 + CeilLog2(leaves.size())));
  // The leaves' sorted lists are merged; the instances of leaves without lists (pure ones) and
  // those pending are sorted together once and merged in as one more run.
  std::vector<const std::vector<std::vector<InstanceId>>*> runs;
  std::vector<InstanceId> loose;
  std::size_t total = 0;
  for (const Node* leaf : leaves) {
    const std::vector<InstanceId>& unsorted =
        leaf->sorted.empty() ? leaf->instances : leaf->pending;
    if (!leaf->sorted.empty()) runs.push_back(&leaf->sorted);
    loose.insert(loose.end(), unsorted.begin(), unsorted.end());
    total += leaf->instances.size();
  }
  sorted = MergeSorted(runs, loose);
  ids.clear();
  ids.reserve(total);
  n.counts.assign(num_classes_, 0);
  for (const Node* leaf : leaves) {
    ids.insert(ids.end(), leaf->instances.begin(), leaf->instances.end());
    for (std::size_t c = 0; c < num_classes_; ++c) n.counts[c] += leaf->counts[c];
  }
}

void IncrementalTree::Collapse(Node& n) {
  if (n.leaf) return;
  std::vector<InstanceId> ids;
  SlotKeys sorted;
  TakeInstances(n, ids, sorted);
  MakeLeaf(n, std::move(ids), sorted);
}

// ---------------------------------------------------------------------------------------------
// Restructuring

void IncrementalTree::EnsureBest() { EnsureBest(*root_, 0); }

void IncrementalTree::EnsureBest(Node& n, std::uint32_t depth) {
  if (!n.stale || abandon_) return;
  if (depth >= max_depth_) {  // a leaf, however impure (a transposition may have split it)
    Collapse(n);
    n.stale = false;
    return;
  }
  if (n.leaf) {
    if (IsPure(n.counts)) {
      n.stale = false;
    } else {
      ++counts_.leaf_splits;
      Spend(RebuildCost(n));
      // An impure leaf grows a subtree as a batch build would, from its own sorted lists.
      SlotKeys sorted = LeafKeys(n);
      std::vector<InstanceId> ids = std::move(n.instances);
      BuildSorted(n, depth, std::move(ids), std::move(sorted));
    }
    return;
  }
  if (!HasStatistics(n)) {  // a small subtree without statistics is built anew
    ++counts_.small_rebuilds;
    std::vector<InstanceId> ids;
    SlotKeys sorted;
    TakeInstances(n, ids, sorted);
    return BuildSorted(n, depth, std::move(ids), std::move(sorted));
  }
  Spend(Total(n.counts) * ActiveSlots());  // the search scans about this many entries
  const std::optional<Test> best = Best(n, n);
  if (!best) {  // pure, or no test with merit > 0: the subtree collapses to a leaf
    ++counts_.collapses;
    return Collapse(n);
  }
  if (!best->SameSplit(n.test) && !ShiftCut(n, *best) && !SwapTest(n, *best)) {
    return ChangeTest(n, depth, *best);
  }
  n.test = *best;
  n.stale = false;
  EnsureBest(*n.left, depth + 1);
  EnsureBest(*n.right, depth + 1);
}

// Installing a new test by transposition restructures the subtree below it twice over: the
// pull-up, and then the revision of the children it leaves stale, level after level.  On
// clean data that keeps most of the subtree and is cheap; on noisy data a new test near the
// top restructures nearly everything (on the AGRAWAL benchmark stream, ~4x one rebuild;
// docs/iti.md#restructuring-cost).  So kAdaptive tries the transposition on a budget of one
// rebuild — everything done below it, revisions included, is spent from it — and once the
// budget is gone abandons it and rebuilds the subtree.  After an abandoned try the next tries
// are skipped (1, 2, 4, … up to 32 installs rebuild directly), so where transposition never
// pays, the tries cost at most a few percent more than always rebuilding.
void IncrementalTree::ChangeTest(Node& n, std::uint32_t depth, const Test& best) {
  const bool adaptive = restructure_ == Restructure::kAdaptive && !budget_open_;
  if (restructure_ == Restructure::kRebuild || (adaptive && skip_tries_ > 0)) {
    if (adaptive) --skip_tries_;
    return RebuildSubtree(n, depth, best, OldSubtree::kReuse);
  }
  if (adaptive) {
    budget_open_ = true;
    budget_ = RebuildCost(n);
  }
  InstallTest(n, best);
  if (!abandon_) {
    n.test = best;
    n.stale = false;
    EnsureBest(*n.left, depth + 1);
    EnsureBest(*n.right, depth + 1);
  }
  if (!adaptive) return;
  budget_open_ = false;
  if (!abandon_) {
    failed_tries_ = 0;
    return;
  }
  abandon_ = false;
  ++counts_.abandoned_transpositions;
  failed_tries_ = std::min(failed_tries_ + 1, 6);
  skip_tries_ = 1 << (failed_tries_ - 1);
  RebuildSubtree(n, depth, best, OldSubtree::kDiscard);
}

void IncrementalTree::Spend(std::int64_t units) {
  if (!budget_open_) return;
  budget_ -= units;
  if (budget_ < 0) abandon_ = true;
}

std::int64_t IncrementalTree::ActiveSlots() const {
  std::int64_t active = 0;
  for (const SlotInfo& slot : slots_) active += slot.active ? 1 : 0;
  return std::max<std::int64_t>(active, 1);
}

std::int64_t IncrementalTree::RebuildCost(const Node& n) const {
  // Collapsing merges every active slot's leaf lists pairwise (⌈log2 leaves⌉ passes), and
  // building partitions them once per level of the new subtree (taken to be as high as the old).
  std::size_t leaves = 0;
  const int height = Shape(n, leaves);
  return Total(n.counts) * ActiveSlots() * (1 + CeilLog2(leaves) + height + 1);
}

// Building a subtree anew costs O(m · attributes · (log leaves + height)) for its m instances,
// no sort: its leaves' sorted lists are merged and the build partitions them.  Node n keeps its
// counts, statistics (its instances do not change) and the best test already found for it.
void IncrementalTree::RebuildSubtree(Node& n, std::uint32_t depth, const Test& best,
                                     OldSubtree old_subtree) {
  ++counts_.rebuilds;
  counts_.rebuilt_instances += static_cast<std::uint64_t>(Total(n.counts));
  std::vector<InstanceId> ids;
  SlotKeys sorted;
  TakeInstances(n, ids, sorted);
  if (old_subtree == OldSubtree::kDiscard) {
    return Grow(n, depth, best, std::move(ids), std::move(sorted));
  }
  std::vector<OldNode> old;
  std::uint32_t leaves = 0;
  NumberOld(n, depth, old, leaves);
  // The old subtree lives until the build is done; a Reuse() inside it (whose EnsureBest may
  // rebuild in turn) sets old_ for its own subtree and puts this one back.
  const std::unique_ptr<Node> old_left = std::move(n.left), old_right = std::move(n.right);
  const std::vector<OldNode>* outer = std::exchange(old_, &old);
  Grow(n, depth, best, std::move(ids), std::move(sorted), PureLeaves::kKeepLargeLists, 0);
  old_ = outer;
}

// When only a numeric test's cut moves, the instances between the old and the new cut change
// sides.  If they are few, removing them from one subtree and adding them to the other is far
// cheaper than pulling the new test up through both subtrees, and gives the same instance sets
// (the subtrees are then stale and EnsureBest() revises them as usual).
bool IncrementalTree::ShiftCut(Node& n, const Test& t) {
  const Test& old = n.test;
  if (old.kind != AttributeKind::kNumeric || t.kind != AttributeKind::kNumeric ||
      old.attribute != t.attribute) {
    return false;
  }
  const double lo = std::min(old.cut, t.cut), hi = std::max(old.cut, t.cut);
  std::uint64_t total = 0;
  for (std::uint32_t c : n.counts) total += c;
  if (n.numeric[t.attribute].CountInRange(lo, hi) * 4 > total) return false;
  // Raising the cut moves [old, new) from the false side to the true side; lowering it, back.
  Node& from = t.cut > old.cut ? *n.right : *n.left;
  Node& to = t.cut > old.cut ? *n.left : *n.right;
  ++counts_.cut_shifts;
  std::vector<InstanceId> moving;
  CollectInRange(from, t.attribute, lo, hi, moving);
  SpendMoving(n, moving.size());
  RouteRemoveBatch(from, moving);
  RouteAdd(to, moving);
  return true;
}

namespace {

// CollectCrossing appends to `out` the instances of subtree n for which `t` holds (`holds`) or
// not; false as soon as there are more than `most` of them.
bool CollectCrossing(const Node& n, const InstanceStore& store, const Test& t, bool holds,
                     std::size_t most, std::vector<InstanceId>& out) {
  if (!n.leaf) {
    return CollectCrossing(*n.left, store, t, holds, most, out) &&
           CollectCrossing(*n.right, store, t, holds, most, out);
  }
  for (InstanceId id : n.instances) {
    if (t.Holds(store.Value(t.attribute, id)) != holds) continue;
    out.push_back(id);
    if (out.size() > most) return false;
  }
  return true;
}

}  // namespace

bool IncrementalTree::SwapTest(Node& n, const Test& t) {
  if (restructure_ == Restructure::kTranspose) return false;
  if (t.kind == AttributeKind::kNumeric && n.test.kind == AttributeKind::kNumeric &&
      t.attribute == n.test.attribute) {
    return false;  // ShiftCut's
  }
  const std::size_t most = static_cast<std::size_t>(Total(n.counts)) / 4;
  // At least as many change sides as the true side's size changes by: read off n's counts.
  std::uint64_t holds = 0;
  if (t.kind == AttributeKind::kNumeric) {
    holds = n.numeric[t.attribute].CountInRange(-std::numeric_limits<double>::infinity(), t.cut);
  } else if (const std::uint32_t* c = n.symbolic[t.attribute].Count(t.symbol)) {
    for (std::size_t k = 0; k < num_classes_; ++k) holds += c[k];
  }
  const auto held = static_cast<std::uint64_t>(Total(n.left->counts));
  if ((holds > held ? holds - held : held - holds) > most) return false;
  Spend(Total(n.counts));      // every instance's side under t is read
  if (abandon_) return false;  // the try this is part of will be rebuilt anyway
  std::vector<InstanceId> to_right, to_left;
  if (!CollectCrossing(*n.left, store_, t, false, most, to_right) ||
      !CollectCrossing(*n.right, store_, t, true, most - to_right.size(), to_left)) {
    return false;
  }
  ++counts_.test_swaps;
  SpendMoving(n, to_right.size() + to_left.size());
  RouteRemoveBatch(*n.left, to_right);
  RouteRemoveBatch(*n.right, to_left);
  RouteAdd(*n.right, to_right);
  RouteAdd(*n.left, to_left);
  return true;
}

void IncrementalTree::SpendMoving(const Node& n, std::size_t moved) {
  if (!budget_open_) return;  // Shape() walks the subtree: only when a budget is open
  std::size_t leaves = 0;
  const int height = Shape(n, leaves);
  Spend(static_cast<std::int64_t>(moved) * ActiveSlots() * 2 * (height + 1));
}

void IncrementalTree::CollectInRange(Node& n, std::uint32_t slot, double lo, double hi,
                                     std::vector<InstanceId>& out) const {
  if (n.leaf) {
    for (InstanceId id : n.instances) {
      const double v = store_.Value(slot, id);
      if (v >= lo && v < hi) out.push_back(id);  // false for a missing value
    }
    return;
  }
  // A test on the same attribute bounds what each side can hold.
  const bool same = n.test.kind == AttributeKind::kNumeric && n.test.attribute == slot;
  if (!same || lo < n.test.cut) CollectInRange(*n.left, slot, lo, hi, out);
  if (!same || hi > n.test.cut) CollectInRange(*n.right, slot, lo, hi, out);
}

void IncrementalTree::InstallTest(Node& n, const Test& t) {
  PullUp(*n.left, t);
  PullUp(*n.right, t);
  // Abandoned: the subtree is left half-restructured (a leaf split by PullUp has no statistics
  // of its own), which only Collapse() may read; ChangeTest() rebuilds it.
  if (abandon_) return;
  Transpose(n);
}

void IncrementalTree::PullUp(Node& n, const Test& t) {
  if (abandon_) return;
  n.stale = true;
  if (n.leaf) return SplitLeaf(n, t);
  if (!n.test.SameSplit(t)) InstallTest(n, t);
}

void IncrementalTree::SplitLeaf(Node& n, const Test& t) {
  // The node's own statistics are not computed: PullUp() is only ever followed by the parent's
  // Transpose(), which gives this node new children and new statistics.
  // The children's sorted lists come from this leaf's by stable partition: no sort.
  Spend(static_cast<std::int64_t>(n.instances.size()) * ActiveSlots());
  auto left = EmptyLeaf(num_classes_), right = EmptyLeaf(num_classes_);
  for (InstanceId id : n.instances) {
    Node& to = Holds(t, id) ? *left : *right;
    to.instances.push_back(id);
    ++to.counts[store_.Label(id)];
  }
  EnsureSorted(n);
  left->sorted.resize(slots_.size());
  right->sorted.resize(slots_.size());
  for (std::size_t s = 0; s < slots_.size(); ++s) {
    if (n.sorted[s].empty()) continue;
    left->sorted[s].reserve(std::min(left->instances.size(), n.sorted[s].size()));
    right->sorted[s].reserve(std::min(right->instances.size(), n.sorted[s].size()));
    for (InstanceId id : n.sorted[s]) (Holds(t, id) ? left : right)->sorted[s].push_back(id);
  }
  left->stale = right->stale = true;
  std::vector<InstanceId>().swap(n.instances);
  std::vector<std::vector<InstanceId>>().swap(n.sorted);
  n.pending.clear();
  n.leaf = false;
  n.test = t;
  n.left = std::move(left);
  n.right = std::move(right);
}

void IncrementalTree::Transpose(Node& n) {
  // Before: n(old) -> a(t), b(t).  After: n(t) -> a'(old) over (a.left, b.left),
  //                                               b'(old) over (a.right, b.right).
  ++counts_.transpositions;
  Spend(kNodeOverhead * ActiveSlots());
  std::unique_ptr<Node> a = std::move(n.left), b = std::move(n.right);
  const Test old = n.test;
  n.test = a->test;
  std::unique_ptr<Node> al = std::move(a->left), ar = std::move(a->right);
  std::unique_ptr<Node> bl = std::move(b->left), br = std::move(b->right);
  a->test = old;
  b->test = old;
  SetLevelOne(*a, std::move(al), std::move(bl));
  SetLevelOne(*b, std::move(ar), std::move(br));
  n.left = std::move(a);
  n.right = std::move(b);
}

void IncrementalTree::SetLevelOne(Node& n, std::unique_ptr<Node> left,
                                  std::unique_ptr<Node> right) {
  // The level-one counts are rebuilt from the two children (ITI's transpose_tree): each slot's
  // by one merge of the children's entries, a decision child's value counts or a leaf child's
  // sorted lists compressed, so a leaf's own counts are never built.
  for (std::size_t c = 0; c < num_classes_; ++c) n.counts[c] = left->counts[c] + right->counts[c];
  // A decision child without statistics becomes a leaf (stale: EnsureBest grows it again).
  for (Node* child : {left.get(), right.get()}) {
    if (child->leaf || HasStatistics(*child)) continue;
    Collapse(*child);
    child->stale = true;
  }
  if (left->leaf) EnsureSorted(*left);
  if (right->leaf) EnsureSorted(*right);
  n.numeric.assign(slots_.size(), NumericCounts(num_classes_));
  n.symbolic.assign(slots_.size(), SymbolicCounts(num_classes_));
  // A child's entries for a slot: its value counts, or from its sorted lists if it is a leaf.
  std::vector<ValueClassCount> from_left, from_right, merged;
  auto entries_of = [&](const Node& child, std::uint32_t s, std::vector<ValueClassCount>& out) {
    if (child.leaf) return CompressSorted(store_, s, child.sorted[s], out);
    out.clear();
    child.numeric[s].AppendEntries(out);
  };
  for (std::uint32_t s = 0; s < slots_.size(); ++s) {
    if (!slots_[s].active) continue;
    if (slots_[s].attribute.kind == AttributeKind::kNumeric) {
      entries_of(*left, s, from_left);
      entries_of(*right, s, from_right);
      NumericCounts::MergeEntries(from_left, from_right, merged);
      Spend(static_cast<std::int64_t>(merged.size()));
      n.numeric[s] = NumericCounts::FromSorted(num_classes_, merged);
      continue;
    }
    for (const Node* child : {left.get(), right.get()}) {
      if (child->leaf) {
        AddSymbols(store_, child->instances, s, n.symbolic[s]);
      } else {
        n.symbolic[s].MergeFrom(child->symbolic[s]);
      }
    }
  }
  n.leaf = false;
  n.stale = true;
  n.left = std::move(left);
  n.right = std::move(right);
}

// ---------------------------------------------------------------------------------------------

MemoryUsage IncrementalTree::Memory() const {
  MemoryUsage m;
  m.instances = store_.bytes();
  std::vector<const Node*> todo{root_.get()};
  while (!todo.empty()) {
    const Node* n = todo.back();
    todo.pop_back();
    m.nodes += sizeof(Node) + n->counts.capacity() * sizeof(std::uint32_t) +
               (n->instances.capacity() + n->pending.capacity()) * sizeof(InstanceId);
    for (const auto& v : n->sorted) m.nodes += v.capacity() * sizeof(InstanceId);
    m.statistics += (n->numeric.capacity() * sizeof(NumericCounts)) +
                    (n->symbolic.capacity() * sizeof(SymbolicCounts));
    for (const auto& c : n->numeric) m.statistics += c.bytes();
    for (const auto& c : n->symbolic) m.statistics += c.bytes();
    if (!n->leaf) {
      todo.push_back(n->left.get());
      todo.push_back(n->right.get());
    }
  }
  return m;
}

}  // namespace oldex::iti::internal
