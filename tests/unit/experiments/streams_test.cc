#include "common/experiments/streams.h"

#include <gtest/gtest.h>

#include <map>
#include <set>

namespace oldex::experiments {
namespace {

using context::EventKind;

TEST(Stagger, FollowsTheConceptsOfEachBlock) {
  const Stream s = Stagger({.seed = 5, .concepts = "ABC", .per_concept = 300, .chunk = 30});
  ASSERT_EQ(s.examples.size(), 900u);
  EXPECT_EQ(s.chunks, 30);
  EXPECT_EQ(s.changes, (std::vector<int>{10, 20}));
  for (const StreamExample& x : s.examples) {
    const auto& v = x.example.values;
    const std::string size = std::get<std::string>(v.at("size"));
    const std::string color = std::get<std::string>(v.at("color"));
    const std::string shape = std::get<std::string>(v.at("shape"));
    const bool yes = x.block == 0   ? size == "small" && color == "red"
                     : x.block == 1 ? color == "green" || shape == "circle"
                                    : size != "small";
    ASSERT_EQ(x.example.label, yes ? "yes" : "no");
  }
}

TEST(Sea, LabelsFollowTheBlockThresholdUpToTheNoise) {
  const Stream s = Sea({.seed = 2, .per_concept = 5000, .chunk = 500, .noise = 0.1});
  ASSERT_EQ(s.examples.size(), 20000u);
  EXPECT_EQ(s.changes, (std::vector<int>{10, 20, 30}));
  const double theta[] = {8, 9, 7, 9.5};
  std::map<int, int> flipped;
  for (const StreamExample& x : s.examples) {
    const double f1 = std::get<double>(x.example.values.at("f1"));
    const double f2 = std::get<double>(x.example.values.at("f2"));
    flipped[x.block] += (f1 + f2 <= theta[x.block]) != (x.example.label == "yes");
  }
  for (const auto& [block, n] : flipped) {
    EXPECT_NEAR(n / 5000.0, 0.1, 0.015) << "block " << block;
  }
}

double Number(const StreamExample& x, const char* name) {
  return std::get<double>(x.example.values.at(name));
}

std::string Symbol(const StreamExample& x, const char* name) {
  return std::get<std::string>(x.example.values.at(name));
}

TEST(Agrawal, AttributesFollowTheGeneratorsRanges) {
  const Stream s = Agrawal({.seed = 4, .functions = {1}, .per_concept = 3000, .chunk = 100});
  ASSERT_EQ(s.examples.size(), 3000u);
  EXPECT_EQ(s.attributes, (std::vector<std::string>{"salary", "commission", "age", "elevel", "car",
                                                    "zipcode", "hvalue", "hyears", "loan"}));
  for (const StreamExample& x : s.examples) {
    const double salary = Number(x, "salary"), commission = Number(x, "commission");
    ASSERT_GE(salary, 20e3);
    ASSERT_LT(salary, 150e3);
    if (salary >= 75e3) {
      ASSERT_EQ(commission, 0);
    } else {
      ASSERT_GE(commission, 10e3);
      ASSERT_LT(commission, 75e3);
    }
    ASSERT_GE(Number(x, "age"), 20);
    ASSERT_LE(Number(x, "age"), 80);
    const int zip = std::stoi(Symbol(x, "zipcode").substr(3));
    ASSERT_GE(Number(x, "hvalue"), (9 - zip) * 50e3);
    ASSERT_LE(Number(x, "hvalue"), (9 - zip) * 150e3);
    ASSERT_GE(Number(x, "loan"), 0);
    ASSERT_LT(Number(x, "loan"), 500e3);
  }
}

TEST(Agrawal, LabelsFollowTheBlockFunctionUpToTheNoise) {
  // F1: age < 40 or age >= 60.  F3: by age band, elevel in {0,1}, {1,2,3}, {2,3,4}.
  // F7: 0.67 (salary + commission) - 0.2 loan - 20,000 > 0.
  const Stream s = Agrawal({.seed = 2, .functions = {1, 3, 7}, .per_concept = 4000, .chunk = 400});
  EXPECT_EQ(s.changes, (std::vector<int>{10, 20}));
  EXPECT_EQ(s.block_concepts, (std::vector<std::string>{"F1", "F3", "F7"}));
  std::map<int, int> flipped, yes;
  for (const StreamExample& x : s.examples) {
    const double age = Number(x, "age");
    const int elevel = Symbol(x, "elevel")[1] - '0';
    const double total = Number(x, "salary") + Number(x, "commission");
    const bool a = x.block == 0   ? age < 40 || age >= 60
                   : x.block == 1 ? (age < 40   ? elevel <= 1
                                     : age < 60 ? elevel >= 1 && elevel <= 3
                                                : elevel >= 2)
                                  : 0.67 * total - 0.2 * Number(x, "loan") - 20e3 > 0;
    flipped[x.block] += a != (x.example.label == "yes");
    yes[x.block] += x.example.label == "yes";
  }
  for (int block = 0; block < 3; ++block) {
    EXPECT_NEAR(flipped[block] / 4000.0, 0.05, 0.012) << "block " << block;
    EXPECT_GT(yes[block], 400) << "block " << block;  // both classes occur
    EXPECT_LT(yes[block], 3600) << "block " << block;
  }
}

// Nearest1 is the accuracy of 1-nearest-neighbour on `test` with `train` as memory, over the
// stream's numeric attributes: a concept that returns is recognised, a new one is not.
double Nearest1(const Stream& s, int train_block, int test_block) {
  std::vector<const StreamExample*> train, test;
  for (const StreamExample& x : s.examples) {
    if (x.block == train_block) train.push_back(&x);
    if (x.block == test_block) test.push_back(&x);
  }
  int right = 0;
  for (const StreamExample* t : test) {
    double best = 1e300;
    const StreamExample* nearest = nullptr;
    for (const StreamExample* m : train) {
      double d = 0;
      for (const std::string& a : s.attributes) {
        const double diff =
            std::get<double>(t->example.values.at(a)) - std::get<double>(m->example.values.at(a));
        d += diff * diff;
      }
      if (d < best) best = d, nearest = m;
    }
    right += nearest->example.label == t->example.label;
  }
  return static_cast<double>(right) / static_cast<double>(test.size());
}

TEST(Hyperplane, ALetterThatReturnsBringsItsConceptBack) {
  const Stream s = Hyperplane({.seed = 3,
                               .concepts = "ABA",
                               .dimensions = 3,
                               .per_concept = 1500,
                               .chunk = 100,
                               .transition = 0,
                               .noise = 0});
  EXPECT_EQ(s.changes, (std::vector<int>{15, 30}));
  const double same = Nearest1(s, 0, 2), other = Nearest1(s, 0, 1);
  EXPECT_GT(same, 0.9);
  EXPECT_GT(same - other, 0.15) << "A on A " << same << ", A on B " << other;
}

TEST(Hyperplane, TheTransitionMovesTheWeightsGradually) {
  // With a transition as long as the block, the second block starts on the first concept and
  // ends on its own: early examples look like block 0, late ones do not.
  const Stream s = Hyperplane({.seed = 5,
                               .concepts = "AB",
                               .dimensions = 3,
                               .per_concept = 3000,
                               .chunk = 100,
                               .transition = 3000,
                               .noise = 0});
  Stream early = s, late = s;
  std::erase_if(early.examples, [](const StreamExample& x) {
    return x.block == 1 && x.chunk >= 35;  // keep block 1's first 500
  });
  std::erase_if(late.examples, [](const StreamExample& x) {
    return x.block == 1 && x.chunk < 55;  // keep block 1's last 500
  });
  EXPECT_GT(Nearest1(early, 0, 1), Nearest1(late, 0, 1) + 0.05);
}

TEST(Rbf, ALetterThatReturnsBringsItsCentroidsBack) {
  const Stream s = Rbf({.seed = 7,
                        .concepts = "ABA",
                        .dimensions = 4,
                        .classes = 3,
                        .centroids = 20,
                        .per_concept = 1500,
                        .chunk = 100,
                        .speed = 0});
  std::set<std::string> labels;
  for (const StreamExample& x : s.examples) labels.insert(x.example.label);
  EXPECT_EQ(labels, (std::set<std::string>{"c0", "c1", "c2"}));
  const double same = Nearest1(s, 0, 2), other = Nearest1(s, 0, 1);
  EXPECT_GT(same, 0.7);
  EXPECT_GT(same - other, 0.3) << "A on A " << same << ", A on B " << other;
}

TEST(Rbf, CentroidsMoveWithinABlock) {
  const RbfOptions still{.seed = 7, .concepts = "A", .per_concept = 2000, .speed = 0};
  RbfOptions moving = still;
  moving.speed = 0.001;
  const Stream a = Rbf(still), b = Rbf(moving);
  // The first example is drawn before anything moves; later ones differ.
  EXPECT_EQ(a.examples.front().example.values, b.examples.front().example.values);
  EXPECT_NE(a.examples.back().example.values, b.examples.back().example.values);
}

TEST(ImitationGame, OneRepetitionPerChunkAndOneBlockWithoutABreakdown) {
  const Stream s = ImitationGame({.seed = 3, .behaviors = behavior::kDriftSubset});
  EXPECT_EQ(s.chunks, 20);
  EXPECT_EQ(s.examples.size(), 20u * 3 * 5);  // repetitions × behaviours × instances
  EXPECT_EQ(s.block_concepts, std::vector<std::string>{"all joints"});
  EXPECT_TRUE(s.changes.empty());
  std::set<std::string> labels;
  int chunk = 0;
  for (const StreamExample& x : s.examples) {
    EXPECT_GE(x.chunk, chunk);  // in arrival order
    chunk = x.chunk;
    EXPECT_EQ(x.block, 0);
    labels.insert(x.example.label);
  }
  EXPECT_EQ(labels, (std::set<std::string>{"cheer", "hail_cab", "waving"}));
  EXPECT_EQ(s.attributes.size(), 2u * 15);  // theta2 and theta3, 15 frames each
}

TEST(ImitationGame, ALostElbowStartsABlockWithoutIt) {
  const Stream s = ImitationGame({.seed = 3, .break_at = 10, .broken = experiments::Broken::kBoth});
  EXPECT_EQ(s.block_concepts, (std::vector<std::string>{"all joints", "without theta3"}));
  EXPECT_EQ(s.changes, std::vector<int>{10});
  for (const StreamExample& x : s.examples) {
    ASSERT_EQ(x.block, x.chunk >= 10 ? 1 : 0);
    ASSERT_EQ(x.example.values.count("theta3_01") == 0, x.chunk >= 10) << x.chunk;
  }
}

TEST(ImitationGame, OneRobotBrokenAlternatesTheBlocksFromItsFirstRepetition) {
  // Robot A breaks and performs the even repetitions: from 12 on, even ones lack theta3.
  const Stream s = ImitationGame({.seed = 3, .break_at = 11, .broken = experiments::Broken::kOne});
  EXPECT_EQ(s.changes, (std::vector<int>{12, 13, 14, 15, 16, 17, 18, 19}));
  EXPECT_EQ(s.block_concepts[1], "without theta3");
  EXPECT_EQ(s.block_concepts[2], "all joints");
  EXPECT_EQ(s.chunks, 20);
}

TEST(Streams, NewStreamsDrawFromTheRawGeneratorSoTheirValuesArePinned) {
  // Agrawal, hyperplane and RBF use the generator's raw bits (not <random>'s distributions),
  // so these values hold on any platform and standard library.
  const Stream a = Agrawal({.seed = 1, .functions = {1}, .per_concept = 1, .chunk = 1});
  EXPECT_NEAR(Number(a.examples[0], "salary"), 37403.963722, 1e-6);
  EXPECT_EQ(Number(a.examples[0], "age"), 25);
  EXPECT_EQ(Symbol(a.examples[0], "zipcode"), "zip6");
  const Stream h = Hyperplane({.seed = 1, .concepts = "A", .per_concept = 1, .chunk = 1});
  EXPECT_NEAR(Number(h.examples[0], "x1"), 0.133877, 1e-6);
  EXPECT_EQ(h.examples[0].example.label, "no");
  const Stream r = Rbf({.seed = 1, .concepts = "A", .per_concept = 1, .chunk = 1});
  EXPECT_NEAR(Number(r.examples[0], "x1"), 0.401378, 1e-6);
  EXPECT_EQ(r.examples[0].example.label, "c1");
}

TEST(Streams, TheSameSeedGivesTheSameStream) {
  const Stream a = Sea({.seed = 9, .per_concept = 50, .chunk = 10});
  const Stream b = Sea({.seed = 9, .per_concept = 50, .chunk = 10});
  ASSERT_EQ(a.examples.size(), b.examples.size());
  for (std::size_t i = 0; i < a.examples.size(); ++i) {
    EXPECT_EQ(a.examples[i].example.values, b.examples[i].example.values);
    EXPECT_EQ(a.examples[i].example.label, b.examples[i].example.label);
  }
}

TEST(ScoreAlarms, FirstAlarmInsideEachChangeWindowDetectsItTheRestAreFalse) {
  // Changes at 10, 20, 30; alarms: before any change (false), two in [10, 20) (one false),
  // none in [20, 30) (missed), one at 33 (delay 3).
  const ChangeScore s = ScoreAlarms({4, 12, 15, 33}, {10, 20, 30});
  EXPECT_EQ(s.changes, 3);
  EXPECT_EQ(s.detected, 2);
  EXPECT_EQ(s.missed, 1);
  EXPECT_EQ(s.false_alarms, 2);
  EXPECT_EQ(s.delays, (std::vector<int>{2, 3}));
}

TEST(ScoreAlarms, NoAlarmsMissEverything) {
  const ChangeScore s = ScoreAlarms({}, {3, 6});
  EXPECT_EQ(s.missed, 2);
  EXPECT_EQ(s.false_alarms, 0);
}

TEST(ScoreReuse, CountsRecurringBlocksThatEndOnAContextThatServedTheirConcept) {
  Stream s;
  s.block_concepts = {"A", "B", "A", "B"};
  s.block_first_chunk = {0, 2, 4, 6};
  s.chunks = 8;
  // A on context 0, B on 1, A back on 0 (re-used), B on a fresh context 2 (not re-used).
  const ReuseScore r = ScoreReuse(s, {0, 0, 1, 1, 0, 0, 2, 2});
  EXPECT_EQ(r.recurring_blocks, 2);
  EXPECT_EQ(r.reused, 1);
}

TEST(Delimit, ThePaperRuleOnStaggerDelimitsEachChangeWhereItArrivesAndNeverReusesADriftContext) {
  const Stream s = Stagger({.seed = 1, .concepts = "ABCABC", .per_concept = 40, .chunk = 10});
  context::Delimiter oldex({.rule = context::Rule::kPaper});
  const auto events = Delimit(s, oldex);
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front().kind, EventKind::kStart);
  const ChangeScore score = ScoreAlarms(DriftAlarms(events), s.changes);
  // Concepts of 4 chunks, warm-up 3: each change is delimited in the chunk it arrives in.
  EXPECT_EQ(s.changes, (std::vector<int>{4, 8, 12, 16, 20}));
  EXPECT_EQ(DriftAlarms(events), s.changes);
  EXPECT_EQ(score.changes, 5);
  EXPECT_EQ(score.detected, 5);
  // The paper's rule keys stored models by configuration only: a recurring concept gets a new
  // drift context, never its old one.
  const ReuseScore reuse = ScoreReuse(s, ContextPerChunk(events, s.chunks));
  EXPECT_EQ(reuse.recurring_blocks, 3);
  EXPECT_EQ(reuse.reused, 0);
  const auto per_chunk = ContextPerChunk(events, s.chunks);
  EXPECT_EQ(per_chunk.front(), 0);
  EXPECT_EQ(per_chunk.back(), oldex.current_context());
}

}  // namespace
}  // namespace oldex::experiments
