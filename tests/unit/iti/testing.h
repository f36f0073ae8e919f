// testing.h — helpers shared by the ITI tests: the reference data, random data sets, and a
// reader for the tree text format that the golden files use.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "common/dataset/dataset.h"
#include "common/iti/inducer.h"
#include "common/iti/tree.h"

namespace oldex::iti::testing {

// ReferencePath is a file under tests/data (the build records where that is;
// OLDEX_REFERENCE_DIR in the environment overrides it).
std::string ReferencePath(const std::string& relative);

// LoadReference reads a C4.5 data set under tests/data; fails the test on error.
dataset::Dataset LoadReference(const std::string& data, const std::string& names);

// TextNode is one line of the tree text format: a test "attr < cut" or a leaf "-> class",
// with its depth and counts.
struct TextNode {
  int depth = 0;
  bool leaf = false;
  std::string attribute;  // tests
  double cut = 0;         // tests
  std::string label;      // leaves
  std::vector<std::uint64_t> counts;
};
std::vector<TextNode> ParseTreeText(const std::string& text);

// ExpectSameTree compares `tree` with a parsed text tree: shape, tests, cuts within
// `cut_tolerance`, counts (in sorted class-name order, as the text format lists them).
void ExpectSameTree(const Tree& tree, const std::vector<TextNode>& expected, double cut_tolerance);

// RandomSpec describes a random data set for property tests.
struct RandomSpec {
  int numeric = 3;
  int symbolic = 0;
  int classes = 2;
  int rows = 60;
  int distinct = 8;    // values per numeric attribute: small => many duplicates/ties
  double missing = 0;  // probability a value is missing
  double noise = 0.2;  // probability the label is random
};
Schema RandomSchema(const RandomSpec& spec);
std::vector<Instance> RandomInstances(const Schema& schema, const RandomSpec& spec,
                                      std::mt19937_64& rng);

// ShuffleAdd feeds `xs` to a new inducer in a random order and random chunk sizes.
Inducer IncrementalBuild(const Schema& schema, std::vector<Instance> xs, std::mt19937_64& rng,
                         InducerOptions options = {});

// Diff describes how two trees differ ("" when equal): first differing node, in words.
std::string Diff(const Tree& a, const Tree& b);

}  // namespace oldex::iti::testing
