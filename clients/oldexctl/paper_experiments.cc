#include "clients/oldexctl/paper_experiments.h"

#include <algorithm>
#include <map>

#include "common/iti/inducer.h"
#include "common/oldex/delimiter.h"

namespace oldex::oldexctl {
namespace {

using behavior::SimulatedSequence;

// The simulator's sequences as ITI instances under one fixed schema (theta2/theta3 × 15).
struct Data {
  iti::Schema schema;
  std::vector<iti::Instance> instances;
  std::vector<int> repetition;
};

Data ToData(const std::vector<SimulatedSequence>& seqs, const std::vector<std::string>& labels) {
  std::vector<iti::Attribute> attributes;
  for (const char* j : {"theta2", "theta3"}) {
    for (int f = 1; f <= behavior::kDefaultFrames; ++f) {
      attributes.push_back(iti::Attribute::Numeric(behavior::AttributeName(j, f)));
    }
  }
  Data d{iti::Schema(std::move(attributes), labels), {}, {}};
  for (const SimulatedSequence& s : seqs) {
    iti::Instance x;
    x.label = *d.schema.ClassIndex(s.sequence.label);
    x.values.assign(d.schema.num_attributes(), iti::kMissing);
    for (std::size_t j = 0; j < s.sequence.joints.size(); ++j) {
      const std::size_t base = s.sequence.joints[j] == "theta2" ? 0 : behavior::kDefaultFrames;
      for (int f = 0; f < behavior::kDefaultFrames; ++f) {
        x.values[base + static_cast<std::size_t>(f)] =
            s.sequence.angles[j][static_cast<std::size_t>(f)];
      }
    }
    d.instances.push_back(std::move(x));
    d.repetition.push_back(s.sequence.iteration);
  }
  return d;
}

std::vector<std::string> Labels(const std::vector<std::string>& behaviors) {
  if (!behaviors.empty()) return behaviors;
  std::vector<std::string> all;
  for (const auto& b : behavior::PaperBehaviors()) all.push_back(b.name);
  return all;
}

// Accuracy of a tree trained on the instances whose repetition `train` accepts, on the test
// instances whose repetition `test` accepts.
template <typename Train, typename Test>
double Accuracy(const Data& train_data, const Data& test_data, const Train& train,
                const Test& test) {
  std::vector<iti::Instance> xs;
  for (std::size_t i = 0; i < train_data.instances.size(); ++i) {
    if (train(train_data.repetition[i])) xs.push_back(train_data.instances[i]);
  }
  auto iti = iti::Inducer::BuildBatch(train_data.schema, xs);
  const iti::Tree tree = iti->Snapshot();
  std::size_t right = 0, n = 0;
  for (std::size_t i = 0; i < test_data.instances.size(); ++i) {
    if (!test(test_data.repetition[i])) continue;
    ++n;
    right += tree.Classify(test_data.instances[i]).label == test_data.instances[i].label;
  }
  return n ? static_cast<double>(right) / static_cast<double>(n) : 0;
}

}  // namespace

std::vector<RepetitionAccuracy> AccuracyByRepetition(std::uint64_t train_seed,
                                                     std::uint64_t test_seed) {
  const auto labels = Labels({});
  const Data train = ToData(behavior::Simulate({.seed = train_seed}), labels);
  const Data test = ToData(behavior::Simulate({.seed = test_seed}), labels);
  std::vector<RepetitionAccuracy> out;
  for (int r = 0; r < 20; ++r) {
    out.push_back(
        {r, Accuracy(
                train, test, [](int) { return true; }, [r](int rep) { return rep == r; })});
  }
  return out;
}

std::vector<OutOfContextPoint> OutOfContext(std::uint64_t seed, std::uint64_t test_seed) {
  const Data train =
      ToData(behavior::Simulate({.seed = seed, .behaviors = kDriftSubset}), kDriftSubset);
  const Data test =
      ToData(behavior::Simulate({.seed = test_seed, .behaviors = kDriftSubset}), kDriftSubset);
  constexpr int kReps = 20;
  std::vector<OutOfContextPoint> out;
  for (int percent = 10; percent <= 90; percent += 10) {
    const int k = percent * kReps / 100;  // repetitions in the training context
    out.push_back({percent,
                   Accuracy(
                       train, test, [k](int r) { return r < k; }, [k](int r) { return r >= k; }),
                   Accuracy(
                       train, test, [k](int r) { return r >= kReps - k; },
                       [k](int r) { return r < kReps - k; })});
  }
  return out;
}

SliceOneResult SliceOne(std::uint64_t seed) {
  Data d = ToData(behavior::Simulate({.seed = seed, .behaviors = kDriftSubset}), kDriftSubset);
  std::vector<iti::Attribute> attributes = d.schema.attributes();
  attributes.push_back(iti::Attribute::Numeric("repetition"));
  const iti::Schema schema(std::move(attributes), d.schema.classes());
  for (std::size_t i = 0; i < d.instances.size(); ++i) {
    d.instances[i].values.push_back(d.repetition[i]);
  }
  const iti::Tree tree = iti::Inducer::BuildBatch(schema, d.instances)->Snapshot();
  SliceOneResult out;
  out.tests = tree.num_tests();
  const std::uint32_t time = static_cast<std::uint32_t>(schema.num_attributes() - 1);
  std::vector<int> depth(tree.nodes().size(), 0);
  for (std::size_t i = 0; i < tree.nodes().size(); ++i) {
    const iti::TreeNode& n = tree.nodes()[i];
    if (n.is_leaf) continue;
    depth[n.left] = depth[n.right] = depth[i] + 1;
    if (n.test.attribute != time) continue;
    out.cuts.push_back(n.test.cut);
    if (out.shallowest_depth < 0 || depth[i] < out.shallowest_depth)
      out.shallowest_depth = depth[i];
  }
  return out;
}

int FirstDelimiter(std::uint64_t seed) {
  context::Delimiter oldex;
  const auto data = behavior::Simulate({.seed = seed, .behaviors = kDriftSubset});
  for (const context::ContextEvent& e : behavior::DelimitRepetitions(data, oldex)) {
    if (e.kind == context::EventKind::kDrift) return e.iteration - 1;  // repetitions from 0
  }
  return -1;
}

}  // namespace oldex::oldexctl
