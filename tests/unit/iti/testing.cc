#include "tests/unit/iti/testing.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <numeric>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "common/iti/render.h"

namespace oldex::iti::testing {

std::string ReferencePath(const std::string& relative) {
  const char* env = std::getenv("OLDEX_REFERENCE_DIR");
  return absl::StrCat(env ? env : OLDEX_REFERENCE_DIR, "/", relative);
}

dataset::Dataset LoadReference(const std::string& data, const std::string& names) {
  dataset::ReadOptions options;
  options.names_path = ReferencePath(names);
  auto d = dataset::ReadDataset(ReferencePath(data), options);
  EXPECT_TRUE(d.ok()) << d.status();
  return d.ok() ? *std::move(d) : dataset::Dataset{};
}

std::vector<TextNode> ParseTreeText(const std::string& text) {
  std::vector<TextNode> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    TextNode n;
    std::size_t i = 0;
    while (line.compare(i, 2, "| ") == 0) {
      ++n.depth;
      i += 2;
    }
    const std::size_t bracket = line.find("  [", i);
    const std::string head = line.substr(i, bracket - i);
    if (head.rfind("-> ", 0) == 0) {
      n.leaf = true;
      n.label = head.substr(3);
    } else {
      const std::size_t lt = head.find(" < ");
      n.attribute = head.substr(0, lt);
      n.cut = std::stod(head.substr(lt + 3));
    }
    std::istringstream counts(line.substr(bracket + 3));
    std::uint64_t c;
    while (counts >> c) n.counts.push_back(c);
    out.push_back(std::move(n));
  }
  return out;
}

void ExpectSameTree(const Tree& tree, const std::vector<TextNode>& expected, double cut_tolerance) {
  const std::vector<TextNode> ours = ParseTreeText(ToText(tree));
  ASSERT_EQ(ours.size(), expected.size()) << "node count differs";
  for (std::size_t i = 0; i < ours.size(); ++i) {
    SCOPED_TRACE(absl::StrCat("node ", i, " (preorder)"));
    EXPECT_EQ(ours[i].depth, expected[i].depth);
    EXPECT_EQ(ours[i].leaf, expected[i].leaf);
    EXPECT_EQ(ours[i].attribute, expected[i].attribute);
    EXPECT_NEAR(ours[i].cut, expected[i].cut, cut_tolerance);
    EXPECT_EQ(ours[i].label, expected[i].label);
    EXPECT_EQ(ours[i].counts, expected[i].counts);
    if (::testing::Test::HasFailure()) return;  // one diverging node is enough to read
  }
}

Schema RandomSchema(const RandomSpec& spec) {
  std::vector<Attribute> attributes;
  for (int i = 0; i < spec.numeric; ++i)
    attributes.push_back(Attribute::Numeric(absl::StrCat("n", i)));
  for (int i = 0; i < spec.symbolic; ++i) {
    attributes.push_back(
        Attribute::Symbolic(absl::StrCat("s", i), {"red", "green", "blue", "amber"}));
  }
  std::vector<std::string> classes;
  for (int c = 0; c < spec.classes; ++c) classes.push_back(absl::StrCat("k", c));
  return Schema(std::move(attributes), std::move(classes));
}

std::vector<Instance> RandomInstances(const Schema& schema, const RandomSpec& spec,
                                      std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Instance> xs;
  for (int r = 0; r < spec.rows; ++r) {
    Instance x;
    double score = 0;
    for (std::size_t a = 0; a < schema.num_attributes(); ++a) {
      const Attribute& attr = schema.attributes()[a];
      double v;
      if (attr.kind == AttributeKind::kNumeric) {
        v = std::floor(u(rng) * spec.distinct) / 2.0;  // few distinct values: ties and duplicates
        score += v * (a % 2 ? 1 : -0.5);
      } else {
        v = std::floor(u(rng) * static_cast<double>(attr.symbols.size()));
        score += v;
      }
      x.values.push_back(u(rng) < spec.missing ? kMissing : v);
    }
    int label = static_cast<int>(std::fabs(score)) % spec.classes;
    if (u(rng) < spec.noise) label = static_cast<int>(u(rng) * spec.classes);
    x.label = static_cast<ClassId>(label);
    xs.push_back(std::move(x));
  }
  return xs;
}

Inducer IncrementalBuild(const Schema& schema, std::vector<Instance> xs, std::mt19937_64& rng,
                         InducerOptions options) {
  std::shuffle(xs.begin(), xs.end(), rng);
  Inducer iti(schema, options);
  std::size_t i = 0;
  while (i < xs.size()) {
    const std::size_t chunk = std::min<std::size_t>(xs.size() - i, 1 + rng() % 7);
    if (chunk == 1) {
      EXPECT_TRUE(iti.Add(xs[i]).ok());
    } else {
      EXPECT_TRUE(iti.AddBatch(std::span(xs).subspan(i, chunk)).ok());
    }
    i += chunk;
  }
  return iti;
}

std::string Diff(const Tree& a, const Tree& b) {
  if (a == b) return "";
  const std::string ta = ToText(a), tb = ToText(b);
  std::istringstream sa(ta), sb(tb);
  std::string la, lb;
  int line = 1;
  while (true) {
    const bool ga = static_cast<bool>(std::getline(sa, la));
    const bool gb = static_cast<bool>(std::getline(sb, lb));
    if (!ga && !gb) break;
    if (!ga || !gb || la != lb) {
      return absl::StrCat("line ", line, ":\n  ", ga ? la : "<end>", "\n  ", gb ? lb : "<end>");
    }
    ++line;
  }
  return "trees differ in merits or symbols only (text renderings are equal)";
}

}  // namespace oldex::iti::testing
