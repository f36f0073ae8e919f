#include "common/experiments/study.h"

#include <gtest/gtest.h>

#include <random>

namespace oldex::experiments {
namespace {

// Feeds `correct` right answers then `wrong` errors, in iterations of 100, and says whether
// the detector alarmed.
bool Alarms(Detector& d, int correct, int wrong) {
  int n = 0;
  auto add = [&](bool error) {
    d.Add(error);
    if (++n % 100 == 0) d.EndIteration();
  };
  for (int i = 0; i < correct; ++i) add(false);
  for (int i = 0; i < wrong; ++i) add(true);
  d.EndIteration();
  return d.Drift();
}

TEST(Detectors, EachAlarmsWhenTheErrorJumpsAndNotBefore) {
  Ddm ddm;
  PageHinkley ph;
  Adwin adwin;
  for (Detector* d : std::initializer_list<Detector*>{&ddm, &ph, &adwin}) {
    EXPECT_FALSE(Alarms(*d, 1000, 0));
    EXPECT_TRUE(Alarms(*d, 0, 100));
  }
}

TEST(Detectors, NoneAlarmsOnAStationaryTenPercentError) {
  std::mt19937_64 rng(7);
  Ddm ddm;
  PageHinkley ph;
  Adwin adwin;
  for (int i = 0; i < 5000; ++i) {
    const bool error = rng() % 10 == 0;
    for (Detector* d : std::initializer_list<Detector*>{&ddm, &ph, &adwin}) d->Add(error);
    if (i % 100 == 99) adwin.EndIteration();
  }
  EXPECT_FALSE(ddm.Drift());
  EXPECT_FALSE(ph.Drift());
  EXPECT_FALSE(adwin.Drift());
}

TEST(RunRestarting, WithoutADetectorOneModelLearnsEverythingAndTestsAllButTheFirstIteration) {
  const Stream s = Stagger({.seed = 2, .concepts = "AB", .per_concept = 40, .chunk = 10});
  const RunResult r = RunRestarting(s, {});
  EXPECT_EQ(r.contexts, 1);
  EXPECT_TRUE(r.alarms.empty());
  EXPECT_EQ(r.context_at, std::vector<int>(8, 0));
  EXPECT_EQ(r.tested, 70u);
  // A tree that learns A, then B's disjunction, beats answering "no" throughout.
  std::uint64_t no = 0;
  for (const StreamExample& x : s.examples) no += x.chunk > 0 && x.example.label == "no";
  EXPECT_GT(r.right, no);
}

TEST(RunRestarting, AnAlarmOpensANewModelFromTheAlarmingIteration) {
  // A→B on STAGGER: B's labels contradict A's on most examples, so DDM alarms after the change.
  const Stream s = Stagger({.seed = 2, .concepts = "AB", .per_concept = 300, .chunk = 10});
  const RunResult r = RunRestarting(s, [] { return std::make_unique<Ddm>(); });
  ASSERT_FALSE(r.alarms.empty());
  EXPECT_GE(r.alarms.front(), s.changes.front());
  EXPECT_EQ(r.contexts, static_cast<int>(r.alarms.size()) + 1);
  EXPECT_EQ(r.context_at[static_cast<std::size_t>(r.alarms.front())], 1);
}

TEST(RunOldex, AConfigurationChangeIsAnAlarmAtTheLoss) {
  const Stream s = ImitationGame({.seed = 4, .break_at = 10, .broken = experiments::Broken::kBoth});
  const RunResult r = RunOldex(s, {});
  ASSERT_FALSE(r.alarms.empty());
  const ChangeScore score = ScoreAlarms(r.alarms, s.changes);
  EXPECT_EQ(score.detected, 1);
  EXPECT_EQ(score.delays, std::vector<int>{0});
  EXPECT_NE(r.context_at[10], r.context_at[9]);
}

TEST(Study, AggregatesItsSeedsInOrder) {
  const NamedStream stagger{"STAGGER", "ABC", [](std::uint64_t seed) {
                              return Stagger({.seed = seed, .concepts = "ABC", .chunk = 10});
                            }};
  const Method oldex = StudyMethods(0.99, /*oldex_only=*/true).front();
  const StudyRow both = Study(stagger, oldex, 5, 2);
  int changes = 0;
  double f1 = 0;
  std::uint64_t right = 0, tested = 0;
  for (std::uint64_t seed : {5, 6}) {
    const Stream s = stagger.make(seed);
    const RunResult r = oldex.run(s);
    changes += static_cast<int>(s.changes.size());
    f1 += ConceptF1(s, r.context_at);
    right += r.right;
    tested += r.tested;
  }
  EXPECT_EQ(both.runs, 2);
  EXPECT_EQ(both.changes, changes);
  EXPECT_DOUBLE_EQ(both.concept_f1, f1 / 2);
  EXPECT_DOUBLE_EQ(both.accuracy, static_cast<double>(right) / static_cast<double>(tested));
}

TEST(StudyMethods, TheDefaultFirstThePaperSecondThenTheBaselines) {
  std::vector<std::string> names;
  for (const Method& m : StudyMethods(0.99)) names.push_back(m.name);
  EXPECT_EQ(names,
            (std::vector<std::string>{"OLDEX evidence", "OLDEX paper", "DDM + ITI", "ADWIN + ITI",
                                      "Page-Hinkley + ITI", "ITI (no restarts)"}));
  EXPECT_EQ(StudyMethods(0.99, true).size(), 2u);
}

TEST(Median, OfOddAndEvenCountsAndOfNothing) {
  EXPECT_EQ(Median({3, 1, 2}), 2);
  EXPECT_EQ(Median({4, 1, 2, 3}), 2.5);
  EXPECT_EQ(Median({}), -1);
}

}  // namespace
}  // namespace oldex::experiments
