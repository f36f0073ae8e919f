#include "common/iti/tree_proto.h"

#include <cmath>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "common/util/status_macros.h"

namespace oldex::iti {

oldex::v1::Attribute ToProto(const Attribute& a) {
  oldex::v1::Attribute m;
  m.set_name(a.name);
  m.set_kind(a.kind == AttributeKind::kNumeric ? oldex::v1::ATTRIBUTE_KIND_NUMERIC
                                               : oldex::v1::ATTRIBUTE_KIND_SYMBOLIC);
  for (const std::string& s : a.symbols) m.add_values(s);
  return m;
}

absl::StatusOr<Attribute> FromProto(const oldex::v1::Attribute& m) {
  switch (m.kind()) {
    case oldex::v1::ATTRIBUTE_KIND_NUMERIC:
      if (m.values_size() > 0) {
        return absl::InvalidArgumentError(
            absl::StrCat("numeric attribute '", m.name(), "' lists symbols"));
      }
      return Attribute::Numeric(m.name());
    case oldex::v1::ATTRIBUTE_KIND_SYMBOLIC:
      return Attribute::Symbolic(m.name(), {m.values().begin(), m.values().end()});
    default:
      return absl::InvalidArgumentError(absl::StrCat("attribute '", m.name(), "' has no kind"));
  }
}

oldex::v1::Tree ToProto(const Tree& tree) {
  oldex::v1::Tree m;
  for (const std::string& c : tree.schema().classes()) m.add_classes(c);
  for (const Attribute& a : tree.schema().attributes()) *m.add_attributes() = ToProto(a);
  m.set_metric(std::string(MetricName(tree.metric())));
  for (const TreeNode& n : tree.nodes()) {
    oldex::v1::TreeNode* out = m.add_nodes();
    for (std::uint64_t c : n.class_counts) out->add_class_counts(c);
    out->set_label(tree.schema().classes()[n.label]);
    if (n.is_leaf) continue;
    oldex::v1::Test* t = out->mutable_test();
    const Attribute& a = tree.schema().attributes()[n.test.attribute];
    t->set_attribute(a.name);
    if (n.test.kind == AttributeKind::kNumeric) {
      t->set_cut(n.test.cut);
    } else {
      t->set_equals(a.symbols[n.test.symbol]);
    }
    t->set_merit(n.test.merit);
    out->set_pruned(n.pruned);
    out->set_left(n.left);
    out->set_right(n.right);
  }
  return m;
}

absl::StatusOr<Tree> FromProto(const oldex::v1::Tree& m) {
  std::vector<Attribute> attributes;
  for (const auto& a : m.attributes()) {
    OLDEX_ASSIGN_OR_RETURN(Attribute attribute, FromProto(a));
    attributes.push_back(std::move(attribute));
  }
  Schema schema(std::move(attributes), {m.classes().begin(), m.classes().end()});
  OLDEX_RETURN_IF_ERROR(schema.Validate());
  const std::optional<Metric> metric = ParseMetric(m.metric());
  if (!metric) return absl::InvalidArgumentError(absl::StrCat("unknown metric '", m.metric(), "'"));
  if (m.nodes_size() == 0) return absl::InvalidArgumentError("tree has no nodes");

  const auto n = static_cast<std::uint32_t>(m.nodes_size());
  std::vector<TreeNode> nodes(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    const oldex::v1::TreeNode& in = m.nodes(static_cast<int>(i));
    TreeNode& out = nodes[i];
    if (static_cast<std::size_t>(in.class_counts_size()) != schema.num_classes()) {
      return absl::InvalidArgumentError(absl::StrCat("node ", i, " has ", in.class_counts_size(),
                                                     " class counts for ", schema.num_classes(),
                                                     " classes"));
    }
    out.class_counts.assign(in.class_counts().begin(), in.class_counts().end());
    out.label = MajorityClass(out.class_counts);
    out.is_leaf = !in.has_test();
    if (out.is_leaf && in.pruned()) {
      return absl::InvalidArgumentError(absl::StrCat("node ", i, " is a leaf marked pruned"));
    }
    if (out.is_leaf) continue;
    out.pruned = in.pruned();
    const oldex::v1::Test& t = in.test();
    const auto attr = schema.AttributeIndex(t.attribute());
    if (!attr) {
      return absl::InvalidArgumentError(
          absl::StrCat("node ", i, " tests unknown attribute '", t.attribute(), "'"));
    }
    const Attribute& a = schema.attributes()[*attr];
    out.test.attribute = static_cast<std::uint32_t>(*attr);
    if (std::isnan(t.merit())) {
      return absl::InvalidArgumentError(absl::StrCat("node ", i, " has a merit that is NaN"));
    }
    out.test.merit = t.merit();
    if (t.kind_case() == oldex::v1::Test::kCut && a.kind == AttributeKind::kNumeric) {
      if (!std::isfinite(t.cut())) {
        return absl::InvalidArgumentError(
            absl::StrCat("node ", i, " has a cut that is not a finite number"));
      }
      out.test.kind = AttributeKind::kNumeric;
      out.test.cut = t.cut();
    } else if (t.kind_case() == oldex::v1::Test::kEquals && a.kind == AttributeKind::kSymbolic &&
               a.SymbolIndex(t.equals())) {
      out.test.kind = AttributeKind::kSymbolic;
      out.test.symbol = *a.SymbolIndex(t.equals());
    } else {
      return absl::InvalidArgumentError(
          absl::StrCat("node ", i, " has a test that does not fit attribute '", a.name, "'"));
    }
    if (in.left() <= i || in.right() <= i || in.left() >= n || in.right() >= n) {
      return absl::InvalidArgumentError(absl::StrCat("node ", i, " has children out of range"));
    }
    out.left = in.left();
    out.right = in.right();
  }
  // The shape: a preorder walk from the root must visit exactly 0, 1, ..., n-1.  (Children
  // have larger indices than parents, so the walk ends.)
  // Its depth is at most kMaxTreeDepth.
  std::uint32_t expected = 0;
  std::vector<std::pair<std::uint32_t, std::size_t>> stack{{0, 0}};  // (node, depth)
  while (!stack.empty()) {
    const auto [i, depth] = stack.back();
    stack.pop_back();
    if (i != expected++) return absl::InvalidArgumentError("tree nodes are not in preorder");
    if (depth > kMaxTreeDepth) {
      return absl::InvalidArgumentError(absl::StrCat(
          "node ", i, " is at depth ", depth, ", deeper than a tree may be (", kMaxTreeDepth, ")"));
    }
    if (!nodes[i].is_leaf) {
      stack.push_back({nodes[i].right, depth + 1});
      stack.push_back({nodes[i].left, depth + 1});
    }
  }
  if (expected != n) return absl::InvalidArgumentError("tree has unreachable nodes");
  return Tree(std::move(schema), *metric, std::move(nodes));
}

}  // namespace oldex::iti
