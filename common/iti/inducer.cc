#include "common/iti/inducer.h"

#include <algorithm>
#include <cassert>
#include <set>
#include <string_view>

#include "absl/strings/str_cat.h"
#include "common/iti/incremental_tree.h"
#include "common/util/status_macros.h"

namespace oldex::iti {

using internal::IncrementalTree;
using internal::Node;

Inducer::Inducer(Schema schema, InducerOptions options)
    : schema_(std::move(schema)),
      options_(options),
      tree_(std::make_unique<IncrementalTree>(schema_.num_classes(), options.metric,
                                              options.restructure, options.max_depth)) {
  assert(options.max_depth <= kMaxTreeDepth);
  for (const Attribute& a : schema_.attributes()) tree_->AddSlot(a);
}

Inducer::~Inducer() = default;
Inducer::Inducer(Inducer&&) noexcept = default;
Inducer& Inducer::operator=(Inducer&&) noexcept = default;

Inducer Inducer::Clone() const {
  Inducer copy(Schema(), options_);
  copy.schema_ = schema_;
  copy.tree_ = std::make_unique<IncrementalTree>(*tree_);
  return copy;
}

absl::StatusOr<Inducer> Inducer::BuildBatch(Schema schema, std::span<const Instance> instances,
                                            InducerOptions options) {
  OLDEX_RETURN_IF_ERROR(schema.Validate());
  Inducer iti(std::move(schema), options);
  for (const Instance& x : instances) OLDEX_RETURN_IF_ERROR(ValidateInstance(iti.schema_, x));
  for (const Instance& x : instances) {
    // Before Rebuild() the tree is an empty leaf collecting every instance.
    iti.tree_->Insert(x.values, x.label);
  }
  iti.tree_->Rebuild();
  return iti;
}

std::size_t Inducer::num_instances() const { return tree_->store().size(); }

namespace {

// Values by slot from values by active attribute.
std::vector<double> SlotValues(const IncrementalTree& tree, const std::vector<double>& values) {
  std::vector<double> out(tree.slots().size(), kMissing);
  std::size_t i = 0;
  for (std::size_t s = 0; s < out.size(); ++s) {
    if (tree.slots()[s].active) out[s] = values[i++];
  }
  return out;
}

}  // namespace

absl::StatusOr<InstanceId> Inducer::Add(const Instance& x) {
  OLDEX_RETURN_IF_ERROR(ValidateInstance(schema_, x));
  const InstanceId id = tree_->Insert(SlotValues(*tree_, x.values), x.label);
  if (!options_.lazy) tree_->EnsureBest();
  return id;
}

absl::StatusOr<std::vector<InstanceId>> Inducer::AddBatch(std::span<const Instance> xs) {
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const absl::Status s = ValidateInstance(schema_, xs[i]);
    if (!s.ok()) {
      return absl::Status(s.code(), absl::StrCat("instance ", i, " of the batch: ", s.message()));
    }
  }
  std::vector<std::vector<double>> values;
  std::vector<ClassId> labels;
  values.reserve(xs.size());
  labels.reserve(xs.size());
  for (const Instance& x : xs) {
    values.push_back(SlotValues(*tree_, x.values));
    labels.push_back(x.label);
  }
  std::vector<InstanceId> ids = tree_->InsertBatch(values, labels);
  if (!options_.lazy) tree_->EnsureBest();
  return ids;
}

absl::Status Inducer::RemoveBatch(std::span<const InstanceId> ids) {
  std::vector<InstanceId> sorted(ids.begin(), ids.end());
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    if (!tree_->store().Contains(sorted[i]) || (i > 0 && sorted[i] == sorted[i - 1])) {
      return absl::NotFoundError(absl::StrCat("instance ", sorted[i], " is not stored"));
    }
  }
  for (InstanceId id : ids) tree_->Erase(id);
  if (!options_.lazy) tree_->EnsureBest();
  return absl::OkStatus();
}

absl::StatusOr<Instance> Inducer::Stored(InstanceId id) const {
  if (!tree_->store().Contains(id)) {
    return absl::NotFoundError(absl::StrCat("instance ", id, " is not stored"));
  }
  Instance x;
  x.label = tree_->store().Label(id);
  for (std::uint32_t s = 0; s < tree_->slots().size(); ++s) {
    if (tree_->slots()[s].active) x.values.push_back(tree_->store().Value(s, id));
  }
  return x;
}

std::vector<InstanceId> Inducer::StoredIds() const {
  std::vector<InstanceId> ids;
  for (InstanceId id = 0; id < tree_->store().capacity(); ++id) {
    if (tree_->store().Contains(id)) ids.push_back(id);
  }
  return ids;
}

void Inducer::ReadySchema() {
  std::vector<Attribute> attributes;
  for (const auto& slot : tree_->slots()) {
    if (slot.active) attributes.push_back(slot.attribute);
  }
  schema_ = Schema(std::move(attributes), schema_.classes());
}

absl::Status Inducer::RemoveAttribute(std::string_view name) {
  for (std::uint32_t s = 0; s < tree_->slots().size(); ++s) {
    const auto& slot = tree_->slots()[s];
    if (slot.active && slot.attribute.name == name) {
      tree_->DeactivateSlot(s);
      ReadySchema();
      return absl::OkStatus();
    }
  }
  return absl::NotFoundError(absl::StrCat("no attribute '", std::string(name), "'"));
}

absl::Status Inducer::AddAttribute(Attribute attribute) {
  std::vector<Attribute> one;
  one.push_back(std::move(attribute));
  return AddAttributes(std::move(one));
}

absl::Status Inducer::AddAttributes(std::vector<Attribute> attributes) {
  std::set<std::string_view> names;
  for (const Attribute& a : attributes) {
    if (a.name.empty()) return absl::InvalidArgumentError("attribute with an empty name");
    if (schema_.AttributeIndex(a.name)) {
      return absl::AlreadyExistsError(absl::StrCat("attribute '", a.name, "' exists"));
    }
    if (!names.insert(a.name).second) {
      return absl::InvalidArgumentError(absl::StrCat("attribute '", a.name, "' is given twice"));
    }
  }
  if (attributes.empty()) return absl::OkStatus();
  for (const Attribute& a : attributes) tree_->AddSlot(a);
  ReadySchema();
  return absl::OkStatus();
}

absl::StatusOr<ClassId> Inducer::AddClass(std::string name) {
  if (name.empty()) return absl::InvalidArgumentError("class with an empty name");
  if (schema_.ClassIndex(name)) {
    return absl::AlreadyExistsError(absl::StrCat("class '", name, "' exists"));
  }
  tree_->AddClass();
  return schema_.AddClass(std::move(name));
}

absl::StatusOr<std::uint32_t> Inducer::AddSymbol(std::string_view attribute, std::string symbol) {
  const auto index = schema_.AttributeIndex(attribute);
  if (!index)
    return absl::NotFoundError(absl::StrCat("no attribute '", std::string(attribute), "'"));
  const Attribute& a = schema_.attributes()[*index];
  if (a.kind != AttributeKind::kSymbolic) {
    return absl::FailedPreconditionError(
        absl::StrCat("attribute '", std::string(attribute), "' is numeric"));
  }
  if (a.SymbolIndex(symbol)) {
    return absl::AlreadyExistsError(absl::StrCat("symbol '", symbol, "' exists"));
  }
  for (std::uint32_t s = 0; s < tree_->slots().size(); ++s) {
    if (tree_->slots()[s].active && tree_->slots()[s].attribute.name == attribute) {
      tree_->AddSymbol(s, symbol);
    }
  }
  return schema_.AddSymbol(*index, std::move(symbol));
}

void Inducer::Restructure() {
  if (tree_->stale()) tree_->EnsureBest();
}

Tree Inducer::Snapshot() {
  Restructure();
  // Slot -> index among the active attributes.
  std::vector<std::uint32_t> index(tree_->slots().size(), 0);
  std::uint32_t next = 0;
  for (std::size_t s = 0; s < index.size(); ++s) {
    if (tree_->slots()[s].active) index[s] = next++;
  }
  std::vector<TreeNode> nodes;
  // Preorder with an explicit stack; children's indices are patched when they are emitted.
  struct Item {
    const Node* node;
    std::int64_t parent;
    bool is_left;
  };
  std::vector<Item> todo{{&tree_->root(), -1, false}};
  while (!todo.empty()) {
    const Item item = todo.back();
    todo.pop_back();
    const auto at = static_cast<std::uint32_t>(nodes.size());
    if (item.parent >= 0) {
      (item.is_left ? nodes[item.parent].left : nodes[item.parent].right) = at;
    }
    TreeNode out;
    out.class_counts.assign(item.node->counts.begin(), item.node->counts.end());
    out.label = MajorityClass(out.class_counts);
    out.is_leaf = item.node->leaf;
    if (!out.is_leaf) {
      out.test = item.node->test;
      out.test.attribute = index[item.node->test.attribute];
      todo.push_back({item.node->right.get(), at, false});
      todo.push_back({item.node->left.get(), at, true});
    }
    nodes.push_back(std::move(out));
  }
  return Tree(schema_, options_.metric, std::move(nodes));
}

MemoryUsage Inducer::Memory() const { return tree_->Memory(); }

const RestructureCounts& Inducer::Counts() const { return tree_->counts(); }

std::string_view RestructureName(Restructure r) {
  switch (r) {
    case Restructure::kAdaptive:
      return "adaptive";
    case Restructure::kRebuild:
      return "rebuild";
    case Restructure::kTranspose:
      return "transpose";
  }
  return "rebuild";
}

std::optional<Restructure> ParseRestructure(std::string_view name) {
  for (Restructure r : {Restructure::kAdaptive, Restructure::kRebuild, Restructure::kTranspose}) {
    if (RestructureName(r) == name) return r;
  }
  return std::nullopt;
}

}  // namespace oldex::iti
