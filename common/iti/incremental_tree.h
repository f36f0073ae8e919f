// incremental_tree.h (internal) — ITI's tree and its restructuring machinery.
//
// The tree owns a column store of instances and a node tree.  Leaves hold instance ids;
// decision nodes hold class counts and, per attribute slot, the value counts of the instances
// below them.  Insert/Erase update the counts along an instance's path and mark those nodes
// stale; EnsureBest() then revisits stale nodes top-down, and where a node's best test differs
// from the installed one, either rebuilds the subtree in batch from its leaves' instances (and
// their sorted lists, keeping the old parts whose instances a new node has), or installs the
// test by pulling it up to both children (recursively) and transposing the two levels — ITI's
// ensure_best_variable / pull_up / transpose_tree.
//
// Invariant after EnsureBest(): every decision node's test is BestTest() of its instances;
// every leaf above the depth limit is pure or has no test with merit > 0, and every node at
// the limit is a leaf.  That is also how Rebuild() builds, and the best test is a function of
// a node's instance multiset only, so the trees are equal.  (Restructuring by transposition
// may grow nodes below the limit for a moment, as many levels again as the limit at most,
// until EnsureBest()'s top-down revision collapses them; recursion stays within twice the
// limit and a few frames.)
//
// Attribute slots: every attribute ever added has a slot; a removed one is inactive (its
// statistics are freed and no test uses it).  Slot numbers never change.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/iti/inducer.h"
#include "common/iti/sort_keys.h"
#include "common/iti/split.h"
#include "common/iti/tree.h"
#include "common/iti/value_counts.h"

namespace oldex::iti::internal {

struct SlotInfo {
  Attribute attribute;
  bool active = true;
  std::vector<std::uint32_t> symbol_order;  // symbols sorted by name (kSymbolic)
};

// InstanceStore keeps instance values column by column (one column per slot) and labels.
class InstanceStore {
 public:
  InstanceId Add(std::span<const double> slot_values, ClassId label);
  void Remove(InstanceId id);
  bool Contains(InstanceId id) const { return id < live_.size() && live_[id]; }
  double Value(std::uint32_t slot, InstanceId id) const { return columns_[slot][id]; }
  ClassId Label(InstanceId id) const { return labels_[id]; }
  std::size_t size() const { return size_; }
  std::size_t capacity() const { return live_.size(); }
  void AddSlot();                     // every stored instance gets a missing value
  void DropSlot(std::uint32_t slot);  // frees the column
  std::size_t bytes() const;

 private:
  std::vector<std::vector<double>> columns_;  // per slot; empty once dropped
  std::vector<std::uint8_t> column_live_;
  std::vector<ClassId> labels_;
  std::vector<std::uint8_t> live_;
  std::vector<InstanceId> free_;
  std::size_t size_ = 0;
};

struct Node {
  std::vector<std::uint32_t> counts;  // per class
  bool stale = true;
  bool leaf = true;
  std::vector<InstanceId> instances;  // leaves only
  // Leaves only: per slot, the leaf's instances with a present value, sorted by (value, class),
  // or empty when not made yet (small pure leaves, and the pure leaves of a whole tree built at
  // once, keep none; see IncrementalTree::Rebuild).  `pending` are instances added since, not yet
  // merged in. Splitting a leaf and computing its statistics use these instead of sorting again.
  std::vector<std::vector<InstanceId>> sorted;
  std::vector<InstanceId> pending;
  Test test;                          // decision nodes only; test.attribute is a slot
  std::unique_ptr<Node> left, right;  // decision nodes only
  // Decision nodes only, per slot (empty for inactive slots); both empty for a small decision
  // node built in batch, which keeps no statistics (see HasStatistics).
  std::vector<NumericCounts> numeric;
  std::vector<SymbolicCounts> symbolic;
};

// A decision node built in batch over fewer than kMinStatistics instances keeps no value
// counts: keeping them up to date would cost more than building its small subtree anew when it
// next changes, which is what EnsureBest() does with such a node (and a transposition collapses
// it to a leaf before reading it).  Restructure::kTranspose keeps them everywhere, as ITI does.
inline constexpr std::int64_t kMinStatistics = 64;
inline bool HasStatistics(const Node& n) { return !n.numeric.empty(); }

class IncrementalTree {
 public:
  // max_depth is taken as at most kMaxTreeDepth (tree.h), which bounds every recursion here.
  IncrementalTree(std::size_t num_classes, Metric metric, Restructure restructure,
                  std::uint32_t max_depth);
  IncrementalTree(const IncrementalTree& other);

  std::uint32_t AddSlot(const Attribute& attribute);
  // DeactivateSlot drops the slot's statistics and marks every node testing it stale.
  void DeactivateSlot(std::uint32_t slot);
  void AddClass();
  void AddSymbol(std::uint32_t slot, std::string symbol);
  const std::vector<SlotInfo>& slots() const { return slots_; }

  // Insert stores an instance (values per slot) and updates its path; tree left stale.
  InstanceId Insert(std::span<const double> slot_values, ClassId label);
  // InsertBatch is Insert() for many instances (values per slot, and labels), which go down the
  // tree together: each node's value counts take their share of the batch in one merge.
  std::vector<InstanceId> InsertBatch(std::span<const std::vector<double>> slot_values,
                                      std::span<const ClassId> labels);
  // Erase removes a stored instance and updates its path; tree left stale.
  // REQUIRES: store().Contains(id).
  void Erase(InstanceId id);
  // Rebuild replaces the tree by a top-down build over every stored instance.  Its pure leaves
  // keep no sorted lists: a whole tree's would hold 4 bytes per instance per numeric attribute
  // (on a stream that repeats itself, most of a restored model), and nothing reads a pure
  // leaf's lists before it takes part in a rebuild or turns impure, when it sorts them then.
  // Pure leaves built by later rebuilds keep theirs if they hold min_statistics_ instances or
  // more (impure ones always do): those subtrees are the ones being rebuilt again, and a small
  // leaf's instances are sorted for less than making and keeping its lists cost (PureLeaves;
  // with Restructure::kTranspose, whose min_statistics_ is 0, every such leaf keeps them).
  void Rebuild();
  // EnsureBest restructures every stale node (see the invariant above).
  void EnsureBest();
  bool stale() const { return root_->stale; }

  const InstanceStore& store() const { return store_; }
  const Node& root() const { return *root_; }
  std::size_t num_classes() const { return num_classes_; }
  MemoryUsage Memory() const;
  const RestructureCounts& counts() const { return counts_; }

 private:
  // Views and Best read a node's value counts from `statistics`: the node itself, or the
  // scratch counts of a node built in batch that keeps none.  The search may sort the
  // counts' unsorted tails (BestTest).
  std::vector<AttributeView> Views(Node& statistics);
  std::optional<Test> Best(const Node& n, Node& statistics);
  // RouteAdd adds stored instances to subtree n: the counts along their paths, their leaves.
  // Reorders `ids` (each node's share is partitioned in place, order kept within each side).
  // Their keys are sorted at the first node on the way that keeps value counts, and each node
  // below gets its share partitioned from its parent's (RouteSorted) instead of sorting it
  // again, unless neither child of a node keeps counts: the keys stop there, and a node
  // further down that keeps counts sorts its own share.
  void RouteAdd(Node& n, std::span<InstanceId> ids);
  // RouteSorted is RouteAdd for `ids` given, per slot, their keys sorted (SortedBySlot: empty
  // for symbolic and inactive slots), which it reorders in place as it does `ids`; or no keys
  // (`keys` empty), which it then sorts itself where a node needs them.
  void RouteSorted(Node& n, std::span<InstanceId> ids, std::span<const std::span<SortKey>> keys);
  // AddToCounts adds `ids`, whose keys per slot are `keys` (as RouteSorted's), to decision node
  // n's value counts.  REQUIRES: HasStatistics(n).
  void AddToCounts(Node& n, std::span<const InstanceId> ids,
                   std::span<const std::span<SortKey>> keys);
  // RouteRemove takes a stored instance out of subtree n, the reverse of RouteAdd;
  // RouteRemoveBatch takes several, each leaf's lists filtered once.
  void RouteRemove(Node& n, InstanceId id);
  void RouteRemoveBatch(Node& n, std::span<const InstanceId> ids);
  // Uncount takes instance id out of node n's counts (and a decision node's statistics), and
  // marks n stale.
  void Uncount(Node& n, InstanceId id);
  // SortedBySlot sorts the keys of `ids` by (value, class) for every active numeric slot.
  SlotKeys SortedBySlot(std::span<const InstanceId> ids) const;
  // MergeSorted merges per-slot id lists that are each sorted by (value, class) (a leaf's
  // sorted lists, say), and the ids `loose` in any order, into one key list per active numeric
  // slot.
  SlotKeys MergeSorted(std::span<const std::vector<std::vector<InstanceId>>* const> runs,
                       std::span<const InstanceId> loose = {}) const;
  // IdsOf is `keys` without the keys: the sorted lists a leaf keeps.
  static std::vector<std::vector<InstanceId>> IdsOf(const SlotKeys& keys);
  // LeafKeys returns the sorted keys of leaf `leaf`'s instances: from its sorted lists and its
  // pending instances, or by sorting if it has no lists.  The leaf is left as it was.
  SlotKeys LeafKeys(const Node& leaf) const;
  // EnsureSorted brings leaf `n`'s sorted lists up to date.
  void EnsureSorted(Node& n) const;
  void ForgetSorted(Node& leaf, InstanceId id) const;
  void StatsFromSorted(std::span<const InstanceId> ids, const SlotKeys& sorted, Node& out) const;
  // What a build's pure leaves keep: the sorted lists of those with min_statistics_ instances
  // or more, or none (Rebuild).  A small leaf's lists would cost one allocation per numeric
  // slot for a handful of ids (most leaves on noisy streams), and it is read only when the leaf
  // takes part in a rebuild or turns impure, which then sorts its few instances.
  enum class PureLeaves { kKeepLargeLists, kDropLists };
  // The subtree RebuildSubtree() replaces is kept until the new one is built, so that a new
  // node whose instances are exactly those of an old decision node takes over that node's
  // subtree instead of being built again (Reuse): the tree is a function of a node's instance
  // multiset, so the old subtree, brought up to date by EnsureBest(), is the one the build
  // would give.  The old nodes are listed in preorder and their leaves numbered in that order;
  // an old node's leaves are [first_leaf, last_leaf], and OldLeafNumbers()[id] is the number of
  // instance id's old leaf.  A set of instances whose numbers all lie in an old node's range is
  // a subset of its instances, and the whole of them if it is as large.
  struct OldNode {
    Node* node;
    std::uint32_t first_leaf = 0, last_leaf = 0;  // equal for a leaf only
    std::uint32_t right = 0;                      // the right child's index (decision nodes)
    std::uint32_t depth = 0;                      // in the tree
    std::uint32_t height = 0;                     // levels below it
  };
  static constexpr std::uint32_t kNoOld = ~std::uint32_t{0};
  // NumberOld appends subtree n, at `depth`, to `out` in preorder, and numbers its leaves and
  // their instances from `next_leaf` on.  Returns n's height.
  std::uint32_t NumberOld(Node& n, std::uint32_t depth, std::vector<OldNode>& out,
                          std::uint32_t& next_leaf) const;
  // OldLeafNumbers is the leaf number of every instance of the subtree being rebuilt; indexed
  // by id and this thread's own, as Sides().
  std::vector<std::uint32_t>& OldLeafNumbers() const;
  // OldHolding returns the smallest old node that holds all of `ids`, searching down from old
  // node `from`, which does.  REQUIRES: old_ is set.
  std::uint32_t OldHolding(std::uint32_t from, std::span<const InstanceId> ids) const;
  // Reuse makes n, at `depth`, old node `holder`'s subtree brought up to date, if `holder` is
  // a decision node with n's class counts (so n's instances exactly) clear of the depth limit
  // at its old depth and at n's; returns whether it did.  Its limit test takes the part's
  // height, so it also refuses parts whose leaves at the limit are pure (which could be kept).
  bool Reuse(Node& n, std::uint32_t depth, std::uint32_t holder);
  // BuildSorted builds subtree n, at `depth` (the root's is 0), in batch from `ids` and their
  // sorted keys (SortedBySlot).  `holder` is kNoOld, or, while RebuildSubtree() builds, an old
  // node holding all of `ids`, whose subtree the build reuses where it can (Reuse).
  void BuildSorted(Node& n, std::uint32_t depth, std::vector<InstanceId> ids, SlotKeys sorted,
                   PureLeaves pure = PureLeaves::kKeepLargeLists, std::uint32_t holder = kNoOld);
  // Grow installs test t at n (at `depth`) and builds both children from the two sides of `ids`
  // and of their sorted keys (`holder` as BuildSorted's).  REQUIRES: n's counts and statistics are
  // those of `ids`, t is Best(n), and depth < max_depth_.
  void Grow(Node& n, std::uint32_t depth, const Test& t, std::vector<InstanceId> ids,
            SlotKeys sorted, PureLeaves pure = PureLeaves::kKeepLargeLists,
            std::uint32_t holder = kNoOld);
  static void DropStatistics(Node& n);
  // MakeLeaf makes n a leaf of `ids` whose sorted lists are `sorted` without the keys (none
  // when `sorted` is empty).  REQUIRES: n.counts are the class counts of `ids`, and `sorted`
  // is empty or their sorted keys.
  void MakeLeaf(Node& n, std::vector<InstanceId> ids, const SlotKeys& sorted);
  // TakeInstances sets `ids` and `sorted` to the instances of subtree n's leaves and their
  // sorted lists merged (pairwise, ⌈log2 leaves⌉ passes; the instances of leaves without lists
  // and the pending ones sorted once, as one more run), and n.counts to their class counts;
  // the leaves keep their instances until the caller replaces the subtree.
  void TakeInstances(Node& n, std::vector<InstanceId>& ids, SlotKeys& sorted);
  // Collapse turns a subtree into one leaf of its leaves' instances.
  void Collapse(Node& n);
  // EnsureBest(n, depth) restores the invariant in subtree n, whose root is at `depth`.
  void EnsureBest(Node& n, std::uint32_t depth);
  // ChangeTest gives decision node n (at `depth`) its new best test, as restructure_ says
  // (see the .cc).
  void ChangeTest(Node& n, std::uint32_t depth, const Test& best);
  // RebuildSubtree builds subtree n (at `depth`) anew from the instances below it, as
  // Rebuild() would, with `best` at n.  With OldSubtree::kReuse, the old subtree's parts whose
  // instances a new node has are kept (Reuse), and the old subtree lives until the new one is
  // built (for a moment both are held); kDiscard after an abandoned transposition, which leaves
  // the old subtree half-restructured.  REQUIRES: best is Best(n) (n's statistics are current).
  enum class OldSubtree { kReuse, kDiscard };
  void RebuildSubtree(Node& n, std::uint32_t depth, const Test& best, OldSubtree old_subtree);
  // RebuildCost estimates what RebuildSubtree(n) costs, in the units Spend() counts: an
  // instance-slot or an entry touched.
  std::int64_t RebuildCost(const Node& n) const;
  std::int64_t ActiveSlots() const;
  // Spend charges work to the open budget, if any, and sets abandon_ once it is spent.
  void Spend(std::int64_t units);
  // InstallTest and PullUp restructure by transposition until abandon_ is set.
  void InstallTest(Node& n, const Test& t);
  // ShiftCut: when t is on n's numeric attribute and at most a quarter of n's instances lie
  // between the two cuts, those are moved across and true is returned; else nothing changes.
  bool ShiftCut(Node& n, const Test& t);
  // SwapTest is ShiftCut for a new test on another attribute (or a symbolic one): when its
  // split sends at most a quarter of n's instances the other way than n's test does, those are
  // moved across and true is returned; else nothing changes.  The children then hold the node
  // sets a rebuild would give them, stale, for EnsureBest to revise.  Not with
  // Restructure::kTranspose, which keeps ITI's rule.
  bool SwapTest(Node& n, const Test& t);
  // SpendMoving charges moving `moved` instances from one child of n to the other (out of one
  // subtree's paths, into the other's).
  void SpendMoving(const Node& n, std::size_t moved);
  void CollectInRange(Node& n, std::uint32_t slot, double lo, double hi,
                      std::vector<InstanceId>& out) const;
  void PullUp(Node& n, const Test& t);
  void SplitLeaf(Node& n, const Test& t);
  void Transpose(Node& n);
  void SetLevelOne(Node& n, std::unique_ptr<Node> left, std::unique_ptr<Node> right);
  bool Holds(const Test& t, InstanceId id) const { return t.Holds(store_.Value(t.attribute, id)); }
  // Sides sets, for each of `ids`, whether it goes left under t: read once per instance, not
  // once per slot.  The array is indexed by id and this thread's own; valid until the next
  // call on this thread.
  const std::vector<std::uint8_t>& Sides(const Test& t, std::span<const InstanceId> ids) const;

  std::size_t num_classes_;
  SearchOptions search_;
  Restructure restructure_;
  std::uint32_t max_depth_;      // nodes at this depth are leaves
  std::int64_t min_statistics_;  // kMinStatistics, or 0 for Restructure::kTranspose
  std::vector<SlotInfo> slots_;
  InstanceStore store_;
  std::unique_ptr<Node> root_;
  const std::vector<OldNode>* old_ = nullptr;  // the subtree being rebuilt, if any
  mutable RestructureCounts counts_;
  // Restructure::kAdaptive's state: whether an install is being tried and its budget, whether
  // it is being abandoned, and the back-off after abandoned tries (see ChangeTest).
  bool budget_open_ = false;
  std::int64_t budget_ = 0;
  bool abandon_ = false;
  int failed_tries_ = 0;
  int skip_tries_ = 0;
};

}  // namespace oldex::iti::internal
