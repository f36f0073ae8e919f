#include "common/streams/streams.h"

#include <gtest/gtest.h>

#include <map>

namespace oldex::streams {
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

TEST(Delimit, OldexOnStaggerDelimitsTheFirstChangeAndNeverReusesADriftContext) {
  const Stream s = Stagger({.seed = 1, .concepts = "ABCABC", .per_concept = 40, .chunk = 10});
  context::Delimiter oldex;
  const auto events = Delimit(s, oldex);
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front().kind, EventKind::kStart);
  const ChangeScore score = ScoreAlarms(DriftAlarms(events), s.changes);
  EXPECT_EQ(score.changes, 5);
  ASSERT_GE(score.detected, 1);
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
}  // namespace oldex::streams
