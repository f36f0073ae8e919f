#include "common/iti/tree.h"

#include <algorithm>
#include <cstdio>

#include "absl/strings/str_cat.h"

namespace oldex::iti {

std::string_view MetricName(Metric m) {
  switch (m) {
    case Metric::kKs:
      return "ks";
    case Metric::kGain:
      return "gain";
    case Metric::kGainRatio:
      return "gain-ratio";
  }
  return "ks";
}

std::optional<Metric> ParseMetric(std::string_view name) {
  for (Metric m : {Metric::kKs, Metric::kGain, Metric::kGainRatio}) {
    if (MetricName(m) == name) return m;
  }
  return std::nullopt;
}

std::uint64_t TreeNode::total() const {
  std::uint64_t t = 0;
  for (std::uint64_t c : class_counts) t += c;
  return t;
}

ClassId MajorityClass(const std::vector<std::uint64_t>& counts) {
  ClassId best = 0;
  for (std::size_t c = 1; c < counts.size(); ++c) {
    if (counts[c] > counts[best]) best = static_cast<ClassId>(c);
  }
  return best;
}

std::string FormatNumber(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

Tree::Tree(Schema schema, Metric metric) : schema_(std::move(schema)), metric_(metric) {
  TreeNode leaf;
  leaf.class_counts.assign(schema_.num_classes(), 0);
  nodes_.push_back(std::move(leaf));
}

Tree::Tree(Schema schema, Metric metric, std::vector<TreeNode> nodes)
    : schema_(std::move(schema)), metric_(metric), nodes_(std::move(nodes)) {
  if (nodes_.empty()) *this = Tree(std::move(schema_), metric_);
}

std::size_t Tree::num_leaves() const {
  return static_cast<std::size_t>(
      std::count_if(nodes_.begin(), nodes_.end(), [](const TreeNode& n) { return n.is_leaf; }));
}

std::vector<std::size_t> Tree::Depths() const {
  // Preorder: a node's depth is known when it is reached; children follow their parent.
  std::vector<std::size_t> d(nodes_.size(), 0);
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    if (!nodes_[i].is_leaf) d[nodes_[i].left] = d[nodes_[i].right] = d[i] + 1;
  }
  return d;
}

std::size_t Tree::depth() const {
  const std::vector<std::size_t> d = Depths();
  return *std::max_element(d.begin(), d.end());
}

std::size_t Tree::ImpureLeavesAt(std::size_t depth) const {
  const std::vector<std::size_t> d = Depths();
  std::size_t n = 0;
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    if (d[i] != depth || !nodes_[i].is_leaf) continue;
    n += std::count_if(nodes_[i].class_counts.begin(), nodes_[i].class_counts.end(),
                       [](std::uint64_t c) { return c > 0; }) > 1;
  }
  return n;
}

Prediction Tree::Classify(const Instance& x) const {
  Prediction p;
  std::uint32_t at = 0;
  while (!nodes_[at].is_leaf && !nodes_[at].pruned) {
    const TreeNode& n = nodes_[at];
    const bool left = n.test.Holds(x.values[n.test.attribute]);
    p.path.push_back({at, left});
    at = left ? n.left : n.right;
  }
  const TreeNode& leaf = nodes_[at];
  p.leaf = at;
  p.label = leaf.label;
  p.class_counts = leaf.class_counts;
  const std::uint64_t total = leaf.total();
  p.probabilities.resize(leaf.class_counts.size());
  for (std::size_t c = 0; c < leaf.class_counts.size(); ++c) {
    p.probabilities[c] = total ? static_cast<double>(leaf.class_counts[c]) / total
                               : 1.0 / static_cast<double>(leaf.class_counts.size());
  }
  return p;
}

std::string Tree::DescribeTest(const Test& t) const {
  const Attribute& a = schema_.attributes()[t.attribute];
  if (t.kind == AttributeKind::kNumeric) return absl::StrCat(a.name, " < ", FormatNumber(t.cut));
  return absl::StrCat(a.name, " = ", a.symbols[t.symbol]);
}

std::vector<std::string> Tree::TestedAttributeSet(int max_depth) const {
  std::vector<std::string> a = TestedAttributes(max_depth);
  std::sort(a.begin(), a.end());
  a.erase(std::unique(a.begin(), a.end()), a.end());
  return a;
}

std::vector<std::string> Tree::TestedAttributes(int max_depth) const {
  std::vector<std::string> out;
  std::vector<int> d(nodes_.size(), 0);
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const TreeNode& n = nodes_[i];
    if (n.is_leaf) continue;
    d[n.left] = d[n.right] = d[i] + 1;
    if (max_depth < 0 || d[i] <= max_depth) {
      out.push_back(schema_.attributes()[n.test.attribute].name);
    }
  }
  return out;
}

}  // namespace oldex::iti
