// ITI's defining property: the incrementally restructured tree is the batch tree, whatever
// the order of the data, the chunking, the mode, removals, or schema changes in between.
#include <gtest/gtest.h>

#include <random>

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

class Exactness : public ::testing::TestWithParam<Metric> {};

TEST_P(Exactness, IncrementalEqualsBatchForAnyOrder) {
  int trees_with_tests = 0;
  for (const RandomSpec& spec : Specs()) {
    const Schema schema = RandomSchema(spec);
    for (std::uint64_t seed = 1; seed <= 12; ++seed) {
      std::mt19937_64 rng(seed * 7919 + static_cast<std::uint64_t>(spec.classes));
      const std::vector<Instance> xs = RandomInstances(schema, spec, rng);
      InducerOptions o{.metric = GetParam()};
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
      Inducer iti(schema, {.metric = GetParam()});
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
    Inducer iti(schema, {.metric = GetParam()});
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
    ASSERT_EQ(Diff(iti.Snapshot(), Batch(schema, rest, {.metric = GetParam()})), "");
  }
}

TEST_P(Exactness, RemovingAnAttributeGivesTheTreeBuiltWithoutIt) {
  for (const RandomSpec& spec : Specs()) {
    const Schema schema = RandomSchema(spec);
    if (schema.num_attributes() < 2) continue;
    for (std::uint64_t seed = 1; seed <= 6; ++seed) {
      std::mt19937_64 rng(seed);
      const std::vector<Instance> xs = RandomInstances(schema, spec, rng);
      Inducer iti = IncrementalBuild(schema, xs, rng, {.metric = GetParam()});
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
      const Tree expected = Batch(reduced, rx, {.metric = GetParam()});
      ASSERT_EQ(Diff(iti.Snapshot(), expected), "") << "removed " << name << ", seed " << seed;
      for (const std::string& tested : iti.Snapshot().TestedAttributes()) EXPECT_NE(tested, name);

      // Training goes on under the reduced schema, still exact.
      std::vector<Instance> more = RandomInstances(schema, spec, rng);
      for (Instance& x : more) x.values.erase(x.values.begin() + static_cast<std::ptrdiff_t>(gone));
      ASSERT_TRUE(iti.AddBatch(more).ok());
      rx.insert(rx.end(), more.begin(), more.end());
      ASSERT_EQ(Diff(iti.Snapshot(), Batch(reduced, rx, {.metric = GetParam()})), "");
    }
  }
}

TEST_P(Exactness, AddingAnAttributeKeepsTheTreeAndLearnsFromIt) {
  const RandomSpec spec{.numeric = 2, .classes = 3, .rows = 100, .distinct = 10};
  const Schema schema = RandomSchema(spec);
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    std::mt19937_64 rng(seed);
    const std::vector<Instance> xs = RandomInstances(schema, spec, rng);
    Inducer iti = IncrementalBuild(schema, xs, rng, {.metric = GetParam()});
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
    const Tree expected = Batch(wider, all, {.metric = GetParam()});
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
  Inducer a = IncrementalBuild(schema, xs, rng, {.metric = GetParam()});
  const Tree before = a.Snapshot();
  Inducer b = a.Clone();
  ASSERT_TRUE(b.AddBatch(RandomInstances(schema, spec, rng)).ok());
  EXPECT_EQ(Diff(a.Snapshot(), before), "");
  EXPECT_NE(b.Snapshot(), before);
}

INSTANTIATE_TEST_SUITE_P(AllMetrics, Exactness,
                         ::testing::Values(Metric::kKs, Metric::kGain, Metric::kGainRatio),
                         [](const auto& param_info) {
                           std::string n(MetricName(param_info.param));
                           std::erase(n, '-');
                           return n;
                         });

}  // namespace
}  // namespace oldex::iti
