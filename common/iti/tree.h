// tree.h — an induced decision tree as a compact, immutable value: what the server stores,
// serves and renders.  Inducer::Snapshot() makes one; FromProto() reads one back.
//
//   Tree tree = inducer.Snapshot();
//   Prediction p = tree.Classify(x);       // p.label, p.class_counts, p.path
//   std::string text = ToText(tree);       // render.h
//
// Nodes are stored in preorder (root first, then the true subtree, then the false one), so two
// equal trees have equal node vectors.  Thread safety: a Tree is immutable; share it freely.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/iti/schema.h"

namespace oldex::iti {

// Metric chooses the test at a node.  kKs is ITI 3.10's default (docs/iti.md#the-rules).
enum class Metric { kKs, kGain, kGainRatio };
std::string_view MetricName(Metric m);
std::optional<Metric> ParseMetric(std::string_view name);

// Test is a binary test on one attribute.  It holds for `x < cut` (numeric) or `x = symbol`
// (symbolic); a missing value never satisfies a test, so it goes to the false (right) side.
struct Test {
  std::uint32_t attribute = 0;  // index into the schema's attributes
  AttributeKind kind = AttributeKind::kNumeric;
  double cut = 0;            // kNumeric
  std::uint32_t symbol = 0;  // kSymbolic
  double merit = 0;          // the metric's value when the test was chosen

  bool Holds(double value) const {
    if (IsMissing(value)) return false;
    return kind == AttributeKind::kNumeric ? value < cut : value == static_cast<double>(symbol);
  }
  // SameSplit is true when both tests send every instance the same way (merit ignored).
  bool SameSplit(const Test& o) const {
    return attribute == o.attribute && kind == o.kind &&
           (kind == AttributeKind::kNumeric ? cut == o.cut : symbol == o.symbol);
  }
  bool operator==(const Test&) const = default;
};

// TreeNode is one node.  Leaves have no test.  Children are indices into Tree::nodes().
struct TreeNode {
  std::vector<std::uint64_t> class_counts;  // parallel to the schema's classes
  bool is_leaf = true;
  Test test;                // decision nodes only
  std::uint32_t left = 0;   // true child
  std::uint32_t right = 0;  // false child
  ClassId label = 0;        // majority class (ties: the earliest class in schema order)
  // Decision nodes only: the pruned view stops here and answers as a leaf would (prune.h).
  // The subtree below is kept whole; only VirtuallyPrune() sets this.
  bool pruned = false;

  std::uint64_t total() const;
  bool operator==(const TreeNode&) const = default;
};

// PathStep is one test taken while classifying: the node and which way the instance went.
struct PathStep {
  std::uint32_t node = 0;
  bool went_left = false;
};

// Prediction is what classification returns.
struct Prediction {
  ClassId label = 0;
  std::vector<std::uint64_t> class_counts;  // at the leaf reached
  std::vector<double> probabilities;        // class_counts normalised (uniform if empty leaf)
  std::vector<PathStep> path;               // root to leaf
  std::uint32_t leaf = 0;
};

// kMaxTreeDepth bounds a tree's depth (edges on its longest root-to-leaf path) everywhere: the
// inducer grows no deeper (InducerOptions::max_depth), and a tree read from a message that is
// deeper is refused, so that the walks over a tree that recurse stay within a thread's stack.
inline constexpr std::size_t kMaxTreeDepth = 1000;

class Tree {
 public:
  // An empty tree: a single empty leaf labelled with class 0.
  Tree(Schema schema, Metric metric);
  Tree(Schema schema, Metric metric, std::vector<TreeNode> nodes);

  const Schema& schema() const { return schema_; }
  Metric metric() const { return metric_; }
  const std::vector<TreeNode>& nodes() const { return nodes_; }
  const TreeNode& root() const { return nodes_[0]; }

  // The full tree's size, pruned nodes or not (ViewSize() in prune.h gives the pruned view's).
  std::size_t num_leaves() const;
  std::size_t num_tests() const { return nodes_.size() - num_leaves(); }
  std::size_t depth() const;  // edges on the longest root-to-leaf path
  // ImpureLeavesAt counts the leaves at `depth` that hold more than one class: where an
  // inducer's depth limit stopped it, when `depth` is that limit.
  std::size_t ImpureLeavesAt(std::size_t depth) const;

  // Classify routes `x` (values parallel to schema().attributes(); label ignored) down to a
  // leaf or to a pruned node, whichever comes first.
  // REQUIRES: x.values.size() == schema().num_attributes().
  Prediction Classify(const Instance& x) const;

  // DescribeTest renders a test as people read it: "glucose < 127.5", "colour = red".
  std::string DescribeTest(const Test& t) const;

  // TestedAttributes lists the attribute names tested by decision nodes down to `max_depth`
  // (root = depth 0; negative = all), in preorder, one entry per decision node.
  std::vector<std::string> TestedAttributes(int max_depth = -1) const;
  // TestedAttributeSet: the same names sorted, each once (what OLDEX compares, what diffs show).
  std::vector<std::string> TestedAttributeSet(int max_depth = -1) const;

  bool operator==(const Tree&) const = default;

 private:
  // Depths returns every node's depth, by index.
  std::vector<std::size_t> Depths() const;

  Schema schema_;
  Metric metric_;
  std::vector<TreeNode> nodes_;
};

// MajorityClass returns the class with the largest count; ties go to the earliest class.
ClassId MajorityClass(const std::vector<std::uint64_t>& counts);

// FormatNumber prints a cut point the way the tree text format does ("%.10g": 127.5, 0.5005).
std::string FormatNumber(double v);

}  // namespace oldex::iti
