// ITI's defining property: the incrementally restructured tree is the batch tree, whatever
// the order of the data, the chunking, the mode, removals, or schema changes in between.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numeric>
#include <random>
#include <tuple>

#include "common/iti/prune.h"
#include "common/iti/render.h"
#include "tests/unit/iti/testing.h"

namespace oldex::iti {
namespace {

using testing::Diff;
using testing::IncrementalBuild;
using testing::RandomInstances;
using testing::RandomSchema;
using testing::RandomSpec;

Tree Batch(const Schema& schema, const std::vector<Instance>& xs, InducerOptions o = {}) {
  auto iti = Inducer::BuildBatch(schema, xs, o);
  EXPECT_TRUE(iti.ok()) << iti.status();
  return iti->Snapshot();
}

// RemoveAndCheck takes the instances of `xs` (stored as ids 0, 1, … in that order) for which
// `out(i)` holds out of `iti` in one RemoveBatch, and checks that the tree is then the batch
// tree of the others.
void RemoveAndCheck(Inducer& iti, const Schema& schema, const std::vector<Instance>& xs,
                    const InducerOptions& o, const std::function<bool(std::size_t)>& out) {
  std::vector<InstanceId> drop;
  std::vector<Instance> rest;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    if (out(i)) {
      drop.push_back(static_cast<InstanceId>(i));
    } else {
      rest.push_back(xs[i]);
    }
  }
  ASSERT_TRUE(iti.RemoveBatch(drop).ok());
  ASSERT_EQ(Diff(iti.Snapshot(), Batch(schema, rest, o)), "") << "after the removals";
}

// The specs cover: numeric only, symbolic only, mixed, missing values, 2..12 classes,
// many duplicate values (distinct = 3) and near-unique values (distinct = 1000).
std::vector<RandomSpec> Specs() {
  std::vector<RandomSpec> specs;
  specs.push_back({.numeric = 3, .classes = 2, .rows = 80, .distinct = 6});
  specs.push_back({.numeric = 4, .classes = 5, .rows = 120, .distinct = 1000, .noise = 0.1});
  specs.push_back({.numeric = 0, .symbolic = 3, .classes = 3, .rows = 90});
  specs.push_back({.numeric = 2, .symbolic = 2, .classes = 4, .rows = 100, .distinct = 9});
  specs.push_back({.numeric = 3, .classes = 3, .rows = 100, .distinct = 12, .missing = 0.15});
  specs.push_back({.numeric = 2,
                   .symbolic = 1,
                   .classes = 12,
                   .rows = 150,
                   .distinct = 40,
                   .missing = 0.05,
                   .noise = 0.3});
  specs.push_back({.numeric = 5, .classes = 2, .rows = 60, .distinct = 3, .noise = 0.5});
  return specs;
}

// NoisyStream: 1,200 rows, long and noisy enough that new tests appear deep and near the root.
RandomSpec NoisyStream() {
  return {.numeric = 4,
          .symbolic = 2,
          .classes = 3,
          .rows = 1200,
          .distinct = 300,
          .missing = 0.05,
          .noise = 0.3};
}

// Every property holds for every metric and every way of restructuring (inducer.h).
class Exactness : public ::testing::TestWithParam<std::tuple<Metric, Restructure>> {
 protected:
  static InducerOptions Options() {
    return {.metric = std::get<0>(GetParam()), .restructure = std::get<1>(GetParam())};
  }
};

TEST_P(Exactness, IncrementalEqualsBatchForAnyOrder) {
  int trees_with_tests = 0;
  for (const RandomSpec& spec : Specs()) {
    const Schema schema = RandomSchema(spec);
    for (std::uint64_t seed = 1; seed <= 12; ++seed) {
      std::mt19937_64 rng(seed * 7919 + static_cast<std::uint64_t>(spec.classes));
      const std::vector<Instance> xs = RandomInstances(schema, spec, rng);
      InducerOptions o = Options();
      const Tree batch = Batch(schema, xs, o);
      trees_with_tests += batch.num_tests() > 2;
      Inducer eager = IncrementalBuild(schema, xs, rng, o);
      ASSERT_EQ(Diff(eager.Snapshot(), batch), "") << "seed " << seed;
      o.lazy = true;
      Inducer lazy = IncrementalBuild(schema, xs, rng, o);
      ASSERT_EQ(Diff(lazy.Snapshot(), batch), "") << "lazy, seed " << seed;
    }
  }
  // The data must be rich enough that the property says something.
  EXPECT_GT(trees_with_tests, 60);
}

TEST_P(Exactness, RemovingTheLastChunkRestoresTheTreeBeforeIt) {
  for (const RandomSpec& spec : Specs()) {
    const Schema schema = RandomSchema(spec);
    for (std::uint64_t seed = 1; seed <= 6; ++seed) {
      std::mt19937_64 rng(seed);
      std::vector<Instance> xs = RandomInstances(schema, spec, rng);
      const std::size_t keep = xs.size() * 2 / 3;
      Inducer iti(schema, Options());
      ASSERT_TRUE(iti.AddBatch(std::span(xs).first(keep)).ok());
      const Tree before = iti.Snapshot();
      auto ids = iti.AddBatch(std::span(xs).subspan(keep));
      ASSERT_TRUE(ids.ok());
      ASSERT_TRUE(iti.RemoveBatch(*ids).ok());
      ASSERT_EQ(Diff(iti.Snapshot(), before), "") << "seed " << seed;
      EXPECT_EQ(iti.num_instances(), keep);
    }
  }
}

TEST_P(Exactness, RemovingInstancesGivesTheBatchTreeOfTheRest) {
  const RandomSpec spec{
      .numeric = 3, .symbolic = 1, .classes = 3, .rows = 120, .distinct = 10, .missing = 0.1};
  const Schema schema = RandomSchema(spec);
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    std::mt19937_64 rng(seed);
    const std::vector<Instance> xs = RandomInstances(schema, spec, rng);
    Inducer iti(schema, Options());
    auto ids = iti.AddBatch(xs);
    ASSERT_TRUE(ids.ok());
    std::vector<InstanceId> drop;
    std::vector<Instance> rest;
    for (std::size_t i = 0; i < xs.size(); ++i) {
      if (rng() % 3 == 0) {
        drop.push_back((*ids)[i]);
      } else {
        rest.push_back(xs[i]);
      }
    }
    ASSERT_TRUE(iti.RemoveBatch(drop).ok());
    ASSERT_EQ(Diff(iti.Snapshot(), Batch(schema, rest, Options())), "");
  }
}

TEST_P(Exactness, RemovingAnAttributeGivesTheTreeBuiltWithoutIt) {
  for (const RandomSpec& spec : Specs()) {
    const Schema schema = RandomSchema(spec);
    if (schema.num_attributes() < 2) continue;
    for (std::uint64_t seed = 1; seed <= 6; ++seed) {
      std::mt19937_64 rng(seed);
      const std::vector<Instance> xs = RandomInstances(schema, spec, rng);
      Inducer iti = IncrementalBuild(schema, xs, rng, Options());
      // Remove the attribute the root tests (the hardest case), if any; else the first.
      const Tree full = iti.Snapshot();
      const std::size_t gone = full.root().is_leaf ? 0 : full.root().test.attribute;
      const std::string name = schema.attributes()[gone].name;
      ASSERT_TRUE(iti.RemoveAttribute(name).ok());

      std::vector<Attribute> attrs = schema.attributes();
      attrs.erase(attrs.begin() + static_cast<std::ptrdiff_t>(gone));
      const Schema reduced(attrs, schema.classes());
      std::vector<Instance> rx = xs;
      for (Instance& x : rx) x.values.erase(x.values.begin() + static_cast<std::ptrdiff_t>(gone));
      const Tree expected = Batch(reduced, rx, Options());
      ASSERT_EQ(Diff(iti.Snapshot(), expected), "") << "removed " << name << ", seed " << seed;
      for (const std::string& tested : iti.Snapshot().TestedAttributes()) EXPECT_NE(tested, name);

      // Training goes on under the reduced schema, still exact.
      std::vector<Instance> more = RandomInstances(schema, spec, rng);
      for (Instance& x : more) x.values.erase(x.values.begin() + static_cast<std::ptrdiff_t>(gone));
      ASSERT_TRUE(iti.AddBatch(more).ok());
      rx.insert(rx.end(), more.begin(), more.end());
      ASSERT_EQ(Diff(iti.Snapshot(), Batch(reduced, rx, Options())), "");
    }
  }
}

TEST_P(Exactness, AddingAnAttributeKeepsTheTreeAndLearnsFromIt) {
  const RandomSpec spec{.numeric = 2, .classes = 3, .rows = 100, .distinct = 10};
  const Schema schema = RandomSchema(spec);
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    std::mt19937_64 rng(seed);
    const std::vector<Instance> xs = RandomInstances(schema, spec, rng);
    Inducer iti = IncrementalBuild(schema, xs, rng, Options());
    const Tree before = iti.Snapshot();
    ASSERT_TRUE(iti.AddAttribute(Attribute::Numeric("extra")).ok());
    // Old instances have it missing: the same tests, now under a wider schema.
    EXPECT_EQ(ToText(iti.Snapshot()), ToText(before));

    std::vector<Attribute> attrs = schema.attributes();
    attrs.push_back(Attribute::Numeric("extra"));
    const Schema wider(attrs, schema.classes());
    std::vector<Instance> all = xs;
    for (Instance& x : all) x.values.push_back(kMissing);
    // New data whose label the new attribute predicts perfectly.
    std::vector<Instance> more;
    for (int i = 0; i < 60; ++i) {
      Instance x;
      x.values = {static_cast<double>(rng() % 5), static_cast<double>(rng() % 5),
                  static_cast<double>(i % 3) * 10 + static_cast<double>(rng() % 3)};
      x.label = static_cast<ClassId>(i % 3);
      more.push_back(x);
    }
    ASSERT_TRUE(iti.AddBatch(more).ok());
    all.insert(all.end(), more.begin(), more.end());
    const Tree expected = Batch(wider, all, Options());
    ASSERT_EQ(Diff(iti.Snapshot(), expected), "") << "seed " << seed;
    const auto tested = expected.TestedAttributes();
    EXPECT_NE(std::find(tested.begin(), tested.end(), "extra"), tested.end());
  }
}

TEST_P(Exactness, CloneIsIndependent) {
  const RandomSpec spec{.numeric = 3, .classes = 3, .rows = 80, .distinct = 10};
  const Schema schema = RandomSchema(spec);
  std::mt19937_64 rng(5);
  const auto xs = RandomInstances(schema, spec, rng);
  Inducer a = IncrementalBuild(schema, xs, rng, Options());
  const Tree before = a.Snapshot();
  Inducer b = a.Clone();
  ASSERT_TRUE(b.AddBatch(RandomInstances(schema, spec, rng)).ok());
  EXPECT_EQ(Diff(a.Snapshot(), before), "");
  EXPECT_NE(b.Snapshot(), before);
}

// A stream long and noisy enough that new tests appear deep and near the root, iteration after
// iteration: every restructuring path runs (the counts show it) and each must give the batch
// tree of the instances so far, with numeric and symbolic attributes and missing values.
TEST_P(Exactness, EveryIterationOfANoisyStreamGivesTheBatchTree) {
  const RandomSpec spec = NoisyStream();
  const Schema schema = RandomSchema(spec);
  std::mt19937_64 rng(17);
  const std::vector<Instance> xs = RandomInstances(schema, spec, rng);
  Inducer iti(schema, Options());
  const std::size_t chunk = 100;
  for (std::size_t at = 0; at < xs.size(); at += chunk) {
    ASSERT_TRUE(iti.AddBatch(std::span(xs).subspan(at, std::min(chunk, xs.size() - at))).ok());
    if ((at / chunk) % 4 != 3) continue;  // a batch build every fourth iteration keeps it quick
    const std::vector<Instance> so_far(
        xs.begin(), xs.begin() + static_cast<std::ptrdiff_t>(std::min(at + chunk, xs.size())));
    const Tree batch = Batch(schema, so_far, Options());
    const Tree tree = iti.Snapshot();
    ASSERT_EQ(Diff(tree, batch), "") << "after " << so_far.size();
    // The pruned view is a function of the tree, so it agrees too.
    ASSERT_EQ(VirtuallyPrune(tree), VirtuallyPrune(batch)) << "after " << so_far.size();
  }
  const RestructureCounts& c = iti.Counts();
  switch (std::get<1>(GetParam())) {
    case Restructure::kTranspose:
      EXPECT_GT(c.transpositions, 0u);
      EXPECT_EQ(c.rebuilds, 0u);
      EXPECT_EQ(c.small_rebuilds, 0u);  // ITI's rule keeps statistics at every node
      EXPECT_EQ(c.reused_subtrees, 0u);
      break;
    case Restructure::kRebuild:
      EXPECT_EQ(c.transpositions, 0u);
      EXPECT_GT(c.rebuilds, 0u);
      EXPECT_GT(c.small_rebuilds, 0u);   // subtrees under kMinStatistics, built anew
      EXPECT_GT(c.reused_subtrees, 0u);  // parts of rebuilt subtrees that kept their instances
      break;
    case Restructure::kAdaptive:  // tries that paid, tries abandoned, and rebuilds after them
      EXPECT_GT(c.transpositions, 0u);
      EXPECT_GT(c.abandoned_transpositions, 0u);
      EXPECT_GT(c.rebuilds, c.abandoned_transpositions);
      EXPECT_GT(c.small_rebuilds, 0u);
      EXPECT_GT(c.reused_subtrees, 0u);
      break;
  }
}

// With a depth limit the tree is still the batch tree with the same limit, at every iteration
// and after removals: leaves at the limit stay impure, subtrees that a new test rebuilds or
// pulls up from below stop at it, and a node a transposition pushes past it is collapsed.
TEST_P(Exactness, ADepthLimitGivesTheBatchTreeWithTheSameLimit) {
  const RandomSpec spec = NoisyStream();
  const Schema schema = RandomSchema(spec);
  std::mt19937_64 rng(31);
  const std::vector<Instance> xs = RandomInstances(schema, spec, rng);
  InducerOptions o = Options();
  o.max_depth = 4;
  ASSERT_GT(Batch(schema, xs, Options()).depth(), 6u);  // the limit binds
  Inducer iti(schema, o);
  const std::size_t chunk = 100;
  for (std::size_t at = 0; at < xs.size(); at += chunk) {
    ASSERT_TRUE(iti.AddBatch(std::span(xs).subspan(at, std::min(chunk, xs.size() - at))).ok());
    if ((at / chunk) % 3 != 2) continue;
    const std::vector<Instance> so_far(
        xs.begin(), xs.begin() + static_cast<std::ptrdiff_t>(std::min(at + chunk, xs.size())));
    ASSERT_EQ(Diff(iti.Snapshot(), Batch(schema, so_far, o)), "") << "after " << so_far.size();
  }
  const Tree full = iti.Snapshot();
  EXPECT_EQ(full.depth(), 4u);
  // ImpureLeavesAt against a count of its own: the leaves at depth 4 with two classes or more.
  std::vector<std::size_t> depth(full.nodes().size(), 0);
  std::size_t impure_at_limit = 0, impure_above = 0;
  for (std::size_t i = 0; i < full.nodes().size(); ++i) {
    const TreeNode& n = full.nodes()[i];
    if (!n.is_leaf) {
      depth[n.left] = depth[n.right] = depth[i] + 1;
      continue;
    }
    const auto classes = std::count_if(n.class_counts.begin(), n.class_counts.end(),
                                       [](std::uint64_t c) { return c > 0; });
    if (classes > 1) ++(depth[i] == 4 ? impure_at_limit : impure_above);
  }
  EXPECT_GT(impure_at_limit, 0u);
  EXPECT_EQ(full.ImpureLeavesAt(4), impure_at_limit);
  EXPECT_EQ(full.ImpureLeavesAt(3), 0u) << impure_above << " impure leaves above the limit";
  // A clone keeps the limit: more instances into it give the batch tree with the limit.
  Inducer copy = iti.Clone();
  std::mt19937_64 more_rng(37);
  const std::vector<Instance> more = RandomInstances(schema, spec, more_rng);
  ASSERT_TRUE(copy.AddBatch(more).ok());
  std::vector<Instance> all = xs;
  all.insert(all.end(), more.begin(), more.end());
  ASSERT_EQ(Diff(copy.Snapshot(), Batch(schema, all, o)), "") << "the clone";
  ASSERT_NO_FATAL_FAILURE(
      RemoveAndCheck(iti, schema, xs, o, [](std::size_t i) { return i % 3 == 0; }));
  // The limit was met on the way that is not a rebuild: transpositions with kTranspose (the
  // transposition code is the one kAdaptive runs, and kTranspose covers it for every metric);
  // with kAdaptive, test swaps may take the transpositions' place (they do for gain-ratio).
  const RestructureCounts& c = iti.Counts();
  if (std::get<1>(GetParam()) == Restructure::kTranspose) {
    EXPECT_GT(c.transpositions, 0u);
  }
  if (std::get<1>(GetParam()) == Restructure::kAdaptive) {
    EXPECT_GT(c.transpositions + c.test_swaps, 0u);
  }
}

// A rebuilt subtree takes over the parts of the old one whose instances a new node has
// (incremental_tree.h, Reuse), at whatever depth they land.  Here S (160 instances with b, c
// and d 0, a chain of seven tests on z) sits at depth 1 under a test on c; 400 new instances move
// the root's test to d and put S at depth 3, under d and b.  Taking out those 400 puts it back,
// and the part of S below its first test (140 instances) moves from depth 4 to depth 2.  A part
// is refused where the depth limit would cut it at its new depth or had cut it at its old one;
// at every limit the tree must be the batch tree.
TEST(ReusedParts, MeetTheDepthLimitAtTheirNewDepth) {
  const Schema schema({Attribute::Numeric("b"), Attribute::Numeric("c"), Attribute::Numeric("d"),
                       Attribute::Numeric("z")},
                      {"x", "y"});
  std::vector<Instance> first, second;
  auto add = [](std::vector<Instance>& v, int n, double b, double c, double d, ClassId label) {
    for (int i = 0; i < n; ++i) v.push_back({{b, c, d, 10}, label});
  };
  for (int i = 0; i < 160; ++i)
    first.push_back({{0, 0, 0, static_cast<double>(i % 8)}, ClassId(i % 2)});
  add(first, 300, 0, 1, 1, 1);
  add(second, 200, 0, 1, 0, 0);
  add(second, 200, 1, 1, 0, 1);
  std::vector<Instance> all = first;
  all.insert(all.end(), second.begin(), second.end());
  std::vector<InstanceId> second_ids(second.size());
  std::iota(second_ids.begin(), second_ids.end(), static_cast<InstanceId>(first.size()));
  ASSERT_EQ(Batch(schema, first).depth(), 8u);
  ASSERT_EQ(Batch(schema, all).depth(), 10u);
  // S (height 7) fits at depth 3 under limits of 10 or more; under 9 it fits at depth 1 only, so
  // the forward step must refuse it; under 5 to 8 it meets the limit at depth 1 already.  Back,
  // under 5 to 7, the limit had cut the 140-instance part at depth 4, and it must grow again.
  for (std::uint32_t limit : {5u, 6u, 7u, 8u, 9u, 10u, 100u}) {
    const InducerOptions o{.restructure = Restructure::kRebuild, .max_depth = limit};
    Inducer iti(schema, o);
    ASSERT_TRUE(iti.AddBatch(first).ok());
    ASSERT_TRUE(iti.AddBatch(second).ok());
    ASSERT_EQ(Diff(iti.Snapshot(), Batch(schema, all, o)), "") << "limit " << limit;
    EXPECT_EQ(iti.Counts().reused_subtrees, limit >= 10 ? 1u : 0u) << "limit " << limit;
    const std::uint64_t reused = iti.Counts().reused_subtrees;
    ASSERT_TRUE(iti.RemoveBatch(second_ids).ok());
    ASSERT_EQ(Diff(iti.Snapshot(), Batch(schema, first, o)), "") << "back, limit " << limit;
    if (limit <= 7) {
      EXPECT_EQ(iti.Counts().reused_subtrees, reused) << "back, limit " << limit;
    }
    if (limit == 100) {
      EXPECT_EQ(iti.Counts().reused_subtrees, reused + 1) << "back";
    }
  }
}

// StreamAfterBatch builds half of `xs` in batch, streams the rest in chunks of `chunk`, and
// checks the tree against the batch tree after every chunk; then it takes out every third of
// the instances built in batch (ids 0 .. half - 1) and checks again.
void StreamAfterBatch(const Schema& schema, const std::vector<Instance>& xs, std::size_t chunk,
                      const InducerOptions& o) {
  const std::size_t first = xs.size() / 2;
  auto built = Inducer::BuildBatch(schema, std::span(xs).first(first), o);
  ASSERT_TRUE(built.ok()) << built.status();
  Inducer& iti = *built;
  std::vector<Instance> kept(xs.begin(), xs.begin() + static_cast<std::ptrdiff_t>(first));
  for (std::size_t at = first; at < xs.size(); at += chunk) {
    const auto part = std::span(xs).subspan(at, std::min(chunk, xs.size() - at));
    ASSERT_TRUE(iti.AddBatch(part).ok());
    kept.insert(kept.end(), part.begin(), part.end());
    ASSERT_EQ(Diff(iti.Snapshot(), Batch(schema, kept, o)), "") << "after " << kept.size();
  }
  ASSERT_NO_FATAL_FAILURE(
      RemoveAndCheck(iti, schema, kept, o, [&](std::size_t i) { return i < first && i % 3 == 0; }));
}

// A tree built in batch, whose pure leaves keep no sorted lists (incremental_tree.h), and then
// streamed into is the batch tree at every step: its leaves turn impure, take part in rebuilds
// and transpositions, and lose instances without those lists.  The small specs sort the
// instances of list-less leaves with std::sort; the 1,200-row stream with the radix sort.
TEST_P(Exactness, ATreeBuiltInBatchThenStreamedIsTheBatchTree) {
  for (const RandomSpec& spec : Specs()) {
    const Schema schema = RandomSchema(spec);
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      std::mt19937_64 rng(seed * 104729);
      SCOPED_TRACE(::testing::Message() << spec.classes << " classes, seed " << seed);
      ASSERT_NO_FATAL_FAILURE(
          StreamAfterBatch(schema, RandomInstances(schema, spec, rng), 10, Options()));
    }
  }
  const RandomSpec large = NoisyStream();
  const Schema schema = RandomSchema(large);
  std::mt19937_64 rng(23);
  ASSERT_NO_FATAL_FAILURE(
      StreamAfterBatch(schema, RandomInstances(schema, large, rng), 100, Options()));
}

// Batches of 300 into a tree built in batch: a node's share of the keys is then large enough
// for the radix sort (SortKeys), and every node below gets its share partitioned from it.
TEST_P(Exactness, LargeBatchesIntoABuiltTreeMakeTheBatchTree) {
  const RandomSpec large = NoisyStream();
  const Schema schema = RandomSchema(large);
  std::mt19937_64 rng(29);
  ASSERT_NO_FATAL_FAILURE(
      StreamAfterBatch(schema, RandomInstances(schema, large, rng), 300, Options()));
}

// Attributes that are one quantity measured several times over (the paper's frames of a joint):
// their best tests trade places as instances arrive, with splits that differ in a few
// instances, which a test swap moves across instead of rebuilding the subtree.  Missing values
// (the false side of every test) and removals included.
TEST_P(Exactness, NearIdenticalAttributesTradePlacesAndTheTreeIsTheBatchTree) {
  std::vector<Attribute> attributes;
  for (int a = 0; a < 4; ++a) attributes.push_back(Attribute::Numeric("f" + std::to_string(a)));
  const Schema schema(attributes, {"low", "mid", "high"});
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Instance> xs;
  for (int i = 0; i < 1500; ++i) {
    const double q = u(rng) * 100;
    Instance x;
    for (int a = 0; a < 4; ++a) {
      x.values.push_back(u(rng) < 0.02 ? kMissing : std::round((q + u(rng) * 3) * 10) / 10);
    }
    const int c = q < 30 ? 0 : q < 70 ? 1 : 2;
    x.label = static_cast<ClassId>(u(rng) < 0.1 ? rng() % 3 : c);
    xs.push_back(x);
  }
  Inducer iti(schema, Options());
  for (std::size_t at = 0; at < xs.size(); at += 50) {
    ASSERT_TRUE(iti.AddBatch(std::span(xs).subspan(at, 50)).ok());
    const std::vector<Instance> so_far(xs.begin(),
                                       xs.begin() + static_cast<std::ptrdiff_t>(at + 50));
    ASSERT_EQ(Diff(iti.Snapshot(), Batch(schema, so_far, Options())), "") << "after " << at + 50;
  }
  ASSERT_NO_FATAL_FAILURE(
      RemoveAndCheck(iti, schema, xs, Options(), [](std::size_t i) { return i % 4 == 1; }));
  if (std::get<1>(GetParam()) == Restructure::kTranspose) {
    EXPECT_EQ(iti.Counts().test_swaps, 0u);  // ITI's own rule
  } else {
    EXPECT_GT(iti.Counts().test_swaps, 0u);
  }
}

std::string ParamName(const ::testing::TestParamInfo<std::tuple<Metric, Restructure>>& param_info) {
  std::string n(MetricName(std::get<0>(param_info.param)));
  std::string r(RestructureName(std::get<1>(param_info.param)));
  std::erase(n, '-');
  r[0] = static_cast<char>(r[0] - 'a' + 'A');
  return n + r;  // e.g. ksAdaptive, gainratioTranspose
}

INSTANTIATE_TEST_SUITE_P(
    AllMetricsAndRestructurings, Exactness,
    ::testing::Combine(::testing::Values(Metric::kKs, Metric::kGain, Metric::kGainRatio),
                       ::testing::Values(Restructure::kAdaptive, Restructure::kRebuild,
                                         Restructure::kTranspose)),
    ParamName);

}  // namespace
}  // namespace oldex::iti
