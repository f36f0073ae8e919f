// The metric and search rules of docs/iti.md#the-rules, checked on small hand cases, and
// the chunk-bound pruning checked against the full scan.
#include <gtest/gtest.h>

#include <limits>
#include <numeric>
#include <random>
#include <tuple>

#include "common/iti/incremental_tree.h"
#include "common/iti/split.h"
#include "tests/unit/iti/testing.h"

namespace oldex::iti::internal {
namespace {

TEST(KsDistance, TwoClassesIsTheDifferenceOfTheirFractions) {
  const std::uint32_t t[] = {10, 20};
  const std::uint32_t x[] = {8, 5};
  const ClassId present[] = {0, 1};
  EXPECT_DOUBLE_EQ(KsDistance(x, t, present), 0.8 - 0.25);
}

TEST(KsDistance, SuperclassesSplitAtTheLastLargestGap) {
  // p = (1.0, 0.5, 0.0): both gaps are 0.5; the last one wins, so A = {0, 1}, B = {2}.
  const std::uint32_t t[] = {4, 4, 4};
  const std::uint32_t x[] = {4, 2, 0};
  const ClassId present[] = {0, 1, 2};
  EXPECT_DOUBLE_EQ(KsDistance(x, t, present), 6.0 / 8.0 - 0.0);
  // p = (0.9, 0.8, 0.1): largest gap is the second: A = {0, 1}.
  const std::uint32_t t2[] = {10, 10, 10};
  const std::uint32_t x2[] = {9, 8, 1};
  EXPECT_DOUBLE_EQ(KsDistance(x2, t2, present), 17.0 / 20.0 - 0.1);
}

TEST(KsDistance, OnlyClassesPresentAtTheNodeTakePart) {
  const std::uint32_t t[] = {0, 10, 10};
  const std::uint32_t x[] = {0, 10, 0};
  const ClassId present[] = {1, 2};
  EXPECT_DOUBLE_EQ(KsDistance(x, t, present), 1.0);
}

TEST(KsGrowing, IsBitIdenticalToKsDistanceAtEveryStep) {
  std::mt19937_64 rng(17);
  for (int trial = 0; trial < 200; ++trial) {
    const std::size_t k = 2 + rng() % 11;
    std::vector<std::uint32_t> t(k), x(k, 0);
    std::vector<ClassId> present;
    for (std::size_t c = 0; c < k; ++c) {
      t[c] = trial % 5 == 0 && c == 1 ? 0 : 1 + static_cast<std::uint32_t>(rng() % 6);
      if (t[c]) present.push_back(static_cast<ClassId>(c));
    }
    KsGrowing ks(x.data(), t.data(), present);
    for (int step = 0; step < 40; ++step) {
      const ClassId c = present[rng() % present.size()];
      if (x[c] == t[c]) continue;
      ++x[c];
      ks.Add(c, 1);
      double lo = 1, hi = 0;
      for (ClassId p : present) {
        const double f = static_cast<double>(x[p]) / static_cast<double>(t[p]);
        lo = std::min(lo, f), hi = std::max(hi, f);
      }
      ASSERT_EQ(ks.Spread(), hi - lo) << trial << "/" << step;
      // Value() is asked after one add or several.
      if (rng() % 3 == 0) continue;
      const double ks_now = KsDistance(x.data(), t.data(), present);
      ASSERT_EQ(ks.Value(), ks_now) << trial << "/" << step;
      ASSERT_LE(ks_now, ks.Spread() + 1e-12) << trial << "/" << step;
    }
  }
}

TEST(KsComplement, IsBitIdenticalToKsDistanceOfTheComplement) {
  std::mt19937_64 rng(23);
  for (int trial = 0; trial < 2000; ++trial) {
    const std::size_t k = 2 + rng() % 11;
    std::vector<std::uint32_t> t(k), n(k, 0), g(k);
    std::vector<ClassId> present, n_classes;
    for (std::size_t c = 0; c < k; ++c) {
      t[c] = trial % 7 == 0 && c == 0 ? 0 : 1 + static_cast<std::uint32_t>(rng() % 9);
      if (!t[c]) continue;
      present.push_back(static_cast<ClassId>(c));
      if (rng() % 3 == 0) {
        n[c] = 1 + static_cast<std::uint32_t>(rng() % t[c]);
        n_classes.push_back(static_cast<ClassId>(c));
      }
    }
    for (std::size_t c = 0; c < k; ++c) g[c] = t[c] - n[c];
    ASSERT_EQ(KsComplement(n.data(), t.data(), present, n_classes),
              KsDistance(g.data(), t.data(), present))
        << trial;
  }
}

TEST(RoundMerit, RoundsToFiveDecimalsHalfAwayFromZero) {
  EXPECT_EQ(RoundMerit(0.123455), 12346);
  EXPECT_EQ(RoundMerit(0.1234549), 12345);
  EXPECT_EQ(RoundMerit(0), 0);
}

// Numeric counts for one attribute from (value, class) pairs.
NumericCounts Counts(std::size_t k, std::vector<std::pair<double, ClassId>> vc) {
  NumericCounts n(k);
  for (auto [v, c] : vc) n.Add(v, c);
  return n;
}

// SearchIn is BestTest over `numeric`, which the search may sort tails of; Search over a copy.
std::optional<Test> SearchIn(std::vector<std::uint32_t> totals, std::vector<NumericCounts>& numeric,
                             bool prune, Metric metric = Metric::kKs, const Test* hint = nullptr) {
  static const std::vector<std::string> names = {"a", "b", "c", "d", "e", "f"};
  static const std::vector<std::uint32_t> no_symbols;
  std::vector<AttributeView> views;
  for (std::uint32_t i = 0; i < numeric.size(); ++i) {
    views.push_back({i, &names[i], AttributeKind::kNumeric, &numeric[i], nullptr, &no_symbols});
  }
  return BestTest(totals, views, {.metric = metric, .prune = prune}, hint);
}

std::optional<Test> Search(std::vector<std::uint32_t> totals, std::vector<NumericCounts> numeric,
                           bool prune, Metric metric = Metric::kKs, const Test* hint = nullptr) {
  return SearchIn(std::move(totals), numeric, prune, metric, hint);
}

// CheckChunks checks the chunks of `counts` (each value at most one entry per class): within
// their size bounds, values in order across chunks and at most last_value, a tail of at most
// kMaxUnsorted entries (none if `sorted`), a sorted part with distinct keys, exact class
// totals, and per class the sorted part's largest count at one value plus the tail's count.
void CheckChunks(const NumericCounts& counts, bool sorted) {
  const auto& chunks = counts.chunks();
  const std::size_t k = counts.num_classes();
  for (std::size_t ci = 0; ci < chunks.size(); ++ci) {
    const auto& e = chunks[ci].entries;
    ASSERT_FALSE(e.empty());
    const std::size_t tail = counts.unsorted(ci);
    ASSERT_LE(tail, sorted ? 0 : NumericCounts::kMaxUnsorted);
    const double prev = ci == 0 ? -1e300 : counts.last_value(ci - 1);
    double last = -1e300;
    std::vector<std::uint32_t> totals(k, 0), max_at(k, 0), in_tail(k, 0);
    for (std::size_t i = 0; i < e.size(); ++i) {
      ASSERT_GT(e[i].value, prev) << ci;
      last = std::max(last, e[i].value);
      totals[e[i].cls] += e[i].count;
      if (i + tail >= e.size()) {
        in_tail[e[i].cls] += e[i].count;
        continue;
      }
      max_at[e[i].cls] = std::max(max_at[e[i].cls], e[i].count);
      if (i > 0) {
        ASSERT_TRUE(e[i - 1].value < e[i].value ||
                    (e[i - 1].value == e[i].value && e[i - 1].cls < e[i].cls))
            << ci << " entry " << i;
      }
    }
    for (std::size_t c = 0; c < k; ++c) max_at[c] += in_tail[c];
    ASSERT_EQ(last, counts.last_value(ci));
    ASSERT_EQ(std::vector<std::uint32_t>(counts.class_totals(ci), counts.class_totals(ci) + k),
              totals);
    ASSERT_EQ(std::vector<std::uint32_t>(counts.max_at_value(ci), counts.max_at_value(ci) + k),
              max_at);
    // A value has at most one entry per class, so a chunk can always be cut near its middle.
    ASSERT_LE(e.size(), 2 * NumericCounts::kChunkTarget + k);
  }
}

TEST(BestTest, CutIsTheMidpointBetweenAdjacentValues) {
  const auto a = Counts(2, {{1, 0}, {2, 0}, {4, 1}, {5, 1}});
  const auto t = Search({2, 2}, {a}, true);
  ASSERT_TRUE(t);
  EXPECT_DOUBLE_EQ(t->cut, 3.0);
}

TEST(BestTest, BoundaryBetweenTwoValuesOfTheSameSingleClassIsNoCandidate) {
  // Class runs 0 0 | 1 1: only 2|4 qualifies; 1|2 and 4|5 do not.
  const auto a = Counts(2, {{1, 0}, {2, 0}, {4, 1}, {5, 1}});
  const auto t = Search({2, 2}, {a}, false);
  ASSERT_TRUE(t);
  EXPECT_DOUBLE_EQ(t->cut, 3.0);
}

TEST(BestTest, EqualMeritsGoToTheSmallerAttributeName) {
  const auto a = Counts(2, {{1, 0}, {2, 1}});
  const auto b = Counts(2, {{1, 0}, {2, 1}});
  const auto t = Search({1, 1}, {a, b}, true);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->attribute, 0u);  // "a" < "b"
}

// Three attributes over 12 instances (5 of class 0, 7 of class 1), each with two values, so each
// has one cut (1.5); left is the value 1.  Worked by hand, H in bits, H(T) = H(5/12, 7/12)
// = 0.979869; the KS merit is ks(L) + ks(T - L), with two classes 2 |pL(0) - pL(1)|:
//   a: left (4, 3), right (1, 4)
//      KS   2 |4/5 - 3/7| = 0.742857
//      gain H(T) - 7/12 H(4/7, 3/7) - 5/12 H(1/5, 4/5) = 0.979869 - 0.574716 - 0.300803
//           = 0.104349;  split info H(7/12, 5/12) = 0.979869;  gain ratio 0.106493
//   b: left (0, 2), right (5, 5)
//      KS   2 |0/5 - 2/7| = 0.571429
//      gain H(T) - 2/12 * 0 - 10/12 * 1 = 0.146535;  split info H(2/12, 10/12) = 0.650022;
//           gain ratio 0.225431
//   c: left (1, 0), right (4, 7)
//      KS   2 |1/5 - 0/7| = 0.4
//      gain H(T) - 11/12 H(4/11, 7/11) = 0.979869 - 0.866855 = 0.113013;  split info
//           H(1/12, 11/12) = 0.413817;  gain ratio 0.273100
// So each metric picks a different attribute: KS a, gain b, gain ratio c.
std::vector<NumericCounts> ThreeMetricsThreeAttributes() {
  auto counts = [](std::uint32_t l0, std::uint32_t l1, std::uint32_t r0, std::uint32_t r1) {
    std::vector<std::pair<double, ClassId>> vc;
    for (auto [value, cls, n] : {std::tuple{1.0, ClassId{0}, l0},
                                 {1.0, ClassId{1}, l1},
                                 {2.0, ClassId{0}, r0},
                                 {2.0, ClassId{1}, r1}}) {
      for (std::uint32_t i = 0; i < n; ++i) vc.push_back({value, cls});
    }
    return Counts(2, vc);
  };
  return {counts(4, 3, 1, 4), counts(0, 2, 5, 5), counts(1, 0, 4, 7)};
}

TEST(BestTest, KsGainAndGainRatioMeritsAreTheHandComputedOnes) {
  const auto attributes = ThreeMetricsThreeAttributes();
  const std::vector<std::uint32_t> totals = {5, 7};
  struct Case {
    Metric metric;
    std::uint32_t attribute;
    double merit;
  };
  for (const Case& c : {Case{Metric::kKs, 0, 0.742857}, Case{Metric::kGain, 1, 0.146535},
                        Case{Metric::kGainRatio, 2, 0.273100}}) {
    SCOPED_TRACE(std::string(MetricName(c.metric)));
    const auto t = Search(totals, attributes, true, c.metric);
    ASSERT_TRUE(t);
    EXPECT_EQ(t->attribute, c.attribute);
    EXPECT_DOUBLE_EQ(t->cut, 1.5);
    EXPECT_NEAR(t->merit, c.merit, 1e-6);
  }
  // Each attribute alone, under each metric: all nine merits.
  const double merits[3][3] = {{0.742857, 0.104349, 0.106493},  // a: KS, gain, gain ratio
                               {0.571429, 0.146535, 0.225431},  // b
                               {0.4, 0.113013, 0.273100}};      // c
  const Metric metrics[3] = {Metric::kKs, Metric::kGain, Metric::kGainRatio};
  for (std::size_t a = 0; a < 3; ++a) {
    for (std::size_t m = 0; m < 3; ++m) {
      const auto t = Search(totals, {attributes[a]}, false, metrics[m]);
      ASSERT_TRUE(t) << a << " " << m;
      EXPECT_NEAR(t->merit, merits[a][m], 1e-6)
          << "attribute " << a << ", " << MetricName(metrics[m]);
    }
  }
}

TEST(BestTest, PureNodeHasNoTest) {
  const auto a = Counts(2, {{1, 0}, {2, 0}});
  EXPECT_FALSE(Search({2, 0}, {a}, true));
}

// AddRows adds `rows` instances of random classes to `attrs` and counts them in `totals`; the
// value of attribute a for an instance of class c is value(a, c).
template <typename Value>
void AddRows(int rows, std::mt19937_64& rng, std::vector<NumericCounts>& attrs,
             std::vector<std::uint32_t>& totals, Value value) {
  for (int r = 0; r < rows; ++r) {
    const ClassId c = static_cast<ClassId>(rng() % totals.size());
    ++totals[c];
    for (std::size_t a = 0; a < attrs.size(); ++a) attrs[a].Add(value(a, c), c);
  }
}

TEST(BestTest, PruningNeverChangesTheChosenTest) {
  // Large random nodes (many chunks), several attributes, ties from coarse values.
  std::mt19937_64 rng(11);
  int found = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const std::size_t k = 2 + rng() % 8;
    const int rows = 300 + static_cast<int>(rng() % 3000);
    const int distinct = trial % 3 == 0 ? 20 : 100000;
    std::vector<NumericCounts> attrs(4, NumericCounts(k));
    std::vector<std::uint32_t> totals(k, 0);
    AddRows(rows, rng, attrs, totals, [&](std::size_t a, ClassId c) {
      const double signal = static_cast<int>(a) == trial % 4 ? static_cast<double>(c) * 3 : 0;
      return std::floor(static_cast<double>(rng() % distinct) / 1000.0 + signal);
    });
    const auto pruned = Search(totals, attrs, true);
    const auto full = Search(totals, attrs, false);
    ASSERT_EQ(pruned.has_value(), full.has_value()) << trial;
    if (!full) continue;
    ++found;
    EXPECT_EQ(*pruned, *full) << "trial " << trial;
  }
  EXPECT_GT(found, 50);
}

TEST(BestTest, PruningNeverChangesTheChosenTestOnSmallSkewedAndSignalledNodes) {
  // Nodes of a few to a few thousand instances, where the blocks of entries inside a chunk and
  // the runs of chunks do the pruning: 2 to 9 classes, coarse to unique values, classes even,
  // skewed or sorted, a signal of varying noise on one attribute; no hint, the full scan's own
  // test as the hint, and a cut at a random chunk of the first attribute.
  for (std::uint64_t seed = 0; seed < 1500; ++seed) {
    std::mt19937_64 rng(seed);
    const std::size_t k = 2 + rng() % 8, n = 1 + rng() % 4;
    const int rows = std::vector<int>{5, 20, 60, 200, 600, 2500}[rng() % 6];
    const int distinct = std::vector<int>{2, 3, 5, 8, 30, 1000, 1000000}[rng() % 7];
    const std::uint64_t skew = rng() % 3, noise = rng() % 4, signal = rng() % n;
    std::vector<NumericCounts> attrs(n, NumericCounts(k));
    std::vector<std::uint32_t> totals(k, 0);
    for (int r = 0; r < rows; ++r) {
      const ClassId c = static_cast<ClassId>(skew == 0   ? rng() % k
                                             : skew == 1 ? (rng() % 4 ? 0 : rng() % k)
                                                         : r * k / rows);
      ++totals[c];
      for (std::size_t a = 0; a < n; ++a) {
        double v = static_cast<double>(rng() % distinct);
        if (a == signal && rng() % 4 >= noise) v = c * static_cast<double>(distinct) + v / 2;
        attrs[a].Add(v, c);
      }
    }
    const auto full = Search(totals, attrs, false);
    std::vector<std::optional<iti::Test>> hints = {std::nullopt, full};
    iti::Test h;
    h.attribute = 0;
    h.kind = AttributeKind::kNumeric;
    h.cut = attrs[0].chunks()[rng() % attrs[0].chunks().size()].entries.front().value;
    hints.push_back(h);
    for (const auto& hint : hints) {
      const auto pruned = Search(totals, attrs, true, Metric::kKs, hint ? &*hint : nullptr);
      ASSERT_EQ(pruned.has_value(), full.has_value()) << "seed " << seed;
      if (full) {
        EXPECT_EQ(*pruned, *full) << "seed " << seed;
      }
    }
  }
}

// Counts grown as a large node's are, a few keys per batch, hold chunks with unsorted tails
// (and their maxima are only bounds); the search over them, pruned, with and without a hint,
// chooses the test that the full search over the same entries chooses, counts built from them
// at once as a batch build cuts its chunks.
TEST(BestTest, ChunksWithUnsortedTailsGiveTheTestOfSortedOnes) {
  int with_tails = 0, found = 0;
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    std::mt19937_64 rng(seed);
    const std::size_t k = 2 + rng() % 4, n = 1 + rng() % 3;
    const int distinct = std::vector<int>{40, 1000, 1000000}[rng() % 3];
    std::vector<NumericCounts> attrs(n, NumericCounts(k));
    std::vector<std::uint32_t> totals(k, 0);
    for (int batch = 0; batch < 600; ++batch) {
      const int size = batch < 100 ? 20 : 1 + static_cast<int>(rng() % 3);
      std::vector<std::vector<SortKey>> keys(n);
      for (int r = 0; r < size; ++r) {
        const ClassId c = static_cast<ClassId>(rng() % k);
        ++totals[c];
        for (std::size_t a = 0; a < n; ++a) {
          double v = static_cast<double>(rng() % distinct);
          if (a == 0 && rng() % 3 == 0) v += static_cast<double>(c * distinct) / 2;
          keys[a].push_back({v, c, 0});
        }
      }
      for (std::size_t a = 0; a < n; ++a) {
        std::sort(keys[a].begin(), keys[a].end());
        attrs[a].AddSorted(keys[a]);
      }
    }
    for (std::size_t ci = 0; ci < attrs[0].chunks().size(); ++ci) {
      with_tails += attrs[0].unsorted(ci) > 0;
    }
    // The reference is built at once from the entries, as a batch build cuts its chunks.
    std::vector<NumericCounts> sorted;
    for (const NumericCounts& counts : attrs) {
      sorted.push_back(NumericCounts::FromSorted(k, counts.Entries()));
    }
    const auto full = Search(totals, sorted, false);
    iti::Test h;
    h.attribute = 0;
    h.kind = AttributeKind::kNumeric;
    h.cut = attrs[0].last_value(rng() % attrs[0].chunks().size());
    for (const std::optional<iti::Test>& hint : {std::optional<iti::Test>(), full, {h}}) {
      const auto pruned = Search(totals, attrs, true, Metric::kKs, hint ? &*hint : nullptr);
      ASSERT_EQ(pruned.has_value(), full.has_value()) << "seed " << seed;
      if (full) {
        EXPECT_EQ(*pruned, *full) << "seed " << seed;
      }
    }
    // Searched again after a search has sorted some of the tails (as the tree does), the
    // counts keep their invariants and give the same test.
    std::vector<NumericCounts> searched = attrs;
    ASSERT_EQ(SearchIn(totals, searched, true), full) << "seed " << seed;
    for (const NumericCounts& counts : searched) CheckChunks(counts, /*sorted=*/false);
    ASSERT_EQ(SearchIn(totals, searched, true, Metric::kKs, &h), full) << "seed " << seed;
    const auto unpruned = Search(totals, attrs, false, Metric::kGain);
    ASSERT_EQ(unpruned, Search(totals, sorted, false, Metric::kGain)) << "seed " << seed;
    found += full.has_value();
  }
  EXPECT_GT(with_tails, 1000);  // the tails this is about exist
  EXPECT_GT(found, 150);
}

TEST(BestTest, TiesAfterARunDroppedWholeGoToTheFirstCut) {
  // Two classes over unique values: 2,048 alternating (16 chunks, whose two runs cannot reach
  // the best and are dropped whole), 1,500 of class a, then 500 pairs "a b", where every a|b
  // boundary has the same merit, then 1,500 of class b.  The first a|b cut wins the tie, also
  // when the search starts from its chunk as the hint and finds the others in later chunks:
  // their places follow the chunks of the dropped runs.  Also with the pairs counted twice,
  // the second time one key at a time: the chunks there then have unsorted tails of repeated
  // keys, which shrink as the search sorts them.
  for (const bool tails : {false, true}) {
    NumericCounts counts(2);
    std::vector<std::uint32_t> totals(2, 0);
    std::vector<SortKey> keys, again;
    double v = 0;
    auto add = [&](ClassId c, bool twice) {
      keys.push_back({v, c, 0});
      if (twice) again.push_back({v, c, 0});
      ++v;
    };
    for (int i = 0; i < 2048; ++i) add(i % 2 == 0 ? 1 : 0, false);
    for (int i = 0; i < 1500; ++i) add(0, false);
    for (int i = 0; i < 500; ++i) {
      add(0, tails);
      add(1, tails);
    }
    for (int i = 0; i < 1500; ++i) add(1, false);
    counts.AddSorted(keys);
    for (const SortKey& k : again) counts.AddSorted(std::span(&k, 1));
    for (const SortKey& k : keys) ++totals[k.cls];
    for (const SortKey& k : again) ++totals[k.cls];
    const auto full = Search(totals, {NumericCounts::FromSorted(2, counts.Entries())}, false);
    ASSERT_TRUE(full);
    EXPECT_DOUBLE_EQ(full->cut, 3548.5);  // after the first a of the pairs
    for (double at : {3548.5, 3700.5, 4500.5}) {
      iti::Test hint = *full;
      hint.cut = at;
      const auto pruned = Search(totals, {counts}, true, Metric::kKs, &hint);
      ASSERT_TRUE(pruned);
      EXPECT_EQ(*pruned, *full) << "hint at " << at << (tails ? ", with tails" : "");
    }
  }
}

// A chunk's first cut starts from the largest value of the chunk before it, which need not be
// that chunk's last entry while it has an unsorted tail: here the best cut, 511|512, is the
// first of its chunk, the chunk before ends in a tail entry of 400.5, and the search starts
// from the cut's chunk (the hint).
TEST(BestTest, AChunksFirstCutStartsFromTheLargestValueBeforeIt) {
  NumericCounts counts(2);
  std::vector<SortKey> keys;
  for (int v = 0; v < 1024; ++v) keys.push_back({static_cast<double>(v), v < 512 ? 0u : 1u, 0});
  counts.AddSorted(keys);  // chunks of 128 values: the fifth starts at 512
  ASSERT_EQ(counts.last_value(3), 511);
  const SortKey extra{400.5, 0, 0};
  counts.AddSorted(std::span(&extra, 1));
  ASSERT_EQ(counts.unsorted(3), 1u);
  iti::Test hint;
  hint.attribute = 0;
  hint.kind = AttributeKind::kNumeric;
  hint.cut = 511.5;
  const auto t = Search({513, 512}, {counts}, true, Metric::kKs, &hint);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->cut, 511.5);
}

TEST(BestTest, PruningFromAHintNeverChangesTheChosenTest) {
  // With a hint, the hint's chunk is scanned first and the best found so far drops whole runs
  // of chunks and single chunks before they are scanned.  Hints: the full scan's own test, and
  // a cut at the first value of every chunk of the signal attribute and of another one, so the
  // search starts from good and from poor tests alike.  The signal's cut (`step`) falls
  // anywhere in its attribute's range, so in any chunk of a run.
  std::mt19937_64 rng(17);
  int hinted = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const std::size_t k = 2 + rng() % 6;
    const int rows = 3000 + static_cast<int>(rng() % 6000);
    std::vector<NumericCounts> attrs(3, NumericCounts(k));
    std::vector<std::uint32_t> totals(k, 0);
    const double step = 0.2 + static_cast<double>(rng() % 80) / 100.0;  // where the signal is
    AddRows(rows, rng, attrs, totals, [&](std::size_t a, ClassId c) {
      const double v = static_cast<double>(rng() % 100000) / 100000.0;
      // Attribute 0 carries the signal: class 0 mostly below `step`, the rest above.
      if (a != 0) return v;
      return (c == 0) == (rng() % 10 != 0) ? v * step : step + v * (1 - step);
    });
    const auto full = Search(totals, attrs, false);
    ASSERT_TRUE(full) << "trial " << trial;
    std::vector<iti::Test> hints = {*full};
    for (std::uint32_t a : {0u, 1u}) {
      for (const auto& chunk : attrs[a].chunks()) {
        iti::Test h;
        h.attribute = a;
        h.kind = AttributeKind::kNumeric;
        h.cut = chunk.entries.front().value;
        hints.push_back(h);
      }
    }
    for (const iti::Test& h : hints) {
      const auto pruned = Search(totals, attrs, true, Metric::kKs, &h);
      ASSERT_TRUE(pruned) << "trial " << trial;
      EXPECT_EQ(*pruned, *full) << "trial " << trial << ", hint on " << h.attribute << " at "
                                << h.cut;
      ++hinted;
    }
  }
  EXPECT_GT(hinted, 1000);
}

// The KS merit of every boundary of one numeric attribute by the plain formula (KsDistance of
// L and of G = T - N(v)), and the boundary the search must choose: the highest rounded merit,
// the first in cut order among equals.
std::optional<iti::Test> PlainKsSearch(const std::vector<std::uint32_t>& totals,
                                       const NumericCounts& counts) {
  std::vector<ClassId> present;
  for (ClassId c = 0; c < totals.size(); ++c) {
    if (totals[c] > 0) present.push_back(c);
  }
  const std::vector<ValueClassCount> e = counts.Entries();
  std::vector<std::uint32_t> left(totals.size(), 0);
  std::optional<iti::Test> best;
  std::int64_t best_rounded = 0;
  for (std::size_t i = 0; i < e.size();) {
    std::size_t j = i;
    std::vector<std::uint32_t> g = totals;
    for (; j < e.size() && e[j].value == e[i].value; ++j) g[e[j].cls] -= e[j].count;
    if (i > 0) {
      // Not a boundary between two values that each hold one and the same single class.
      std::size_t p = i - 1;
      while (p > 0 && e[p - 1].value == e[i - 1].value) --p;
      const bool same_single = j - i == 1 && i - p == 1 && e[p].cls == e[i].cls;
      const double merit = KsDistance(left.data(), totals.data(), present) +
                           KsDistance(g.data(), totals.data(), present);
      const std::int64_t rounded = RoundMerit(merit);
      if (!same_single && rounded > 0 && rounded > best_rounded) {
        best_rounded = rounded;
        best = iti::Test{};
        best->kind = AttributeKind::kNumeric;
        best->cut = e[i - 1].value + (e[i].value - e[i - 1].value) / 2;
        best->merit = merit;
      }
    }
    for (std::size_t k = i; k < j; ++k) left[e[k].cls] += e[k].count;
    i = j;
  }
  return best;
}

TEST(BestTest, TwoClassKsSearchMatchesThePlainFormulaBitForBit) {
  // Two classes present among four (ids 1 and 3), coarse and fine values, pruning on and off.
  std::mt19937_64 rng(5);
  int found = 0;
  for (int trial = 0; trial < 80; ++trial) {
    NumericCounts counts(4);
    std::vector<std::uint32_t> totals(4, 0);
    const int rows = 2 + static_cast<int>(rng() % 2000);
    const int distinct = trial % 2 == 0 ? 15 : 1000000;
    for (int r = 0; r < rows; ++r) {
      const ClassId c = rng() % 3 == 0 ? 1 : 3;
      ++totals[c];
      const bool shifted = c == 3 && (trial / 2) % 2 == 1;  // coarse and fine trials alike
      counts.Add(static_cast<double>(rng() % distinct) + (shifted ? 7 : 0), c);
    }
    const std::optional<iti::Test> plain = PlainKsSearch(totals, counts);
    for (bool prune : {true, false}) {
      const auto t = Search(totals, {counts}, prune);
      ASSERT_EQ(t.has_value(), plain.has_value()) << "trial " << trial;
      if (!t) continue;
      ++found;
      EXPECT_EQ(t->cut, plain->cut) << "trial " << trial;
      EXPECT_EQ(t->merit, plain->merit) << "trial " << trial;  // bit for bit
    }
  }
  EXPECT_GT(found, 100);
}

TEST(BestTest, TwoClassKsSymbolSearchMatchesThePlainFormulaBitForBit) {
  std::mt19937_64 rng(9);
  for (int trial = 0; trial < 40; ++trial) {
    SymbolicCounts symbols(3);
    std::vector<std::uint32_t> totals(3, 0);
    const std::uint32_t k = 2 + static_cast<std::uint32_t>(rng() % 6);
    for (int r = 0; r < 200; ++r) {
      const ClassId c = rng() % 2 == 0 ? 0 : 2;
      const std::uint32_t sym = static_cast<std::uint32_t>(rng() % k);
      symbols.Add(sym, c);
      ++totals[c];
    }
    std::vector<std::uint32_t> order(k);
    std::iota(order.begin(), order.end(), 0);
    const std::string name = "s";
    const AttributeView view{0, &name, AttributeKind::kSymbolic, nullptr, &symbols, &order};
    const auto t = BestTest(totals, std::span(&view, 1), {});
    // The plain formula: the first symbol in order with the highest rounded merit.
    const std::vector<ClassId> present = {0, 2};
    std::optional<double> merit;
    std::int64_t best_rounded = 0;
    std::uint32_t best_symbol = 0;
    for (std::uint32_t sym : order) {
      const std::uint32_t* left = symbols.Count(sym);
      if (left == nullptr || left[0] + left[2] == totals[0] + totals[2]) continue;
      const std::uint32_t right[3] = {totals[0] - left[0], 0, totals[2] - left[2]};
      const double m =
          KsDistance(left, totals.data(), present) + KsDistance(right, totals.data(), present);
      if (RoundMerit(m) > best_rounded) {
        best_rounded = RoundMerit(m);
        best_symbol = sym;
        merit = m;
      }
    }
    ASSERT_EQ(t.has_value(), merit.has_value()) << "trial " << trial;
    if (!t) continue;
    EXPECT_EQ(t->symbol, best_symbol) << "trial " << trial;
    EXPECT_EQ(t->merit, *merit) << "trial " << trial;
  }
}

TEST(NumericCounts, AddRemoveAndMergeKeepSortedDistinctEntries) {
  std::mt19937_64 rng(3);
  NumericCounts a(3), b(3);
  std::vector<std::pair<double, ClassId>> added;
  for (int i = 0; i < 2000; ++i) {
    const double v = static_cast<double>(rng() % 300);
    const ClassId c = static_cast<ClassId>(rng() % 3);
    (i % 2 ? a : b).Add(v, c);
    added.emplace_back(v, c);
  }
  std::vector<ValueClassCount> merged;
  NumericCounts::MergeEntries(a.Entries(), b.Entries(), merged);
  NumericCounts m = NumericCounts::FromSorted(3, merged);
  for (std::size_t i = 0; i < added.size(); i += 2) m.Remove(added[i].first, added[i].second);
  std::vector<ValueClassCount> e = m.Entries();
  std::uint64_t total = 0;
  for (std::size_t i = 0; i < e.size(); ++i) {
    total += e[i].count;
    EXPECT_GT(e[i].count, 0u);
    if (i) {
      EXPECT_TRUE(e[i - 1].value < e[i].value ||
                  (e[i - 1].value == e[i].value && e[i - 1].cls < e[i].cls));
    }
  }
  EXPECT_EQ(total, added.size() / 2);
  // No chunk splits a value, and the summaries are exact.
  const auto& chunks = m.chunks();
  for (std::size_t i = 0; i + 1 < chunks.size(); ++i) {
    EXPECT_LT(chunks[i].entries.back().value, chunks[i + 1].entries.front().value);
  }
  for (std::size_t ci = 0; ci < chunks.size(); ++ci) {
    std::vector<std::uint32_t> totals(3, 0), max_at(3, 0);
    for (const auto& x : chunks[ci].entries) {
      totals[x.cls] += x.count;
      max_at[x.cls] = std::max(max_at[x.cls], x.count);
    }
    EXPECT_EQ(std::vector<std::uint32_t>(m.class_totals(ci), m.class_totals(ci) + 3), totals);
    for (int k = 0; k < 3; ++k) EXPECT_GE(m.max_at_value(ci)[k], max_at[k]);
  }
}

TEST(NumericCounts, AddClassKeepsEverySummaryAndCountsTheNewClass) {
  NumericCounts n(2);
  for (int i = 0; i < 1200; ++i) n.Add(static_cast<double>(i % 400), static_cast<ClassId>(i / 700));
  ASSERT_GT(n.chunks().size(), 1u);
  std::vector<std::vector<std::uint32_t>> totals, max_at;
  for (std::size_t i = 0; i < n.chunks().size(); ++i) {
    totals.emplace_back(n.class_totals(i), n.class_totals(i) + 2);
    max_at.emplace_back(n.max_at_value(i), n.max_at_value(i) + 2);
  }
  n.AddClass();
  for (std::size_t i = 0; i < n.chunks().size(); ++i) {
    EXPECT_EQ(std::vector<std::uint32_t>(n.class_totals(i), n.class_totals(i) + 3),
              (std::vector<std::uint32_t>{totals[i][0], totals[i][1], 0}));
    EXPECT_EQ(std::vector<std::uint32_t>(n.max_at_value(i), n.max_at_value(i) + 3),
              (std::vector<std::uint32_t>{max_at[i][0], max_at[i][1], 0}));
  }
  // The new class is counted like the others.
  n.Add(3.0, 2);
  n.Add(3.0, 2);
  std::uint32_t new_class = 0;
  for (std::size_t i = 0; i < n.chunks().size(); ++i) {
    std::vector<std::uint32_t> t(3, 0);
    for (const auto& e : n.chunks()[i].entries) t[e.cls] += e.count;
    EXPECT_EQ(std::vector<std::uint32_t>(n.class_totals(i), n.class_totals(i) + 3), t);
    new_class += n.class_totals(i)[2];
    if (t[2] > 0) {
      EXPECT_EQ(n.max_at_value(i)[2], 2u);
    }
  }
  EXPECT_EQ(new_class, 2u);
}

// AddSorted gives the very entries and summaries that adding one at a time gives: batches of
// every size (one, a few, more than a chunk holds), repeats inside a batch, an empty start.
TEST(NumericCounts, AddSortedEqualsAddingOneByOne) {
  std::mt19937_64 rng(41);
  for (int trial = 0; trial < 40; ++trial) {
    NumericCounts one(4), batch(4);
    for (int round = 0; round < 12; ++round) {
      const std::size_t n = trial % 4 == 0 ? 1 : 1 + rng() % (trial % 2 ? 40 : 700);
      std::vector<SortKey> xs;
      for (std::size_t i = 0; i < n; ++i) {
        xs.push_back({static_cast<double>(rng() % 500) / 4, static_cast<ClassId>(rng() % 4),
                      static_cast<InstanceId>(i)});
      }
      for (const SortKey& x : xs) one.Add(x.value, x.cls);
      std::sort(xs.begin(), xs.end());
      batch.AddSorted(xs);
      ASSERT_EQ(batch.chunks().size() > 0, one.chunks().size() > 0);
      const std::vector<ValueClassCount> a = one.Entries(), b = batch.Entries();
      ASSERT_EQ(a.size(), b.size()) << trial << "/" << round;
      for (std::size_t i = 0; i < a.size(); ++i) {
        ASSERT_EQ(a[i].value, b[i].value);
        ASSERT_EQ(a[i].cls, b[i].cls);
        ASSERT_EQ(a[i].count, b[i].count);
      }
      // Every chunk of the batched counts: within its size bounds, no value split, a short
      // unsorted tail, exact totals, and maxima that bound the true ones; once sorted, no tail
      // and exact maxima, and the same entries.
      CheckChunks(batch, /*sorted=*/false);
      NumericCounts sorted = batch;
      sorted.SortChunks();
      CheckChunks(sorted, /*sorted=*/true);
      // Sorting keeps the chunks (the search's tie ranks rely on it) and what they count.
      ASSERT_EQ(sorted.chunks().size(), batch.chunks().size());
      for (std::size_t ci = 0; ci < batch.chunks().size(); ++ci) {
        ASSERT_EQ(sorted.last_value(ci), batch.last_value(ci));
      }
      const std::vector<ValueClassCount> c = sorted.Entries();
      ASSERT_EQ(c.size(), b.size());
      for (std::size_t i = 0; i < c.size(); ++i) {
        ASSERT_EQ(c[i].value, b[i].value);
        ASSERT_EQ(c[i].cls, b[i].cls);
        ASSERT_EQ(c[i].count, b[i].count);
      }
    }
  }
}

// Counts that grow a few entries at a time, as a node's do iteration after iteration, hold
// little more memory than their entries: chunks grow by an eighth, and both halves of a split
// are copied out (vector doubling and a split half that kept the whole chunk's buffer held
// 46 % more than the entries in the incremental tree of paper10k).
TEST(NumericCounts, CountsGrownInSmallBatchesKeepLittleSlack) {
  std::mt19937_64 rng(43);
  for (const bool one_at_a_time : {false, true}) {
    NumericCounts counts(3);
    for (int round = 0; round < 2000; ++round) {
      std::vector<SortKey> xs;
      for (int i = 0; i < 10; ++i) {
        xs.push_back({static_cast<double>(rng() % 1000000), static_cast<ClassId>(rng() % 3),
                      static_cast<InstanceId>(i)});
      }
      std::sort(xs.begin(), xs.end());
      if (one_at_a_time) {
        for (const SortKey& x : xs) counts.Add(x.value, x.cls);
      } else {
        counts.AddSorted(xs);
      }
    }
    ASSERT_GT(counts.num_entries(), 19000u);
    std::size_t capacity = 0;
    for (const auto& c : counts.chunks()) capacity += c.entries.capacity();
    EXPECT_LT(static_cast<double>(capacity), 1.2 * static_cast<double>(counts.num_entries()))
        << (one_at_a_time ? "Add" : "AddSorted");
  }
}

// CountInRange is the count of the entries in [lo, hi), however the range falls on the chunks:
// inside one, across several (the middle ones counted by their totals), from -infinity, past
// the last value, on a value exactly, and empty.
TEST(NumericCounts, CountInRangeIsTheCountOfTheEntriesInTheRange) {
  std::mt19937_64 rng(47);
  const std::vector<std::pair<bool, int>> cases = {
      {false, 600}, {false, 5000}, {true, 600}, {true, 5000}};
  for (const auto& [tails, distinct] : cases) {
    // Added one at a time, or in batches as a large node's are, which leaves unsorted tails.
    NumericCounts counts(3);
    std::vector<double> values;
    for (int i = 0; i < 4000;) {
      const int size = !tails ? 1 : i < 2000 ? 2000 : 1 + static_cast<int>(rng() % 3);
      std::vector<SortKey> keys;
      for (int k = 0; k < size; ++k, ++i) {
        keys.push_back({static_cast<double>(rng() % distinct), static_cast<ClassId>(rng() % 3), 0});
        values.push_back(keys.back().value);
      }
      std::sort(keys.begin(), keys.end());
      if (tails) {
        counts.AddSorted(keys);
      } else {
        counts.Add(keys[0].value, keys[0].cls);
      }
    }
    ASSERT_GE(counts.chunks().size(), 8u);
    std::size_t with_tails = 0;
    for (std::size_t ci = 0; ci < counts.chunks().size(); ++ci) {
      with_tails += counts.unsorted(ci) > 0;
    }
    ASSERT_EQ(with_tails > 0, tails);
    auto brute = [&](double lo, double hi) {
      std::uint64_t n = 0;
      for (const double v : values) n += v >= lo && v < hi;
      return n;
    };
    const double inf = std::numeric_limits<double>::infinity();
    std::vector<std::pair<double, double>> ranges = {{-inf, inf},
                                                     {-inf, 0},
                                                     {-inf, 1},
                                                     {0, 1},
                                                     {-1, distinct + 1.0},
                                                     {distinct - 1.0, inf},
                                                     {distinct + 5.0, inf},
                                                     {3, 3},
                                                     {7, 2}};
    // From each chunk's first sorted value, below which its tail may hold some.
    for (std::size_t ci = 0; ci < counts.chunks().size(); ++ci) {
      const double front = counts.chunks()[ci].entries.front().value;
      ranges.emplace_back(front, inf);
      ranges.emplace_back(front, counts.last_value(ci) + 1);
    }
    for (int r = 0; r < 200; ++r) {
      const double lo = static_cast<double>(rng() % distinct) - (r % 2 ? 0.5 : 0);
      ranges.emplace_back(lo, lo + static_cast<double>(rng() % distinct));
      ranges.emplace_back(-inf, lo);
    }
    for (const auto& [lo, hi] : ranges) {
      EXPECT_EQ(counts.CountInRange(lo, hi), brute(lo, hi))
          << "[" << lo << ", " << hi << ") of " << distinct << " values"
          << (tails ? ", with tails" : "");
    }
  }
}

}  // namespace
}  // namespace oldex::iti::internal
