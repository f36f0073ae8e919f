// SortKeys against std::sort with the same order, on the inputs a radix sort can get wrong:
// negative values, -0 and +0, infinities, values that share their high bytes or differ only in
// their lowest bits, one value for most keys, many classes and class ids past one byte; and
// MergeRuns against one sort of the same keys.
#include "common/iti/sort_keys.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace oldex::iti::internal {
namespace {

// (value, class) of each key in order, -0 read as +0 (operator< has them equal).
std::vector<std::pair<double, ClassId>> Order(const std::vector<SortKey>& keys) {
  std::vector<std::pair<double, ClassId>> out;
  for (const SortKey& k : keys) out.emplace_back(k.value == 0 ? 0.0 : k.value, k.cls);
  return out;
}

// Ids sorted, to check that a sort keeps every key.
std::vector<InstanceId> Ids(const std::vector<SortKey>& keys) {
  std::vector<InstanceId> ids;
  for (const SortKey& k : keys) ids.push_back(k.id);
  std::sort(ids.begin(), ids.end());
  return ids;
}

void ExpectSortsLikeStdSort(std::vector<SortKey> keys) {
  std::vector<SortKey> expected = keys;
  std::sort(expected.begin(), expected.end());
  SortKeys(keys);
  EXPECT_EQ(Order(keys), Order(expected));
  EXPECT_EQ(Ids(keys), Ids(expected));
}

std::vector<SortKey> RandomKeys(std::size_t n, std::uint32_t seed, auto value, ClassId classes) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<ClassId> cls(0, classes - 1);
  std::vector<SortKey> keys;
  for (std::size_t i = 0; i < n; ++i) {
    keys.push_back({value(rng), cls(rng), static_cast<InstanceId>(i)});
  }
  return keys;
}

TEST(SortKeys, OrdersByValueThenClassAtEverySize) {
  for (std::size_t n : {0, 1, 2, 63, 64, 65, 255, 256, 257, 1000, 20000, 200000}) {
    SCOPED_TRACE(n);
    ExpectSortsLikeStdSort(RandomKeys(
        n, 7, [](std::mt19937& r) { return std::normal_distribution<double>(0, 50)(r); }, 3));
  }
}

TEST(SortKeys, NegativeZeroIsZeroAndInfinitiesAreAtTheEnds) {
  const double inf = std::numeric_limits<double>::infinity();
  const double specials[] = {-inf, -1e300, -1.0, -5e-324, -0.0, 0.0, 5e-324, 1.0, 1e300, inf};
  auto keys = RandomKeys(
      3000, 11,
      [&](std::mt19937& r) {
        return specials[std::uniform_int_distribution<std::size_t>(0, 9)(r)];
      },
      4);
  // Order() reads -0 as +0: equal orders mean the zeros of one class sit together, so the value
  // counts see one (0, class) entry.
  ExpectSortsLikeStdSort(keys);
}

TEST(SortKeys, ValuesThatShareTheirHighBytesAndManyClasses) {
  // Values rounded to 0.01 in a narrow range (as the paper's angles are): most keys repeat.
  ExpectSortsLikeStdSort(RandomKeys(
      50000, 3,
      [](std::mt19937& r) {
        return std::round(std::uniform_real_distribution<double>(10, 12)(r) * 100) / 100;
      },
      9));
  // Class ids past one byte, and a single value for everything.
  ExpectSortsLikeStdSort(RandomKeys(
      5000, 5, [](std::mt19937&) { return 42.5; }, 70000));
}

TEST(SortKeys, ValuesThatDifferOnlyInTheirLowestBits) {
  // 1 + k ulp: the keys share all but their last 18 bits, so the buckets nest.
  ExpectSortsLikeStdSort(RandomKeys(
      30000, 13,
      [](std::mt19937& r) {
        const auto k = std::uniform_int_distribution<std::uint64_t>(0, (1 << 18) - 1)(r);
        return std::bit_cast<double>(std::bit_cast<std::uint64_t>(1.0) + k);
      },
      5));
  // Two values one ulp apart, many keys of each: the last bucket pass is on the lowest bit.
  ExpectSortsLikeStdSort(RandomKeys(
      4000, 17, [](std::mt19937& r) { return r() % 2 == 0 ? 3.0 : std::nextafter(3.0, 4.0); }, 7));
}

TEST(SortKeys, OneValueForMostKeysAndSpreadValuesForTheRest) {
  ExpectSortsLikeStdSort(RandomKeys(
      20000, 19,
      [](std::mt19937& r) {
        return r() % 10 == 0 ? std::uniform_real_distribution<double>(-1e6, 1e6)(r) : 0.25;
      },
      3));
}

TEST(MergeRuns, MergingSortedRunsGivesTheSortOfTheirUnion) {
  for (std::size_t runs : {1, 2, 3, 8, 13}) {
    SCOPED_TRACE(runs);
    std::vector<SortKey> keys, all;
    std::vector<std::size_t> ends;
    for (std::size_t r = 0; r < runs; ++r) {
      auto run = RandomKeys(
          100 + 37 * r, static_cast<std::uint32_t>(r),
          [](std::mt19937& g) { return std::uniform_int_distribution<int>(-20, 20)(g) * 0.5; }, 3);
      for (SortKey& k : run) k.id += static_cast<InstanceId>(keys.size());
      std::sort(run.begin(), run.end());
      keys.insert(keys.end(), run.begin(), run.end());
      ends.push_back(keys.size());
    }
    all = keys;
    std::sort(all.begin(), all.end());
    std::vector<SortKey> scratch;
    MergeRuns(keys, ends, scratch);
    EXPECT_EQ(Order(keys), Order(all));
    EXPECT_EQ(Ids(keys), Ids(all));
  }
}

}  // namespace
}  // namespace oldex::iti::internal
