// The one check against ITI 3.10 itself: our trees must be the original program's trees.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <random>
#include <sstream>

#include "common/iti/render.h"
#include "tests/unit/iti/testing.h"

namespace oldex::iti {
namespace {

using testing::ExpectSameTree;
using testing::LoadReference;
using testing::ParseTreeText;
using testing::ReferencePath;

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Tree BatchTree(const dataset::Dataset& d) {
  auto iti = Inducer::BuildBatch(d.schema, d.instances);
  EXPECT_TRUE(iti.ok()) << iti.status();
  return iti->Snapshot();
}

TEST(Synth300, BatchTreeEqualsIti310) {
  const auto d = LoadReference("iti-golden/synth300/train.data", "iti-golden/synth300/names");
  const Tree tree = BatchTree(d);
  ExpectSameTree(tree, ParseTreeText(Slurp(ReferencePath("iti-golden/synth300/expected_tree.txt"))),
                 0.005);
  EXPECT_EQ(tree.num_tests(), 50u);
  EXPECT_EQ(tree.num_leaves(), 51u);
  EXPECT_EQ(tree.depth(), 12u);
}

TEST(Synth300, TextRenderingIsByteIdenticalToTheGoldenFile) {
  const auto d = LoadReference("iti-golden/synth300/train.data", "iti-golden/synth300/names");
  EXPECT_EQ(ToText(BatchTree(d)), Slurp(ReferencePath("iti-golden/synth300/expected_tree.txt")));
}

TEST(Synth300, IncrementalTreeEqualsIti310InAnyOrder) {
  const auto d = LoadReference("iti-golden/synth300/train.data", "iti-golden/synth300/names");
  const auto expected =
      ParseTreeText(Slurp(ReferencePath("iti-golden/synth300/expected_tree.txt")));
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE(seed);
    std::mt19937_64 rng(seed);
    Inducer iti = testing::IncrementalBuild(d.schema, d.instances, rng);
    ExpectSameTree(iti.Snapshot(), expected, 0.005);
  }
  // One instance at a time in file order, too.
  Inducer iti(d.schema);
  for (const Instance& x : d.instances) ASSERT_TRUE(iti.Add(x).ok());
  ExpectSameTree(iti.Snapshot(), expected, 0.005);
}

TEST(Synth300, TestAccuracyIs79Point5Percent) {
  const auto train = LoadReference("iti-golden/synth300/train.data", "iti-golden/synth300/names");
  const auto test = LoadReference("iti-golden/synth300/test.data", "iti-golden/synth300/names");
  const Tree tree = BatchTree(train);
  int right = 0;
  for (const Instance& x : test.instances) right += tree.Classify(x).label == x.label;
  EXPECT_EQ(test.instances.size(), 200u);
  EXPECT_EQ(right, 159);  // 79.5 %
}

TEST(Pima, TestsAreTheCProgramsTests) {
  const auto d = LoadReference("iti-golden/pima/pima.data", "iti-golden/pima/names");
  const Tree tree = BatchTree(d);
  std::vector<std::string> ours;
  for (const TreeNode& n : tree.nodes()) {
    if (n.is_leaf) continue;
    char cut[32];
    std::snprintf(cut, sizeof cut, "%.2f", n.test.cut);
    ours.push_back(tree.schema().attributes()[n.test.attribute].name + " < " + cut);
  }
  std::sort(ours.begin(), ours.end());
  std::vector<std::string> expected;
  std::istringstream in(Slurp(ReferencePath("iti-golden/pima/c_iti310_tests_sorted.txt")));
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) expected.push_back(line);
  }
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(expected.size(), 143u);
  EXPECT_EQ(ours, expected);
  EXPECT_EQ(tree.DescribeTest(tree.root().test), "glucose < 127.5");
}

TEST(Pima, WholeTreeEqualsExpected) {
  const auto d = LoadReference("iti-golden/pima/pima.data", "iti-golden/pima/names");
  const auto expected = ParseTreeText(Slurp(ReferencePath("iti-golden/pima/expected_tree.txt")));
  ExpectSameTree(BatchTree(d), expected, 0.005);
  std::mt19937_64 rng(7);
  Inducer iti = testing::IncrementalBuild(d.schema, d.instances, rng);
  ExpectSameTree(iti.Snapshot(), expected, 0.005);
}

}  // namespace
}  // namespace oldex::iti
