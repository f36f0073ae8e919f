// The Tree value: classification (paths, missing values), renderings, and the proto form.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "common/iti/render.h"
#include "common/iti/tree_proto.h"
#include "tests/unit/iti/testing.h"

namespace oldex::iti {
namespace {

// colour = red & size < 5 -> yes; everything else -> no.
Inducer SmallTree() {
  Schema schema({Attribute::Numeric("size"), Attribute::Symbolic("colour", {"red", "blue"})},
                {"yes", "no"});
  Inducer iti(schema);
  for (int i = 0; i < 40; ++i) {
    const double size = i % 10;
    const double colour = (i / 10) % 2;
    const ClassId label = (colour == 0 && size < 5) ? 0 : 1;
    EXPECT_TRUE(iti.Add({{size, colour}, label}).ok());
  }
  return iti;
}

TEST(Tree, ClassifyReturnsLabelCountsAndPath) {
  Inducer iti = SmallTree();
  const Tree t = iti.Snapshot();
  const Prediction p = t.Classify({{2, 0}, 0});
  EXPECT_EQ(t.schema().classes()[p.label], "yes");
  EXPECT_EQ(p.path.size(), t.depth());
  EXPECT_DOUBLE_EQ(p.probabilities[p.label], 1.0);
  EXPECT_EQ(t.Classify({{7, 0}, 0}).label, 1u);
  EXPECT_EQ(t.Classify({{2, 1}, 0}).label, 1u);
}

TEST(Tree, MissingValueFailsEveryTestAndGoesRight) {
  Inducer iti = SmallTree();
  const Tree t = iti.Snapshot();
  const Prediction p = t.Classify({{kMissing, kMissing}, 0});
  ASSERT_FALSE(t.root().is_leaf);
  ASSERT_FALSE(p.path.empty());  // not vacuous: the root's test is on the path
  for (const PathStep& s : p.path) EXPECT_FALSE(s.went_left);
  // Right at every test: the leaf at the end of the rightmost path.
  std::uint32_t at = 0;
  while (!t.nodes()[at].is_leaf) at = t.nodes()[at].right;
  EXPECT_EQ(p.label, t.nodes()[at].label);
}

TEST(Tree, TrainingWithMissingValuesRoutesThemRight) {
  Schema schema({Attribute::Numeric("x")}, {"a", "b"});
  Inducer iti(schema);
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(iti.Add({{double(i)}, i < 5 ? 0u : 1u}).ok());
  ASSERT_TRUE(iti.Add({{kMissing}, 1}).ok());
  const Tree t = iti.Snapshot();
  ASSERT_FALSE(t.root().is_leaf);
  EXPECT_EQ(t.DescribeTest(t.root().test), "x < 4.5");
  EXPECT_EQ(t.nodes()[t.root().right].class_counts, (std::vector<std::uint64_t>{0, 6}));
}

// TreeOf is the tree of `xs` built in batch, or with the instances added one at a time.
Tree TreeOf(const Schema& schema, const std::vector<Instance>& xs, bool incremental) {
  Inducer iti(schema);
  if (incremental) {
    for (const Instance& x : xs) EXPECT_TRUE(iti.Add(x).ok());
  } else {
    EXPECT_TRUE(iti.AddBatch(xs).ok());
  }
  return iti.Snapshot();
}

// Two values one ulp apart: their midpoint rounds onto the lower one, and a cut there would
// send both right and never separate them (the tree grew until the stack overflowed on vision
// data where θ2 came out as 90.0 and 90.00000000000001).  The cut is then the upper value.
TEST(Tree, AdjacentDoublesAreStillSeparated) {
  const double a = 90.0, b = std::nextafter(90.0, 100.0);
  ASSERT_EQ(a + (b - a) / 2, a);  // the rounding the rule guards against
  Schema schema({Attribute::Numeric("x")}, {"low", "high"});
  for (bool incremental : {false, true}) {
    const Tree t = TreeOf(schema, {{{a}, 0}, {{b}, 1}, {{a}, 0}, {{b}, 1}}, incremental);
    EXPECT_EQ(t.depth(), 1u);
    EXPECT_EQ(t.root().test.cut, b);
    EXPECT_EQ(t.Classify({{a}, 0}).label, 0u);
    EXPECT_EQ(t.Classify({{b}, 0}).label, 1u);
  }
}

// Values of opposite sign near the largest double: v - prev overflows, and a cut at infinity
// would send every instance left (the tree grew until the stack overflowed).  The cut is
// their midpoint computed without the overflow.
TEST(Tree, ValuesNearTheLargestDoubleGetAFiniteCut) {
  const double big = std::numeric_limits<double>::max();
  Schema schema({Attribute::Numeric("x")}, {"low", "high"});
  for (const auto& [lo, hi] : {std::pair{-big, big}, std::pair{-1e308, 1e308}}) {
    for (bool incremental : {false, true}) {
      const Tree t = TreeOf(schema, {{{hi}, 1}, {{lo}, 0}, {{hi}, 1}, {{lo}, 0}}, incremental);
      ASSERT_EQ(t.depth(), 1u) << lo << " " << incremental;
      EXPECT_EQ(t.root().test.cut, 0.0);
      EXPECT_EQ(t.Classify({{lo}, 0}).label, 0u);
      EXPECT_EQ(t.Classify({{hi}, 0}).label, 1u);
    }
  }
}

// -0.0 and +0.0 are one value (they compare equal), so the counts keep whichever came first.
// Below a zero the next value is the smallest negative double, so the midpoint rounds onto it
// and the cut is the zero itself: +0 whichever zero came first, so that the cut's bits do not
// depend on the order of the instances.
TEST(Tree, ACutAtZeroIsPositiveZeroWhateverTheOrderOfTheZeros) {
  const double tiny = -std::numeric_limits<double>::denorm_min();
  Schema schema({Attribute::Numeric("x")}, {"below", "zero"});
  for (const double first_zero : {-0.0, 0.0}) {
    for (bool incremental : {false, true}) {
      const Tree t = TreeOf(
          schema, {{{tiny}, 0}, {{first_zero}, 1}, {{-first_zero}, 1}, {{tiny}, 0}}, incremental);
      ASSERT_EQ(t.depth(), 1u);
      EXPECT_EQ(t.root().test.cut, 0.0);
      EXPECT_FALSE(std::signbit(t.root().test.cut))
          << "first zero " << first_zero << (incremental ? ", incremental" : ", batch");
    }
  }
}

// Chain is `n` instances whose class alternates along x: ITI's tree for them is a chain, one
// level per instance, with value counts at each level for every instance below it.
std::vector<Instance> Chain(int n) {
  std::vector<Instance> xs;
  for (int i = 0; i < n; ++i) xs.push_back({{double(i)}, static_cast<ClassId>(i % 2)});
  return xs;
}

// Found by an audit of unseen input: 20,000 such rows overflowed the stack (the build recurses
// once per level) after 3 GB of value counts.  The default limit stops the chain at depth 100,
// with one impure leaf there, and the tree is the same built one at a time.
TEST(Tree, AChainStopsAtTheDepthLimit) {
  Schema schema({Attribute::Numeric("x")}, {"even", "odd"});
  auto built = Inducer::BuildBatch(schema, Chain(20000));
  ASSERT_TRUE(built.ok()) << built.status();
  const Tree t = built->Snapshot();
  EXPECT_EQ(t.depth(), kDefaultMaxDepth);
  EXPECT_EQ(t.ImpureLeavesAt(kDefaultMaxDepth), 1u);
  EXPECT_EQ(t.ImpureLeavesAt(kDefaultMaxDepth - 1), 0u);  // pure above the limit
  EXPECT_LT(built->Memory().total(), std::size_t{200} << 20);
  const std::vector<Instance> xs = Chain(300);
  EXPECT_EQ(testing::Diff(TreeOf(schema, xs, /*incremental=*/true), TreeOf(schema, xs, false)), "");
  EXPECT_EQ(TreeOf(schema, xs, false).depth(), kDefaultMaxDepth);
}

TEST(Tree, ProtoRoundTripIsExactAndCanonical) {
  std::mt19937_64 rng(9);
  testing::RandomSpec spec{
      .numeric = 3, .symbolic = 2, .classes = 4, .rows = 150, .distinct = 30, .missing = 0.05};
  const Schema schema = testing::RandomSchema(spec);
  Inducer iti = testing::IncrementalBuild(schema, testing::RandomInstances(schema, spec, rng), rng);
  const Tree t = iti.Snapshot();
  ASSERT_GT(t.num_tests(), 3u);
  const oldex::v1::Tree m = ToProto(t);
  auto back = FromProto(m);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(*back, t);
  std::string a, b;
  ASSERT_TRUE(m.SerializeToString(&a));
  ASSERT_TRUE(ToProto(*back).SerializeToString(&b));
  EXPECT_EQ(a, b);
  EXPECT_EQ(ToText(*back), ToText(t));
  EXPECT_EQ(ToJson(*back), ToJson(t));
  EXPECT_EQ(ToDot(*back), ToDot(t));
}

TEST(Tree, FromProtoRejectsMalformedTrees) {
  Inducer iti = SmallTree();
  const oldex::v1::Tree good = ToProto(iti.Snapshot());
  ASSERT_TRUE(FromProto(good).ok());
  auto expect_invalid = [](oldex::v1::Tree m, const char* what) {
    auto r = FromProto(m);
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << what;
  };
  oldex::v1::Tree m = good;
  m.mutable_nodes(0)->set_left(0);
  expect_invalid(m, "self loop");
  m = good;
  m.mutable_nodes(0)->set_right(999);
  expect_invalid(m, "child out of range");
  m = good;
  m.mutable_nodes(0)->mutable_test()->set_attribute("nope");
  expect_invalid(m, "unknown attribute");
  m = good;
  m.mutable_nodes(1)->add_class_counts(3);
  expect_invalid(m, "count length");
  m = good;
  m.clear_nodes();
  expect_invalid(m, "no nodes");
  m = good;
  m.set_metric("entropy?");
  expect_invalid(m, "metric");
  m = good;
  m.add_classes("yes");
  expect_invalid(m, "duplicate class");
  m = good;
  m.mutable_nodes()->SwapElements(1, 2);
  expect_invalid(m, "not preorder");
  // Found by the fuzz target fuzz_tree_proto (tests/fuzz): a NaN cut or merit was accepted,
  // giving a tree no instance can pass and that is not equal to itself.
  int numeric = -1;  // a node with a numeric test
  for (int i = 0; i < good.nodes_size() && numeric < 0; ++i) {
    if (good.nodes(i).test().kind_case() == oldex::v1::Test::kCut) numeric = i;
  }
  ASSERT_GE(numeric, 0);
  for (double bad : {std::nan(""), HUGE_VAL, -HUGE_VAL}) {
    m = good;
    m.mutable_nodes(numeric)->mutable_test()->set_cut(bad);
    expect_invalid(m, "cut not finite");
  }
  m = good;
  m.mutable_nodes(numeric)->mutable_test()->set_merit(std::nan(""));
  expect_invalid(m, "merit NaN");
}

// Walks over a tree recurse (rendering, pruning), so a tree read from a message may be as deep
// as an inducer grows one (kMaxTreeDepth) and no deeper.
TEST(Tree, FromProtoTakesATreeAsDeepAsTheLimitAndNoDeeper) {
  Schema schema({Attribute::Numeric("x")}, {"even", "odd"});
  const std::vector<Instance> xs = Chain(static_cast<int>(kMaxTreeDepth) + 2);
  auto limited = Inducer::BuildBatch(schema, xs, {.max_depth = kMaxTreeDepth});
  ASSERT_TRUE(limited.ok());
  oldex::v1::Tree m = ToProto(limited->Snapshot());
  auto back = FromProto(m);
  ASSERT_TRUE(back.ok()) << back.status();
  ASSERT_EQ(back->depth(), kMaxTreeDepth);
  // One level more: the impure leaf at the limit, split in two.
  const int last = m.nodes_size() - 1;
  ASSERT_FALSE(m.nodes(last).has_test());
  const auto n = static_cast<std::uint32_t>(m.nodes_size());
  *m.mutable_nodes(last)->mutable_test() = m.nodes(0).test();
  m.mutable_nodes(last)->set_left(n);
  m.mutable_nodes(last)->set_right(n + 1);
  for (int side = 0; side < 2; ++side) {
    oldex::v1::TreeNode* leaf = m.add_nodes();
    leaf->add_class_counts(side == 0 ? 1 : 0);
    leaf->add_class_counts(side == 0 ? 0 : 1);
  }
  const auto deeper = FromProto(m);
  EXPECT_EQ(deeper.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(deeper.status().message().find("deeper than a tree may be (1000)"), std::string::npos)
      << deeper.status();
}

TEST(Tree, CorruptedProtoBytesNeverCrashFromProto) {
  std::mt19937_64 rng(4);
  testing::RandomSpec spec{.numeric = 2, .symbolic = 1, .classes = 3, .rows = 80, .distinct = 9};
  const Schema schema = testing::RandomSchema(spec);
  Inducer iti = testing::IncrementalBuild(schema, testing::RandomInstances(schema, spec, rng), rng);
  std::string bytes;
  ASSERT_TRUE(ToProto(iti.Snapshot()).SerializeToString(&bytes));
  int parsed = 0, accepted = 0;
  for (int trial = 0; trial < 5000; ++trial) {
    std::string b = bytes;
    for (int e = 0; e < 1 + static_cast<int>(rng() % 3); ++e) b[rng() % b.size()] = char(rng());
    oldex::v1::Tree m;
    if (!m.ParseFromString(b)) continue;
    ++parsed;
    auto t = FromProto(m);
    if (!t.ok()) {
      ASSERT_EQ(t.status().code(), absl::StatusCode::kInvalidArgument);
      continue;
    }
    ++accepted;
    // An accepted tree is usable: every node's children exist and classification ends.
    for (const TreeNode& n : t->nodes())
      ASSERT_EQ(n.class_counts.size(), t->schema().num_classes());
    t->Classify({std::vector<double>(t->schema().num_attributes(), 1.0), 0});
  }
  EXPECT_GT(parsed, 1000);
  EXPECT_GT(accepted, 10);
}

TEST(Render, DotHighlightsChosenNodes) {
  Inducer iti = SmallTree();
  const std::string dot = ToDot(iti.Snapshot(), {.title = "t", .highlight = {0}});
  EXPECT_NE(dot.find("n0 [shape=ellipse"), std::string::npos);
  EXPECT_NE(dot.find("color=red"), std::string::npos);
  EXPECT_NE(dot.find("n0 -> n1 [label=\"true\"]"), std::string::npos);
}

TEST(Inducer, BadInstancesAreRejectedAndChangeNothing) {
  Inducer iti = SmallTree();
  const Tree before = iti.Snapshot();
  EXPECT_EQ(iti.Add({{1.0}, 0}).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(iti.Add({{1.0, 0}, 7}).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(iti.Add({{std::numeric_limits<double>::infinity(), 0}, 0}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(iti.Add({{1.0, 5}, 0}).status().code(), absl::StatusCode::kInvalidArgument);
  std::vector<Instance> batch = {{{1.0, 0}, 0}, {{1.0, 0.5}, 0}};
  EXPECT_EQ(iti.AddBatch(batch).status().code(), absl::StatusCode::kInvalidArgument);
  const InstanceId missing_id = 12345;
  EXPECT_EQ(iti.RemoveBatch(std::span(&missing_id, 1)).code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(iti.RemoveAttribute("nope").code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(iti.AddAttribute(Attribute::Numeric("size")).code(), absl::StatusCode::kAlreadyExists);
  EXPECT_EQ(iti.Snapshot(), before);
  EXPECT_EQ(iti.num_instances(), 40u);
}

// Attributes added together are the attributes added one by one; a list with a name that exists,
// a name twice or an empty name adds none of them.
TEST(Inducer, AddAttributesIsAddAttributeForEach) {
  Schema schema({Attribute::Numeric("size")}, {"a", "b"});
  Inducer one_by_one(schema), together(schema);
  for (Inducer* iti : {&one_by_one, &together}) {
    ASSERT_TRUE(iti->AddBatch(std::vector<Instance>{{{1.0}, 0}, {{2.0}, 1}}).ok());
  }
  const std::vector<Attribute> added = {Attribute::Numeric("w"), Attribute::Symbolic("c", {"x"}),
                                        Attribute::Numeric("d")};
  for (const Attribute& a : added) ASSERT_TRUE(one_by_one.AddAttribute(a).ok());
  ASSERT_TRUE(together.AddAttributes(added).ok());
  EXPECT_EQ(together.schema().attributes(), one_by_one.schema().attributes());
  EXPECT_EQ(together.Snapshot(), one_by_one.Snapshot());
  // The new attributes are missing in the stored instances and take values from now on.
  ASSERT_TRUE(together.Add({{3.0, 5.0, 0, 1.0}, 0}).ok());
  ASSERT_TRUE(one_by_one.Add({{3.0, 5.0, 0, 1.0}, 0}).ok());
  EXPECT_EQ(together.Snapshot(), one_by_one.Snapshot());

  const std::vector<Attribute> before = together.schema().attributes();
  EXPECT_EQ(together.AddAttributes({Attribute::Numeric("new"), Attribute::Numeric("w")}).code(),
            absl::StatusCode::kAlreadyExists);
  EXPECT_EQ(together.AddAttributes({Attribute::Numeric("p"), Attribute::Numeric("p")}).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(together.AddAttributes({Attribute::Numeric("q"), Attribute::Numeric("")}).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(together.schema().attributes(), before);
  EXPECT_TRUE(together.AddAttributes({}).ok());
}

// UniformSchema has `attributes` numeric attributes x0, x1, ... and the classes low and high;
// UniformInstances draws n instances of it uniform on [0, 1), labelled by label(x0, u) for a
// uniform u of their own.
Schema UniformSchema(int attributes) {
  std::vector<Attribute> schema_attributes;
  for (int a = 0; a < attributes; ++a) {
    schema_attributes.push_back(Attribute::Numeric("x" + std::to_string(a)));
  }
  return Schema(schema_attributes, {"low", "high"});
}

template <typename Label>
std::vector<Instance> UniformInstances(int attributes, int n, std::uint64_t seed, Label label) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Instance> xs;
  for (int i = 0; i < n; ++i) {
    Instance x;
    for (int a = 0; a < attributes; ++a) x.values.push_back(u(rng));
    x.label = label(x.values[0], u(rng));
    xs.push_back(std::move(x));
  }
  return xs;
}

// A tree built in batch keeps no sorted lists at its pure leaves: its node records hold the
// leaves' instance ids (4 bytes each) and little more, not 4 bytes per instance per attribute.
TEST(Inducer, ATreeBuiltInBatchKeepsNoSortedListsAtItsPureLeaves) {
  const int attributes = 8, n = 4000;
  const Schema schema = UniformSchema(attributes);
  // One test, two pure leaves.
  const std::vector<Instance> xs =
      UniformInstances(attributes, n, 5, [](double x0, double) { return x0 < 0.5 ? 0 : 1; });
  auto iti = Inducer::BuildBatch(schema, xs);
  ASSERT_TRUE(iti.ok()) << iti.status();
  ASSERT_EQ(iti->Snapshot().num_tests(), 1u);
  const std::size_t lists = std::size_t{n} * attributes * sizeof(InstanceId);
  EXPECT_LT(iti->Memory().nodes, lists / 4) << "the leaves kept sorted lists";
  EXPECT_GE(iti->Memory().nodes, std::size_t{n} * sizeof(InstanceId)) << "and their instances";
}

// A subtree grown or rebuilt while streaming keeps the sorted lists of its large pure leaves,
// which take part in the rebuilds above them, and none at its small ones (incremental_tree.h,
// PureLeaves).  Here the first batch into an empty tree grows the root leaf into one pure leaf
// of ~2,000 instances and, where a tenth of the labels are noise, many leaves of a few.
TEST(Inducer, AGrownSubtreeKeepsSortedListsAtItsLargePureLeavesOnly) {
  const int attributes = 8, n = 4000;
  const Schema schema = UniformSchema(attributes);
  // One pure side, and one of mostly one class.
  const std::vector<Instance> xs = UniformInstances(
      attributes, n, 7, [](double x0, double u) { return x0 < 0.5 || u < 0.9 ? 0 : 1; });
  const auto noisy = static_cast<std::size_t>(
      std::count_if(xs.begin(), xs.end(), [](const Instance& x) { return x.values[0] >= 0.5; }));
  Inducer iti(schema);
  ASSERT_TRUE(iti.AddBatch(xs).ok());
  auto batch = Inducer::BuildBatch(schema, xs);
  ASSERT_TRUE(batch.ok()) << batch.status();
  ASSERT_EQ(testing::Diff(batch->Snapshot(), iti.Snapshot()), "");
  // The tree built in batch is the same tree without lists at any pure leaf.  The bounds hold
  // for this seed's tree, whose noisy side has no pure leaf of 64 instances or more (such a
  // leaf would keep its lists by design).
  const std::size_t lists = iti.Memory().nodes - batch->Memory().nodes;
  const std::size_t per_instance = attributes * sizeof(InstanceId);
  EXPECT_GE(lists, (n - noisy) * per_instance) << "the large leaf kept no lists";
  EXPECT_LT(lists, (n - noisy) * per_instance + noisy * per_instance / 4)
      << "the small leaves kept theirs";
}

TEST(Inducer, NewClassesAndSymbolsCanArriveOnline) {
  Inducer iti = SmallTree();
  const Tree before = iti.Snapshot();
  ASSERT_TRUE(iti.AddClass("maybe").ok());
  ASSERT_TRUE(iti.AddSymbol("colour", "green").ok());
  EXPECT_EQ(ToText(iti.Snapshot()).size(),
            ToText(before).size() + 2 * iti.Snapshot().nodes().size());
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(iti.Add({{double(i), 2}, 2}).ok());
  const Tree t = iti.Snapshot();
  EXPECT_EQ(t.schema().classes()[t.Classify({{3, 2}, 0}).label], "maybe");
  auto batch = Inducer::BuildBatch(t.schema(), [&] {
    std::vector<Instance> all;
    for (InstanceId id : iti.StoredIds()) all.push_back(*iti.Stored(id));
    return all;
  }());
  ASSERT_TRUE(batch.ok());
  EXPECT_EQ(testing::Diff(batch->Snapshot(), t), "");
}

}  // namespace
}  // namespace oldex::iti
