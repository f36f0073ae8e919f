// inducer.h — ITI, the incremental tree inducer of Utgoff, Berkman & Clouse (1997).
//
//   Inducer iti(schema);                       // KS metric, eager restructuring
//   iti.Add(x);                                // one instance: tree brought up to date
//   iti.AddBatch(iteration);                   // a chunk: tree brought up to date once
//   Tree t = iti.Snapshot();                   // the tree, identical to a batch build
//   iti.RemoveBatch(ids);                      // back to the tree before that chunk
//
// Exactness: for any order of the same instances, one at a time or in chunks of any size,
// eager or lazy, with or without removals in between, the tree is the one BuildBatch gives on
// the instances present: same tests, same cuts, same class counts.  Instances are kept at the
// leaves; decision nodes keep per-attribute class counts.  When a node's best test changes, its
// subtree is restructured by transposition as ITI 3.10 does, or rebuilt from the instances
// below it where that is cheaper (Restructure; docs/iti.md).
//
// Thread safety: none; one thread at a time (the server gives each session one worker).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "common/iti/schema.h"
#include "common/iti/tree.h"

namespace oldex::iti {

// InstanceId names a stored instance; ids of removed instances are reused.
using InstanceId = std::uint32_t;

// How a decision node whose best test changed gets it (a cut that moves over few instances is
// always shifted by moving those instances across).  Both give the same tree; they differ in
// cost (docs/iti.md#restructuring-cost).
enum class Restructure {
  kAdaptive,   // transpose while that costs less than a rebuild, else rebuild
  kRebuild,    // build the subtree anew from its instances, in batch (the default)
  kTranspose,  // pull the test up from below and transpose, as ITI 3.10 does
};

// RestructureName: "adaptive", "rebuild", "transpose"; ParseRestructure is its inverse.
std::string_view RestructureName(Restructure r);
std::optional<Restructure> ParseRestructure(std::string_view name);

// kDefaultMaxDepth is the depth past which a tree grows no further by default.  ITI grows every
// leaf to purity; with KS or gain, on the benchmark streams (noisy ones of 100,000 instances
// included), that stays within 58 levels (docs/iti.md, "Depth limit").  Labels that alternate
// along a numeric attribute make a chain one level per instance, whose nodes' value counts grow
// with the square of its length; gain ratio, which favours lopsided cuts, grows such chains on
// noisy streams too (hundreds of levels), and the default stops them at 100.
inline constexpr std::uint32_t kDefaultMaxDepth = 100;

struct InducerOptions {
  Metric metric = Metric::kKs;
  Restructure restructure = Restructure::kRebuild;
  // lazy defers restructuring until the tree is read (Snapshot, Classify, Restructure),
  // as the 1997 paper's lazy mode does.  The tree read is the same.
  bool lazy = false;
  // Nodes at max_depth (the root is at 0) are leaves, pure or not; above it the tree is ITI's.
  // Exactness holds with the limit: the tree is the batch tree with the same limit.
  // REQUIRES: max_depth <= kMaxTreeDepth (tree.h); a larger value is taken as that (and
  // asserted against in debug builds).
  std::uint32_t max_depth = kDefaultMaxDepth;
};

// MemoryUsage is the heap the inducer holds, by part.
struct MemoryUsage {
  std::size_t instances = 0;   // the stored instance values and labels
  std::size_t statistics = 0;  // per-node, per-attribute class counts
  std::size_t nodes = 0;       // node records and leaf instance lists
  std::size_t total() const { return instances + statistics + nodes; }
};

// RestructureCounts says what restructuring did since the inducer was made (cumulative).  A
// subtree rebuilt inside a reused part of another rebuild (which is then revised) counts in
// rebuilds and rebuilt_instances again, and a part reused inside it in the reused ones again.
struct RestructureCounts {
  std::uint64_t test_evaluations = 0;          // best-test searches at stale nodes
  std::uint64_t transpositions = 0;            // two-level swaps (pull-up of a test)
  std::uint64_t cut_shifts = 0;                // cut moved by moving instances across instead
  std::uint64_t test_swaps = 0;                // test on another attribute installed likewise
  std::uint64_t leaf_splits = 0;               // impure leaves grown into subtrees
  std::uint64_t collapses = 0;                 // subtrees collapsed to a leaf
  std::uint64_t rebuilds = 0;                  // subtrees rebuilt for a new test
  std::uint64_t small_rebuilds = 0;            // changed subtrees without statistics, rebuilt
  std::uint64_t rebuilt_instances = 0;         // instances under the rebuilt subtrees
  std::uint64_t reused_subtrees = 0;           // parts of rebuilt subtrees kept (same instances)
  std::uint64_t reused_instances = 0;          // instances under those
  std::uint64_t searched_instances = 0;        // instances under the nodes searched
  std::uint64_t abandoned_transpositions = 0;  // tries that cost more than a rebuild
};

namespace internal {
class IncrementalTree;
}  // namespace internal

class Inducer {
 public:
  // REQUIRES: schema.Validate().ok().
  explicit Inducer(Schema schema, InducerOptions options = {});
  ~Inducer();
  Inducer(Inducer&&) noexcept;
  Inducer& operator=(Inducer&&) noexcept;

  // BuildBatch builds the tree top-down from all instances at once.  The instances get the ids
  // 0, 1, … in their order (as RemoveBatch takes them).
  static absl::StatusOr<Inducer> BuildBatch(Schema schema, std::span<const Instance> instances,
                                            InducerOptions options = {});

  // Clone returns an independent copy (instances, statistics and tree).
  Inducer Clone() const;

  const Schema& schema() const { return schema_; }
  const InducerOptions& options() const { return options_; }
  std::size_t num_instances() const;

  // Add stores one instance and, unless lazy, brings the tree up to date.
  // Errors: INVALID_ARGUMENT if `x` does not fit the schema; nothing is changed then.
  absl::StatusOr<InstanceId> Add(const Instance& x);
  // AddBatch stores all of `xs` (all or none: each is validated first) and then, unless lazy,
  // brings the tree up to date once.
  absl::StatusOr<std::vector<InstanceId>> AddBatch(std::span<const Instance> xs);
  // RemoveBatch takes stored instances away; the tree becomes the one of the instances left.
  // Errors: NOT_FOUND for an id that is not stored (nothing is changed then).
  absl::Status RemoveBatch(std::span<const InstanceId> ids);
  // Stored returns a stored instance's values (parallel to schema()) and label.
  absl::StatusOr<Instance> Stored(InstanceId id) const;
  // StoredIds lists the stored instances' ids in increasing order.
  std::vector<InstanceId> StoredIds() const;

  // RemoveAttribute deletes an attribute, and every test on it; the tree becomes the best
  // tree without it.  Errors: NOT_FOUND.
  absl::Status RemoveAttribute(std::string_view name);
  // AddAttribute appends an attribute; every stored instance has it missing.
  // Errors: ALREADY_EXISTS, INVALID_ARGUMENT (empty name).
  absl::Status AddAttribute(Attribute attribute);
  // AddAttributes appends attributes in order, as AddAttribute would one by one, with the schema
  // made once (a thousand-frame sequence's 64,000 attributes one by one were quadratic).
  // Errors, with none of them added: ALREADY_EXISTS, INVALID_ARGUMENT (an empty name, or a
  // name given twice).
  absl::Status AddAttributes(std::vector<Attribute> attributes);
  // AddClass appends a class (stored counts of it are zero, so the tree is unchanged).
  absl::StatusOr<ClassId> AddClass(std::string name);
  // AddSymbol appends a symbol to a symbolic attribute.
  absl::StatusOr<std::uint32_t> AddSymbol(std::string_view attribute, std::string symbol);

  // Restructure brings a lazy tree up to date (no-op when eager).
  void Restructure();
  // Snapshot returns the current tree (restructuring first if lazy); classify with it.
  // Costs O(nodes).
  Tree Snapshot();

  MemoryUsage Memory() const;
  const RestructureCounts& Counts() const;

 private:
  void ReadySchema();

  Schema schema_;  // the active attributes, in slot order
  InducerOptions options_;
  std::unique_ptr<internal::IncrementalTree> tree_;
};

}  // namespace oldex::iti
