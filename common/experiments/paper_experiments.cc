#include "common/experiments/paper_experiments.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>

#include "common/context/delimiter.h"
#include "common/iti/inducer.h"

namespace oldex::experiments {
namespace {

using experiments::SimulatedSequence;

// The simulator's sequences as ITI instances under one fixed schema (theta2/theta3 × 15).
struct Data {
  iti::Schema schema;
  std::vector<iti::Instance> instances;
  std::vector<int> repetition;
};

const std::vector<std::string> kBothJoints = {"theta2", "theta3"};

// ToData lays the sequences out over the attributes of `joints` (a joint a sequence lacks is
// missing; one it has but `joints` lacks is dropped).
Data ToData(const std::vector<SimulatedSequence>& seqs, const std::vector<std::string>& labels,
            const std::vector<std::string>& joints = kBothJoints) {
  std::vector<iti::Attribute> attributes;
  for (const std::string& j : joints) {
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
      const auto at = std::find(joints.begin(), joints.end(), s.sequence.joints[j]);
      if (at == joints.end()) continue;
      const std::size_t base =
          static_cast<std::size_t>(at - joints.begin()) * behavior::kDefaultFrames;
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

// TreeAccuracy is the share of `xs[i]`, i in `which`, that `tree` labels right (NaN if none).
double TreeAccuracy(const iti::Tree& tree, const std::vector<iti::Instance>& xs,
                    const std::vector<std::size_t>& which) {
  if (which.empty()) return std::nan("");
  std::size_t right = 0;
  for (std::size_t i : which) right += tree.Classify(xs[i]).label == xs[i].label;
  return static_cast<double>(right) / static_cast<double>(which.size());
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
  const Data train = ToData(experiments::Simulate({.seed = train_seed}), labels);
  const Data test = ToData(experiments::Simulate({.seed = test_seed}), labels);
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
      ToData(experiments::Simulate({.seed = seed, .behaviors = behavior::kDriftSubset}),
             behavior::kDriftSubset);
  const Data test =
      ToData(experiments::Simulate({.seed = test_seed, .behaviors = behavior::kDriftSubset}),
             behavior::kDriftSubset);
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
  Data d = ToData(experiments::Simulate({.seed = seed, .behaviors = behavior::kDriftSubset}),
                  behavior::kDriftSubset);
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
  context::Delimiter oldex({.rule = context::Rule::kPaper});
  const auto data = experiments::Simulate({.seed = seed, .behaviors = behavior::kDriftSubset});
  for (const context::ContextEvent& e : experiments::DelimitRepetitions(data, oldex)) {
    if (e.kind == context::EventKind::kDrift) return e.iteration - 1;  // repetitions from 0
  }
  return -1;
}

std::vector<TableTwoRow> TableTwo(std::uint64_t seed, int break_at, int folds) {
  const auto labels = Labels({});
  std::vector<TableTwoRow> rows;
  for (experiments::Broken broken :
       {experiments::Broken::kNone, experiments::Broken::kOne, experiments::Broken::kBoth}) {
    const auto run = experiments::Simulate({.seed = seed, .break_at = break_at, .broken = broken});
    const Data full = ToData(run, labels), elbowless = ToData(run, labels, {"theta2"});
    std::vector<std::size_t> order(run.size());
    std::iota(order.begin(), order.end(), 0);
    std::mt19937_64 rng(seed);
    std::shuffle(order.begin(), order.end(), rng);
    auto has_elbow = [&](std::size_t i) { return run[i].sequence.joints.size() == 2; };
    // Without a breakdown the run has no damaged sequences: those of an independent run in
    // which both robots break stand in for the damaged test set (the same for every fold).
    const bool intact = broken == experiments::Broken::kNone;
    const auto other = experiments::Simulate(
        {.seed = seed + 1000, .break_at = break_at, .broken = experiments::Broken::kBoth});
    const Data other_full = ToData(other, labels),
               other_elbowless = ToData(other, labels, {"theta2"});
    std::vector<std::size_t> other_damaged;
    for (std::size_t i = 0; i < other.size(); ++i) {
      if (other[i].sequence.joints.size() == 1) other_damaged.push_back(i);
    }
    std::vector<double> acc[2][3];  // per fold
    for (int k = 0; k < folds; ++k) {
      std::vector<iti::Instance> train_original, train_damaged, train_all;
      std::vector<std::size_t> test[2];
      for (std::size_t n = 0; n < order.size(); ++n) {
        const std::size_t i = order[n];
        const bool elbow = has_elbow(i);
        if (static_cast<int>(n % static_cast<std::size_t>(folds)) == k) {
          test[elbow ? 0 : 1].push_back(i);
          continue;
        }
        (elbow ? train_original : train_damaged)
            .push_back(elbow ? full.instances[i] : elbowless.instances[i]);
        train_all.push_back(elbowless.instances[i]);
      }
      if (intact) test[1] = other_damaged;
      std::optional<iti::Tree> model[3];
      if (!train_original.empty()) {
        model[0] = iti::Inducer::BuildBatch(full.schema, train_original)->Snapshot();
      }
      if (!train_damaged.empty()) {
        model[1] = iti::Inducer::BuildBatch(elbowless.schema, train_damaged)->Snapshot();
        model[2] = iti::Inducer::BuildBatch(elbowless.schema, train_all)->Snapshot();
      }
      for (int t = 0; t < 2; ++t) {
        const bool external = intact && t == 1;
        for (int m = 0; m < 3; ++m) {
          if (!model[m] || test[t].empty()) continue;
          const Data& d =
              m == 0 ? (external ? other_full : full) : (external ? other_elbowless : elbowless);
          acc[t][m].push_back(TreeAccuracy(*model[m], d.instances, test[t]));
        }
      }
    }
    TableTwoRow row;
    row.broken = broken;
    for (int t = 0; t < 2; ++t) {
      for (int m = 0; m < 3; ++m) {
        const std::vector<double>& v = acc[t][m];
        if (v.empty()) continue;
        Cell& c = row.cells[t][m];
        c.available = true;
        c.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
        double ss = 0;
        for (double x : v) ss += (x - c.mean) * (x - c.mean);
        c.sd = v.size() > 1 ? std::sqrt(ss / static_cast<double>(v.size() - 1)) : 0;
      }
    }
    rows.push_back(row);
  }
  return rows;
}

std::optional<DriftTrees> FirstDrift(std::uint64_t seed, std::uint64_t test_seed,
                                     const context::DelimiterOptions& options) {
  context::Delimiter oldex(options);
  const auto run = experiments::Simulate({.seed = seed, .behaviors = behavior::kDriftSubset});
  const auto events = experiments::DelimitRepetitions(run, oldex);
  const auto drift = std::find_if(events.begin(), events.end(), [](const context::ContextEvent& e) {
    return e.kind == context::EventKind::kDrift;
  });
  if (drift == events.end()) return std::nullopt;
  const Data train = ToData(run, behavior::kDriftSubset);
  const Data test =
      ToData(experiments::Simulate({.seed = test_seed, .behaviors = behavior::kDriftSubset}),
             behavior::kDriftSubset);
  // The delimiter's trees are over its own schema; lay the test data out by attribute name.
  auto accuracy = [&](const DriftContext& d) {
    const iti::Schema& schema = d.tree.schema();
    std::vector<iti::Instance> xs;
    std::vector<std::size_t> same;
    for (std::size_t i = 0; i < test.instances.size(); ++i) {
      const iti::Instance& x = test.instances[i];
      iti::Instance y{std::vector<double>(schema.num_attributes(), iti::kMissing),
                      *schema.ClassIndex(test.schema.classes()[x.label])};
      for (std::size_t a = 0; a < test.schema.num_attributes(); ++a) {
        if (auto at = schema.AttributeIndex(test.schema.attributes()[a].name)) {
          y.values[*at] = x.values[a];
        }
      }
      if (test.repetition[i] >= d.first_repetition && test.repetition[i] <= d.last_repetition) {
        same.push_back(i);
      }
      xs.push_back(std::move(y));
    }
    return TreeAccuracy(d.tree, xs, same);
  };
  auto context_of = [&](int id) {
    const context::Context& c = oldex.contexts()[static_cast<std::size_t>(id)];
    DriftContext d{c.spans.front().first - 1, c.spans.back().last - 1,
                   c.final_tree ? *c.final_tree : oldex.CurrentTree(), 0};
    d.same_context_accuracy = accuracy(d);
    return d;
  };
  DriftTrees out{context_of(drift->from_context),
                 context_of(drift->to_context),
                 iti::Tree(train.schema, iti::Metric::kKs),
                 drift->iteration - 1,
                 drift->old_tests,
                 drift->new_tests};
  std::vector<iti::Instance> xs;
  for (std::size_t i = 0; i < train.instances.size(); ++i) {
    if (train.repetition[i] >= out.before.first_repetition &&
        train.repetition[i] <= out.repetition) {
      xs.push_back(train.instances[i]);
    }
  }
  out.trigger = iti::Inducer::BuildBatch(train.schema, xs, {.metric = options.metric})->Snapshot();
  return out;
}

}  // namespace oldex::experiments
